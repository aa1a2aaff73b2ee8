// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The marker experiments of `waymark-cli experiment` (thesis 5.5): marker-accuracy and
// marker-clutter. experiment.cc hands these names over to RunMarkerExperiment.

#include <string>
#include <vector>

#include "app/cli/command.h"

namespace waymark::cli {

// True for "marker-accuracy" and "marker-clutter".
bool IsMarkerExperiment(const std::string& name);
// raw_args: the arguments after `experiment` (NAME and options).
int RunMarkerExperiment(const std::vector<std::string>& raw_args, CommandContext& context);

inline constexpr const char* kMarkerExperimentUsage =
    "Usage: waymark-cli experiment marker-accuracy --type artm-m|artm-b|qrcm|fpm|apriltag|aruco\n"
    "           [--scenario S.json] [--seed N] [--width W --height H] [--static 70]\n"
    "           [--placements 70] [--heights H1,H2,..] [--rig estimated|true|both]\n"
    "           [--calibration-views 60 | --calibration R0.json] [--out R.json]\n"
    "Thesis 5.5 on the simulator: four markers at 170 mm (±0.1 mm print) on a plate; static\n"
    "repeatability (Tables 17-21), distances, tol_XY, plane deviation of Z, alpha, beta over "
    "random\n"
    "placements, tol_w (Table 55), height study with subpixel accuracy (Tables 21-24) and the\n"
    "ground-truth pose errors; the thesis's values beside ours. Heights (mm) default to\n"
    "300,450,600 for fpm (as 5.5.5) and 450 for the other types.\n"
    "End to end like the thesis: the pair is first calibrated from --calibration-views rendered\n"
    "views of the circle-mark plate and the markers are measured with that estimated rig.\n"
    "--rig both (default) adds rows measured on the same images with the simulator's true rig,\n"
    "labelled 'true rig (reference, not reachable in practice)'; --rig estimated leaves them\n"
    "out; --rig true measures with the true rig only (no calibration error, flatters).\n"
    "--calibration R0.json reuses the calibration of an earlier run's --out (same scenario and\n"
    "size), e.g. one calibration for every marker type.\n"
    "\n"
    "Usage: waymark-cli experiment marker-clutter [--scenes 1000] [--width 640 --height 512]\n"
    "           [--scenario S.json] [--seed N] [--out R.json]\n"
    "Marker-free clutter scenes: every available detector must report zero markers.\n";

}  // namespace waymark::cli
