// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli experiment NAME`: re-runs a thesis experiment on the simulator and prints its
// table (Markdown), optionally writing it as JSON. Implemented so far: stereo-accuracy (5.2–5.3)
// handeye (5.7.2 chain study, 5.7.3 drift study), marker-accuracy (5.5) and marker-clutter
// (marker_experiment.cc), object-accuracy (5.4, object_experiment.cc), map-accuracy (5.6,
// map_experiment.cc).

#include <fstream>
#include <ostream>
#include <sstream>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "app/cli/commands/map_experiment.h"
#include "app/cli/commands/marker_experiment.h"
#include "app/cli/commands/object_experiment.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/handeye_experiment.h"
#include "tests/experiments/stereo_accuracy_experiment.h"

namespace waymark::cli {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
namespace {

std::vector<int> ParseList(const std::string& text, const std::string& option, int min = 3) {
  std::vector<int> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      const int v = std::stoi(item, &used);
      if (used != item.size() || v < min) throw std::invalid_argument("bad");
      values.push_back(v);
    } catch (const std::exception&) {
      ThrowBadInput("option --" + option + " expects comma-separated integers >= " +
                    std::to_string(min) + ", got '" + text + "'");
    }
  }
  if (values.empty()) ThrowBadInput("option --" + option + " is empty");
  return values;
}

void WriteReport(const ParsedArgs& args, const experiments::ExperimentReport& report,
                 CommandContext& context) {
  context.out << report.markdown;
  if (const auto out = args.Value("out")) {
    std::ofstream file(*out);
    if (!file || !(file << report.json)) {
      throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write " + *out);
    }
  }
}

// Options that belong to one experiment only are refused for the others.
void RefuseOptions(const ParsedArgs& args, const std::string& name,
                   const std::vector<std::string>& options) {
  for (const auto& option : options) {
    if (args.Has(option)) {
      ThrowBadInput("option --" + option + " does not apply to experiment " + name);
    }
  }
}

std::pair<int, int> Resolution(const ParsedArgs& args, int default_width, int default_height) {
  const long long width = args.Integer("width").value_or(default_width);
  const long long height = args.Integer("height").value_or(default_height);
  if (width < 320 || height < 256 || width > 8192 || height > 8192) {
    ThrowBadInput("options --width/--height must be within 320x256 .. 8192x8192");
  }
  return {static_cast<int>(width), static_cast<int>(height)};
}

int RunStereoAccuracy(const ParsedArgs& args, CommandContext& context) {
  RefuseOptions(args, "stereo-accuracy",
                {"poses", "robot", "study", "images", "roll", "drift-poses", "drift-object", "grid",
                 "spacing", "wrist-tilt", "kinematics", "tilt"});
  experiments::StereoAccuracyOptions options;
  if (const auto scenario = args.Value("scenario")) options.scenario = sim::LoadScenario(*scenario);
  if (const auto seed = args.Integer("seed")) {
    options.seed = static_cast<std::uint64_t>(*seed);
    options.scenario.seed = options.seed;
  } else {
    options.seed = options.scenario.seed;
  }
  const auto [width, height] =
      Resolution(args, options.scenario.rig.left.width_px, options.scenario.rig.left.height_px);
  if (width != options.scenario.rig.left.width_px ||
      height != options.scenario.rig.left.height_px) {
    sim::SetResolution(options.scenario, width, height);
  }
  auto count = [&](const char* option, int& value) {
    if (const auto v = args.Integer(option)) {
      if (*v < 1 || *v > 1000) {
        ThrowBadInput(std::string("option --") + option + " must be within 1..1000, got " +
                      std::to_string(*v));
      }
      value = static_cast<int>(*v);
    }
  };
  count("views", options.views);
  count("static", options.static_measurements);
  count("placements", options.placements);
  WriteReport(args,
              experiments::StereoAccuracyReport(experiments::RunStereoAccuracyExperiment(options)),
              context);
  return kExitOk;
}

int RunHandEye(const ParsedArgs& args, CommandContext& context) {
  RefuseOptions(args, "handeye", {"scenario", "views", "static", "placements"});
  experiments::HandEyeExperimentOptions options;
  if (const auto poses = args.Value("poses")) options.pose_counts = ParseList(*poses, "poses");
  if (const auto robot = args.Value("robot")) {
    if (*robot == "perfect")
      options.perfect_robot = {true};
    else if (*robot == "default")
      options.perfect_robot = {false};
    else if (*robot == "both")
      options.perfect_robot = {true, false};
    else
      ThrowBadInput("option --robot expects perfect, default or both, got '" + *robot + "'");
  }
  const auto [width, height] = Resolution(args, 2560, 2048);
  options.width_px = width;
  options.height_px = height;
  if (const auto seeds = args.Value("seed")) {
    options.seeds.clear();
    for (const int s : ParseList(*seeds, "seed", 0))
      options.seeds.push_back(static_cast<std::uint64_t>(s));
  }
  if (const auto study = args.Value("study")) {
    if (*study == "chain")
      options.study = experiments::HandEyeStudy::kChain;
    else if (*study == "drift")
      options.study = experiments::HandEyeStudy::kDrift;
    else if (*study == "both")
      options.study = experiments::HandEyeStudy::kBoth;
    else
      ThrowBadInput("option --study expects chain, drift or both, got '" + *study + "'");
  }
  if (const auto images = args.Value("images")) {
    if (*images == "rendered")
      options.images = experiments::ObservationMode::kRendered;
    else if (*images == "projected")
      options.images = experiments::ObservationMode::kProjected;
    else
      ThrowBadInput("option --images expects rendered or projected, got '" + *images + "'");
  }
  options.estimate_wrist_axis_tilt = args.Has("wrist-tilt");
  if (const auto kinematics = args.Value("kinematics")) {
    if (*kinematics == "identified")
      options.identify_kinematics = true;
    else if (*kinematics == "nominal")
      options.identify_kinematics = false;
    else
      ThrowBadInput("option --kinematics expects identified or nominal, got '" + *kinematics + "'");
  }
  if (const auto roll = args.Integer("roll")) options.max_roll_deg = static_cast<double>(*roll);
  if (const auto tilt = args.Value("tilt")) {
    const std::vector<int> t = ParseList(*tilt, "tilt", 0);
    if (t.size() != 2) ThrowBadInput("option --tilt expects MIN,MAX degrees, got '" + *tilt + "'");
    options.min_tilt_deg = t[0];
    options.max_tilt_deg = t[1];
  }
  if (const auto poses = args.Integer("drift-poses"))
    options.drift_calibration_poses = static_cast<int>(*poses);
  if (const auto grid = args.Value("grid")) {
    const std::vector<int> n = ParseList(*grid, "grid", 2);
    if (n.size() != 2) ThrowBadInput("option --grid expects ROWS,COLS, got '" + *grid + "'");
    options.drift_rows = n[0];
    options.drift_cols = n[1];
  }
  if (const auto object = args.Value("drift-object")) {
    if (*object == "fpm")
      options.drift_object = experiments::DriftObject::kFpm;
    else if (*object == "plate")
      options.drift_object = experiments::DriftObject::kPlate;
    else
      ThrowBadInput("option --drift-object expects fpm or plate, got '" + *object + "'");
  }
  if (const auto spacing = args.Integer("spacing"))
    options.drift_spacing_m = MFromMm(static_cast<double>(*spacing));
  WriteReport(args, experiments::RunHandEyeExperiment(options), context);
  return kExitOk;
}

int RunExperiment(const std::vector<std::string>& raw_args, CommandContext& context) {
  // The first argument that is not an option or an option's value names the experiment; the
  // marker experiments parse their own options.
  for (std::size_t i = 0; i < raw_args.size(); ++i) {
    if (raw_args[i].rfind("--", 0) == 0) {
      // Flags take no value.
      if (raw_args[i] != "--wrist-tilt" && !IsObjectExperimentFlag(raw_args[i]) &&
          !IsMapExperimentFlag(raw_args[i]))
        ++i;
      continue;
    }
    if (IsMarkerExperiment(raw_args[i])) return RunMarkerExperiment(raw_args, context);
    if (IsObjectExperiment(raw_args[i])) return RunObjectExperiment(raw_args, context);
    if (IsMapExperiment(raw_args[i])) return RunMapExperiment(raw_args, context);
    break;
  }
  const ParsedArgs args(
      raw_args, OptionSpec{{"out", "poses", "robot", "width", "height", "seed", "scenario", "views",
                            "static", "placements", "study", "images", "roll", "drift-poses",
                            "grid", "spacing", "drift-object", "kinematics", "tilt"},
                           {"wrist-tilt"}});
  if (args.positionals().size() != 1) {
    ThrowBadInput(
        "experiment needs exactly one NAME (available: stereo-accuracy, handeye, marker-accuracy, "
        "marker-clutter, object-accuracy, map-accuracy)");
  }
  const std::string name = args.positionals()[0];
  if (name == "stereo-accuracy") return RunStereoAccuracy(args, context);
  if (name == "handeye") return RunHandEye(args, context);
  ThrowBadInput("unknown experiment '" + name +
                "' (available: stereo-accuracy, handeye, marker-accuracy, marker-clutter, "
                "object-accuracy, map-accuracy)");
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"experiment",
     "re-run a thesis experiment on the simulator (stereo-accuracy, handeye, marker-accuracy, "
     "marker-clutter, object-accuracy, map-accuracy)",
     "Usage: waymark-cli experiment stereo-accuracy [--scenario S.json] [--seed N]\n"
     "                                  [--width W --height H] [--views 60] [--static 70]\n"
     "                                  [--placements 70] [--out R.json]\n"
     "Thesis 5.2-5.3 on the simulator: stereo calibration from rendered plate views (a third\n"
     "flat, the rest tilted), then Table 7, Eq. 39, Table 10 (static plate), Figure 77 (P0-P3\n"
     "distances over placements in a plane), Figure 79 (tol_Z), Eq. 98-101, and the ground-truth\n"
     "errors of every parameter beside its reported sigma. --seed sets the scenario seed too.\n"
     "\n"
     "Usage: waymark-cli experiment handeye [--study chain|drift|both] [--poses 10,20,60]\n"
     "         [--robot perfect|default|both] [--seed 1,2,...] [--images rendered|projected]\n"
     "         [--roll DEG] [--tilt MIN,MAX] [--wrist-tilt] [--drift-poses N] [--grid ROWS,COLS]\n"
     "         [--spacing MM]\n"
     "         [--drift-object fpm|plate] [--kinematics identified|nominal]\n"
     "         [--width W --height H] [--out R.json]\n"
     "Thesis 5.7.2 (chain study): automatic hand-eye calibration, true error of\n"
     "flange_from_camera and the chain errors of Eq. 87 (Table 35). Thesis 5.7.3 (drift study):\n"
     "after the hand-eye (calibration plate), a static plate of four FPM markers (70 mm spacing;\n"
     "--drift-object plate: the calibration plate) seen from a grid of flange positions, marker\n"
     "A's drift in the robot base frame (Table 36) with line fits and ground truth.\n"
     "Full resolution by default (2560x2048); smaller sizes keep the field of view and run\n"
     "faster; --images projected skips rendering (marks projected with 0.05 px noise);\n"
     "--wrist-tilt also estimates a wrist-3 axis tilt (the simulator's dominant error form).\n"
     "--kinematics identified (default) identifies the robot's DH errors with X and Z and\n"
     "reports X before/after, held-out and unseen-pose predictions; nominal skips it.\n\n" +
         std::string(kMarkerExperimentUsage) + "\n" + kObjectExperimentUsage + "\n" +
         kMapExperimentUsage,
     RunExperiment});

}  // namespace
}  // namespace waymark::cli
