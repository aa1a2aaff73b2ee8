// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `waymark-cli experiment object-accuracy` (thesis 5.4): experiment.cc hands the name over to
// RunObjectExperiment.

#include <string>
#include <vector>

#include "app/cli/command.h"

namespace waymark::cli {

bool IsObjectExperiment(const std::string& name);  // "object-accuracy"
// Flags of the object experiment (options without a value), for experiment.cc's name scan.
bool IsObjectExperimentFlag(const std::string& arg);
// raw_args: the arguments after `experiment` (NAME and options).
int RunObjectExperiment(const std::vector<std::string>& raw_args, CommandContext& context);

inline constexpr const char* kObjectExperimentUsage =
    "Usage: waymark-cli experiment object-accuracy [--method sbm|sbm-sot|sbm-ect|joint|all]\n"
    "           [--grabs 70] [--placements 70] [--resolution full|half|quarter] [--seed N]\n"
    "           [--clutter-scenes 200] [--error-grabs 10] [--calibration-views 60]\n"
    "           [--reference-grabs 10] [--no-reference] [--no-baseline] [--model-cache DIR]\n"
    "           [--scenario S.json] [--save-images DIR] [--min-score 0.7] [--quick]\n"
    "           [--view-step PX] [--distance-step PX] [--pyramid-levels N] (shape model)\n"
    "           [--out R.json]\n"
    "Thesis 5.4 on the simulator: the demo part (real part drawn, CAD model given) on the\n"
    "measurement plate at P0-P3 (±0.3 mm), --grabs static grabs each (Tables 11-13, the six\n"
    "distances with caliper values, Eq. 102-107), --placements random placements in a plane\n"
    "(tol_Z, tol_alpha, tol_beta, Figures 83-90), the 5.4.4 error cases (focal length 0.1 mm\n"
    "off, grazing light, shadowed chamfer), the LINE-2D baseline (cv::linemod) on the same\n"
    "images and --clutter-scenes scenes without the part (640 px wide; target: no detection).\n"
    "End to end: the pair is calibrated from rendered plate views first; the true rig only\n"
    "measures a labelled reference row (the first --reference-grabs grabs per position and\n"
    "every placement). Beside every thesis value: the true pose error, the outliers flagged,\n"
    "the true outliers (error > 1 mm) missed and the good poses flagged.\n"
    "--quick: 3 grabs, 3 placements, quarter resolution, 12 calibration views, 1 grab per\n"
    "error case, 3 clutter scenes (a smoke run; explicit options still apply).\n";

}  // namespace waymark::cli
