// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Pieces shared by the `waymark-cli calibrate` subcommands: calibrate.cc (mono, stereo and the
// dispatch) and calibrate_handeye.cc.

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "engine/calibration/capture.h"
#include "engine/calibration/plate_description.h"

namespace waymark::cli {

// --images DIR and --plate PLATE.json, read.
struct Common {
  std::filesystem::path images;
  calibration::PlateDescription plate;
  calibration::CaptureManifest manifest;
};
Common LoadCommon(const ParsedArgs& args);

// Detection failures per view and camera, in plain words.
void PrintDetections(std::ostream& out, const calibration::CaptureManifest& manifest,
                     const calibration::CaptureDetections& d, calibration::CaptureCameras cameras);

// `calibrate handeye ...` (raw[0] == "handeye").
int RunCalibrateHandEye(const std::vector<std::string>& raw, CommandContext& context);

}  // namespace waymark::cli
