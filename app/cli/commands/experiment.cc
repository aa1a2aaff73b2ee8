// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli experiment NAME`: re-runs a thesis experiment on the simulator and prints its
// table (Markdown), optionally writing it as JSON. Implemented so far: handeye (5.7.2).

#include <fstream>
#include <ostream>
#include <sstream>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "engine/core/errors.h"
#include "app/cli/commands/marker_experiment.h"
#include "tests/experiments/handeye_experiment.h"

namespace waymark::cli {
namespace {

std::vector<int> ParseList(const std::string& text, const std::string& option) {
  std::vector<int> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      const int v = std::stoi(item, &used);
      if (used != item.size() || v < 3) throw std::invalid_argument("bad");
      values.push_back(v);
    } catch (const std::exception&) {
      ThrowInvalidArgument("option --" + option + " expects comma-separated counts >= 3, got '" +
                           text + "'");
    }
  }
  if (values.empty()) ThrowInvalidArgument("option --" + option + " is empty");
  return values;
}

int RunExperiment(const std::vector<std::string>& raw_args, CommandContext& context) {
  // The first argument that is not an option or an option's value names the experiment.
  for (std::size_t i = 0; i < raw_args.size(); ++i) {
    if (raw_args[i].rfind("--", 0) == 0) { ++i; continue; }
    if (IsMarkerExperiment(raw_args[i])) return RunMarkerExperiment(raw_args, context);
    break;
  }
  const ParsedArgs args(raw_args, OptionSpec{{"out", "poses", "robot", "width", "height", "seed"}, {}});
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
  options.seed = static_cast<std::uint64_t>(args.Integer("seed").value_or(1));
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
     "Usage: waymark-cli experiment handeye [--poses 10,20,60] [--robot perfect|default|both]\n"
     "                                  [--width W --height H] [--seed N] [--out R.json]\n"
     "Thesis 5.7.2 on the simulator: automatic hand-eye calibration, true error of\n"
     "flange_from_camera and the chain errors of Eq. 87 (Table 35). Full resolution by default\n"
     "(2560x2048); smaller sizes keep the field of view and run faster.\n\n" +
         std::string(kMarkerExperimentUsage),
     RunExperiment});

}  // namespace
}  // namespace waymark::cli
