// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli experiment NAME`: re-runs a thesis experiment on the simulator and prints its
// table (Markdown), optionally writing it as JSON. Implemented so far: handeye (5.7.2).

#include <fstream>
#include <ostream>
#include <sstream>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "tests/experiments/handeye_experiment.h"

namespace waymark::cli {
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
      ThrowInvalidArgument("option --" + option + " expects comma-separated integers >= " +
                           std::to_string(min) + ", got '" + text + "'");
    }
  }
  if (values.empty()) ThrowInvalidArgument("option --" + option + " is empty");
  return values;
}

int RunExperiment(const std::vector<std::string>& raw_args, CommandContext& context) {
  const ParsedArgs args(raw_args, OptionSpec{{"out", "poses", "robot", "width", "height", "seed", "study", "images",
                                                 "roll", "drift-poses", "grid", "spacing"},
                                                {"wrist-tilt"}});
  if (args.positionals().size() != 1) {
    ThrowInvalidArgument("experiment needs exactly one NAME (available: handeye)");
  }
  const std::string name = args.positionals()[0];
  if (name != "handeye") {
    ThrowInvalidArgument("unknown experiment '" + name + "' (available: handeye)");
  }
  experiments::HandEyeExperimentOptions options;
  if (const auto poses = args.Value("poses")) options.pose_counts = ParseList(*poses, "poses");
  if (const auto robot = args.Value("robot")) {
    if (*robot == "perfect") options.perfect_robot = {true};
    else if (*robot == "default") options.perfect_robot = {false};
    else if (*robot == "both") options.perfect_robot = {true, false};
    else ThrowInvalidArgument("option --robot expects perfect, default or both, got '" + *robot + "'");
  }
  const long long width = args.Integer("width").value_or(2560);
  const long long height = args.Integer("height").value_or(2048);
  if (width < 320 || height < 256 || width > 8192 || height > 8192) {
    ThrowInvalidArgument("options --width/--height must be within 320x256 .. 8192x8192");
  }
  options.width_px = static_cast<int>(width);
  options.height_px = static_cast<int>(height);
  if (const auto seeds = args.Value("seed")) {
    options.seeds.clear();
    for (const int s : ParseList(*seeds, "seed", 0)) options.seeds.push_back(static_cast<std::uint64_t>(s));
  }
  if (const auto study = args.Value("study")) {
    if (*study == "chain") options.study = experiments::HandEyeStudy::kChain;
    else if (*study == "drift") options.study = experiments::HandEyeStudy::kDrift;
    else if (*study == "both") options.study = experiments::HandEyeStudy::kBoth;
    else ThrowInvalidArgument("option --study expects chain, drift or both, got '" + *study + "'");
  }
  if (const auto images = args.Value("images")) {
    if (*images == "rendered") options.images = experiments::ObservationMode::kRendered;
    else if (*images == "projected") options.images = experiments::ObservationMode::kProjected;
    else ThrowInvalidArgument("option --images expects rendered or projected, got '" + *images + "'");
  }
  options.estimate_wrist_axis_tilt = args.Has("wrist-tilt");
  if (const auto roll = args.Integer("roll")) options.max_roll_deg = static_cast<double>(*roll);
  if (const auto poses = args.Integer("drift-poses")) options.drift_calibration_poses = static_cast<int>(*poses);
  if (const auto grid = args.Value("grid")) {
    const std::vector<int> n = ParseList(*grid, "grid", 2);
    if (n.size() != 2) ThrowInvalidArgument("option --grid expects ROWS,COLS, got '" + *grid + "'");
    options.drift_rows = n[0];
    options.drift_cols = n[1];
  }
  if (const auto spacing = args.Integer("spacing")) options.drift_spacing_m = MFromMm(static_cast<double>(*spacing));
  const experiments::ExperimentReport report = experiments::RunHandEyeExperiment(options);
  context.out << report.markdown;
  if (const auto out = args.Value("out")) {
    std::ofstream file(*out);
    if (!file || !(file << report.json)) {
      throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write " + *out);
    }
  }
  return kExitOk;
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"experiment", "re-run a thesis experiment on the simulator (handeye)",
     "Usage: waymark-cli experiment handeye [--study chain|drift|both] [--poses 10,20,60]\n"
     "         [--robot perfect|default|both] [--seed 1,2,...] [--images rendered|projected]\n"
     "         [--roll DEG] [--wrist-tilt] [--drift-poses N] [--grid ROWS,COLS] [--spacing MM]\n"
     "         [--width W --height H] [--out R.json]\n"
     "Thesis 5.7.2 (chain study): automatic hand-eye calibration, true error of\n"
     "flange_from_camera and the chain errors of Eq. 87 (Table 35). Thesis 5.7.3 (drift study):\n"
     "the calibration plate (standing in for the thesis's markers) seen from a grid of flange\n"
     "positions, its drift in the robot base frame (Table 36) with line fits and ground truth.\n"
     "Full resolution by default (2560x2048); smaller sizes keep the field of view and run\n"
     "faster; --images projected skips rendering (marks projected with 0.05 px noise);\n"
     "--wrist-tilt also estimates a wrist-3 axis tilt (the simulator's dominant error form).",
     RunExperiment});

}  // namespace
}  // namespace waymark::cli
