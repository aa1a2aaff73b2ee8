// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli experiment object-accuracy` (see object_experiment.h).

#include "app/cli/commands/object_experiment.h"

#include <fstream>
#include <ostream>

#include "app/cli/args.h"
#include "app/cli/cli_output.h"
#include "engine/core/errors.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/object_accuracy_experiment.h"

namespace waymark::cli {
namespace {

int CountOption(const ParsedArgs& args, const std::string& name, int fallback, int lo, int hi) {
  const auto v = args.Integer(name);
  if (!v) return fallback;
  if (*v < lo || *v > hi) {
    ThrowBadInput("option --" + name + " must be within " + std::to_string(lo) + ".." +
                  std::to_string(hi) + ", got " + std::to_string(*v));
  }
  return static_cast<int>(*v);
}

}  // namespace

bool IsObjectExperiment(const std::string& name) { return name == "object-accuracy"; }

bool IsObjectExperimentFlag(const std::string& arg) {
  return arg == "--quick" || arg == "--no-reference" || arg == "--no-baseline";
}

int RunObjectExperiment(const std::vector<std::string>& raw_args, CommandContext& context) {
  const ParsedArgs args(
      raw_args, OptionSpec{{"out", "method", "grabs", "placements", "resolution", "seed",
                            "clutter-scenes", "error-grabs", "calibration-views", "reference-grabs",
                            "model-cache", "save-images", "scenario", "min-score", "view-step",
                            "distance-step", "pyramid-levels"},
                           {"quick", "no-reference", "no-baseline"}});
  if (args.positionals().size() != 1 || !IsObjectExperiment(args.positionals()[0])) {
    ThrowBadInput("experiment object-accuracy takes no other positional argument");
  }
  const bool quick = args.Has("quick");
  experiments::ObjectAccuracyOptions options;
  if (const auto path = args.Value("scenario")) options.scenario = sim::LoadScenario(*path);
  if (const auto seed = args.Integer("seed")) {
    if (*seed < 0) ThrowBadInput("option --seed must be >= 0, got " + std::to_string(*seed));
    options.scenario.seed = static_cast<std::uint64_t>(*seed);
  }
  options.seed = options.scenario.seed;
  options.calibration.seed = options.scenario.seed;
  const std::string method = args.Value("method").value_or("all");
  if (method != "all") {
    const auto m = detection::StereoMethodFromString(method);
    if (!m) {
      ThrowBadInput("option --method expects sbm, sbm-sot, sbm-ect, joint or all, got '" + method +
                    "'");
    }
    options.methods = {*m};
  }
  const std::string resolution = args.Value("resolution").value_or(quick ? "quarter" : "full");
  int divisor = 0;
  if (resolution == "full") divisor = 1;
  if (resolution == "half") divisor = 2;
  if (resolution == "quarter") divisor = 4;
  if (divisor == 0) {
    ThrowBadInput("option --resolution expects full, half or quarter, got '" + resolution + "'");
  }
  options.scenario = experiments::ScenarioAtResolution(options.scenario, divisor);
  options.grabs = CountOption(args, "grabs", quick ? 3 : 70, 2, 10000);
  options.placements = CountOption(args, "placements", quick ? 3 : 70, 3, 10000);
  options.clutter_scenes = CountOption(args, "clutter-scenes", quick ? 3 : 200, 0, 100000);
  options.error_case_grabs = CountOption(args, "error-grabs", quick ? 1 : 10, 1, 1000);
  options.calibration.views = CountOption(args, "calibration-views", quick ? 12 : 60, 6, 500);
  options.reference_grabs = CountOption(args, "reference-grabs", quick ? 1 : 10, 0, 10000);
  if (quick) options.baseline_roll_step_deg = 30;
  options.reference_true_rig = !args.Has("no-reference");
  options.baseline = !args.Has("no-baseline");
  if (const auto cache = args.Value("model-cache")) options.model_cache = *cache;
  if (const auto images = args.Value("save-images")) options.save_images = *images;
  const auto number = [&](const std::string& name, double& value, double lo, double hi) {
    const auto text = args.Value(name);
    if (!text) return;
    try {
      std::size_t used = 0;
      value = std::stod(*text, &used);
      if (used != text->size() || !(value >= lo && value <= hi)) throw std::invalid_argument("x");
    } catch (const std::exception&) {
      ThrowBadInput("option --" + name + " expects a number in [" + std::to_string(lo) + ", " +
                    std::to_string(hi) + "], got '" + *text + "'");
    }
  };
  number("view-step", options.model.view_step_px, 0.5, 100.0);
  number("distance-step", options.model.distance_step_px, 0.5, 1000.0);
  options.model.pyramid_levels =
      CountOption(args, "pyramid-levels", options.model.pyramid_levels, 1, 8);
  if (const auto score = args.Value("min-score")) {
    try {
      options.detection.search.min_score = std::stod(*score);
    } catch (const std::exception&) {
      ThrowBadInput("option --min-score expects a number in (0, 1], got '" + *score + "'");
    }
  }
  StderrProgress progress(context.err);
  const auto result = experiments::RunObjectAccuracy(options, progress);
  progress.Finish();
  const auto report = experiments::FormatObjectAccuracy(result, options);
  context.out << report.markdown;
  if (const auto out = args.Value("out")) {
    std::ofstream file(*out);
    if (!file || !(file << report.json)) {
      throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write " + *out);
    }
  }
  return kExitOk;
}

}  // namespace waymark::cli
