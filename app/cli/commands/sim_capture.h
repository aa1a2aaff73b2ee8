// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `waymark-cli sim capture`: renders a capture directory (docs/capture.md) from the simulator,
// with the ground truth beside it. Called from sim.cc's subcommand dispatch.

#include <string>
#include <vector>

#include "app/cli/command.h"

namespace waymark::cli {

int RunSimCapture(const std::vector<std::string>& args, CommandContext& context);
extern const char* const kSimCaptureUsage;

}  // namespace waymark::cli
