// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Pieces shared by the `waymark-cli markers` actions: markers.cc (sheet, detect on one image or
// pair, the dispatch) and markers_images.cc (detect in every image of a directory).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "engine/markers/marker.h"
#include "engine/markers/stereo_pose.h"

namespace waymark::cli {

// "artm-m, artm-b, qrcm, fpm, apriltag, aruco": every type, from the one list of them.
std::string MarkerTypeNames();
// --size-mm (default 60): a number > 0, else BadInput naming the option.
double MarkerSizeArg(const ParsedArgs& args);
// The JSON of a stereo (or PnP) marker pose: id, type, camera_from_marker (mm, thesis Euler
// degrees), fit RMS (mm), reprojection RMS (px).
nlohmann::json MarkerPoseJson(const markers::MarkerPose3d& marker);
// The rejected candidates: position (u, v) and reason.
nlohmann::json RejectedJson(const std::vector<markers::RejectedCandidate>& rejected);

// `markers detect --images DIR [--type T[,T..]] [--size-mm S] [--ids ..] [--calibration RIG.json]
// [--json]` (markers_images.cc).
int RunDetectImages(const ParsedArgs& args, CommandContext& context);

}  // namespace waymark::cli
