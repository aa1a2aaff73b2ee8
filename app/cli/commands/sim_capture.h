// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `waymark-cli sim capture`: renders a capture directory (docs/capture.md) from the simulator,
// with the ground truth beside it. Called from sim.cc's subcommand dispatch.

#include <string>
#include <vector>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "engine/sim/scenario.h"

namespace waymark::cli {

int RunSimCapture(const std::vector<std::string>& args, CommandContext& context);
extern const char* const kSimCaptureUsage;

// --width/--height (together, each side in [min_side_px, 20000]: SetResolution keeps the field of
// view) and --seed (>= 0) applied to a loaded scenario; shared by `sim render` and `sim capture`.
void ApplyResolutionAndSeed(const ParsedArgs& args, int min_side_px, sim::Scenario& scenario);

}  // namespace waymark::cli
