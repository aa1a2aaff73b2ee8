// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `waymark-cli experiment map-accuracy` (thesis 5.6): experiment.cc hands the name over to
// RunMapExperiment.

#include <string>
#include <vector>

#include "app/cli/command.h"

namespace waymark::cli {

bool IsMapExperiment(const std::string& name);  // "map-accuracy"
// Flags of the map experiment (options without a value), for experiment.cc's name scan.
bool IsMapExperimentFlag(const std::string& arg);
// raw_args: the arguments after `experiment` (NAME and options).
int RunMapExperiment(const std::vector<std::string>& raw_args, CommandContext& context);

inline constexpr const char* kMapExperimentUsage =
    "Usage: waymark-cli experiment map-accuracy [--maps m2o|m2m|both] [--views 10] [--grabs 5]\n"
    "           [--static 70] [--direct 10] [--bad-views 2] [--moved-grabs 10] [--moved-mm 1]\n"
    "           [--handeye-poses 10] [--handeye-images rendered|projected]\n"
    "           [--calibration-views 60 | --calibration R.json] [--model-cache DIR]\n"
    "           [--scenario S.json] [--m2m-scenario S.json] [--width 1280 --height 1024]\n"
    "           [--max-tilt DEG] [--seed N] [--quick] [--out R.json]\n"
    "Thesis 5.6 on the simulator, end to end: the pair calibrated from rendered plate views, the\n"
    "hand-eye by HandEyeSession, the demo part's shape models for that rig; the M2O map (FPM 5-8\n"
    "around the demo part, --scenario, default resources/demo/scenario.json) and the M2M map\n"
    "(FPM 10-14, 13 the object, --m2m-scenario, default resources/scenarios/m2m_fpm.json) built\n"
    "by MapBuildSession (--views planned views of --grabs grabs). Figure 117 beside the truth,\n"
    "Tables 25-27 / 28-30 from --static static grabs (the Eq. 52 and the joint map), the direct\n"
    "SBM-ECT on --direct of them, the true error of camera_from_object through the map; two views\n"
    "with a wrong object pose (grazing light; an injected offset, labelled) the proposal must\n"
    "reject; each marker moved by --moved-mm after the map was built (--moved-grabs grabs).\n"
    "--max-tilt: largest tilt of a planned view (default: the session's 25°).\n"
    "--quick: 4 views of 2 grabs, 4 static grabs, 1 direct, 1 moved grab, 6 hand-eye poses\n"
    "projected, 12 calibration views, at 1280 x 1024 (smaller sizes lose the demo part and\n"
    "the FPM relations; a smoke run; explicit options still apply).\n";

}  // namespace waymark::cli
