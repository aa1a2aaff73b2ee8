// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli experiment map-accuracy` (see map_experiment.h).

#include "app/cli/commands/map_experiment.h"

#include <fstream>
#include <ostream>
#include <sstream>

#include "app/cli/args.h"
#include "app/cli/cli_output.h"
#include "app/common/resources.h"
#include "engine/core/errors.h"
#include "engine/core/validation.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/map_accuracy_experiment.h"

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

double NumberOption(const ParsedArgs& args, const std::string& name, double fallback, double lo,
                    double hi) {
  const auto text = args.Value(name);
  if (!text) return fallback;
  try {
    std::size_t used = 0;
    const double v = std::stod(*text, &used);
    if (used == text->size() && v >= lo && v <= hi) return v;
  } catch (const std::exception&) {
  }
  ThrowBadInput("option --" + name + " expects a number in [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "], got '" + *text + "'");
}

}  // namespace

bool IsMapExperiment(const std::string& name) { return name == "map-accuracy"; }

bool IsMapExperimentFlag(const std::string& arg) { return arg == "--quick"; }

int RunMapExperiment(const std::vector<std::string>& raw_args, CommandContext& context) {
  const ParsedArgs args(
      raw_args, OptionSpec{{"out",         "maps",          "views",          "grabs",
                            "static",      "direct",        "bad-views",      "moved-grabs",
                            "moved-mm",    "handeye-poses", "handeye-images", "calibration-views",
                            "calibration", "model-cache",   "scenario",       "m2m-scenario",
                            "width",       "height",        "seed",           "max-tilt"},
                           {"quick"}});
  if (args.positionals().size() != 1 || !IsMapExperiment(args.positionals()[0])) {
    ThrowBadInput("experiment map-accuracy takes no other positional argument");
  }
  const bool quick = args.Has("quick");
  experiments::MapAccuracyOptions options;
  const auto resources = [](const char* a, const char* b) {
    return (app::ResourceDirectory() / a / b).string();
  };
  options.m2o_scenario =
      sim::LoadScenario(args.Value("scenario").value_or(resources("demo", "scenario.json")));
  options.m2m_scenario = sim::LoadScenario(
      args.Value("m2m-scenario").value_or(resources("scenarios", "m2m_fpm.json")));
  const std::string maps = args.Value("maps").value_or("both");
  if (maps != "m2o" && maps != "m2m" && maps != "both") {
    ThrowBadInput("option --maps expects m2o, m2m or both, got '" + maps + "'");
  }
  options.run_m2o = maps != "m2m";
  options.run_m2m = maps != "m2o";
  if (const auto seed = args.Integer("seed")) {
    if (*seed < 0) ThrowBadInput("option --seed must be >= 0, got " + std::to_string(*seed));
    options.seed = static_cast<std::uint64_t>(*seed);
  } else {
    options.seed = options.m2o_scenario.seed;
  }
  options.calibration.seed = options.seed;
  // 640 x 512 is too small: the demo part is not found at the start pose and the FPM relations
  // scatter beyond the proposal's limits, so --quick keeps 1280 x 1024 and cuts the counts.
  options.width_px = CountOption(args, "width", 1280, 320, 8192);
  options.height_px = CountOption(args, "height", 1024, 256, 8192);
  options.max_tilt_deg = NumberOption(args, "max-tilt", 0.0, 0.0, 60.0);
  options.views = CountOption(args, "views", quick ? 4 : 10, 2, 100);
  options.grabs_per_view = CountOption(args, "grabs", quick ? 2 : 5, 1, 1000);
  options.static_grabs = CountOption(args, "static", quick ? 4 : 70, 2, 100000);
  options.direct_grabs = CountOption(args, "direct", quick ? 1 : 10, 0, 100000);
  options.bad_views = CountOption(args, "bad-views", 2, 0, 100);
  options.moved_grabs = CountOption(args, "moved-grabs", quick ? 1 : 10, 0, 100000);
  options.moved_marker_mm = NumberOption(args, "moved-mm", 1.0, 0.0, 100.0);
  options.handeye_poses = CountOption(args, "handeye-poses", quick ? 6 : 10, 3, 200);
  const std::string images =
      args.Value("handeye-images").value_or(quick ? "projected" : "rendered");
  if (images == "rendered") {
    options.handeye_images = experiments::ObservationMode::kRendered;
  } else if (images == "projected") {
    options.handeye_images = experiments::ObservationMode::kProjected;
  } else {
    ThrowBadInput("option --handeye-images expects rendered or projected, got '" + images + "'");
  }
  if (args.Has("calibration") && args.Has("calibration-views")) {
    ThrowBadInput(
        "options --calibration and --calibration-views exclude each other (the calibration file "
        "says how many views it was made from)");
  }
  options.calibration.views = CountOption(args, "calibration-views", quick ? 12 : 60, 6, 500);
  if (const auto path = args.Value("calibration")) {
    std::ifstream file(*path);
    if (!file) {
      ThrowBadInput("cannot read --calibration " + *path +
                    " (expected the --out JSON of an earlier experiment run)");
    }
    std::stringstream text;
    text << file.rdbuf();
    options.given_calibration = experiments::RenderedCalibrationFromJson(text.str());
    options.calibration = options.given_calibration->options;
  }
  if (const auto cache = args.Value("model-cache")) options.model_cache = *cache;
  // Every problem of the options at once (the calibration's size among them).
  ThrowIfProblems("experiment map-accuracy", options.Validate());
  StderrProgress progress(context.err);
  const auto result = experiments::RunMapAccuracy(options, progress);
  progress.Finish();
  const auto report = experiments::FormatMapAccuracy(result, options);
  context.out << report.markdown;
  if (const auto out = args.Value("out")) {
    std::ofstream file(*out);
    if (!file || !(file << report.json)) {
      throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write " + *out);
    }
  }
  if (result.handeye_status != "ok" || (options.run_m2o && !result.m2o) ||
      (options.run_m2m && !result.m2m)) {
    context.err << "the experiment did not get through: hand-eye " << result.handeye_status << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace waymark::cli
