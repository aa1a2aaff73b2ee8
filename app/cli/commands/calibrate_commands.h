// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Pieces shared by the `waymark-cli calibrate` subcommands: calibrate.cc (mono, stereo and the
// dispatch) and calibrate_handeye.cc.

#include <filesystem>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "engine/calibration/capture.h"
#include "engine/calibration/plate_description.h"
#include "engine/store/store.h"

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

// The store a `--db PATH` option names (db.cc): PATH, or the default location
// (store::DefaultDatabasePath(), created when `create`) when PATH is absent or "default".
// An explicit PATH's directory must exist.
std::unique_ptr<store::Store> OpenCliStore(const std::optional<std::string>& path, bool create,
                                           bool read_only);

// `calibrate handeye ...` (raw[0] == "handeye").
int RunCalibrateHandEye(const std::vector<std::string>& raw, CommandContext& context);

}  // namespace waymark::cli
