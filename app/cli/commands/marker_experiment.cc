// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli experiment marker-accuracy|marker-clutter` (see marker_experiment.h).

#include "app/cli/commands/marker_experiment.h"

#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>
#include <ostream>
#include <sstream>

#include "app/cli/args.h"
#include "app/cli/cli_output.h"
#include "engine/core/errors.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/clutter_experiment.h"
#include "tests/experiments/marker_accuracy_experiment.h"

namespace waymark::cli {
namespace {

void Write(const ParsedArgs& args, const experiments::ExperimentReport& report,
           CommandContext& context) {
  context.out << report.markdown;
  if (const auto out = args.Value("out")) {
    std::ofstream file(*out);
    if (!file || !(file << report.json)) {
      throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write " + *out);
    }
  }
}

int CountOption(const ParsedArgs& args, const std::string& name, int fallback, int lo, int hi) {
  const auto v = args.Integer(name);
  if (!v) return fallback;
  if (*v < lo || *v > hi) {
    ThrowBadInput("option --" + name + " must be within " + std::to_string(lo) + ".." +
                  std::to_string(hi) + ", got " + std::to_string(*v));
  }
  return static_cast<int>(*v);
}

std::vector<double> ParseHeights(const std::string& text) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size() || !(v >= 150.0 && v <= 2000.0)) throw std::invalid_argument("bad");
      values.push_back(v);
    } catch (const std::exception&) {
      ThrowBadInput(
          "option --heights expects comma-separated heights in mm within "
          "150..2000, got '" +
          text + "'");
    }
  }
  if (values.empty()) ThrowBadInput("option --heights is empty");
  return values;
}

sim::Scenario LoadScenarioOption(const ParsedArgs& args, int default_width, int default_height,
                                 bool keep_scenario_size) {
  sim::Scenario scenario = sim::DefaultScenario();
  if (const auto path = args.Value("scenario")) scenario = sim::LoadScenario(*path);
  if (const auto seed = args.Integer("seed")) scenario.seed = static_cast<std::uint64_t>(*seed);
  const int w0 = keep_scenario_size ? scenario.rig.left.width_px : default_width;
  const int h0 = keep_scenario_size ? scenario.rig.left.height_px : default_height;
  const long long width = args.Integer("width").value_or(w0);
  const long long height = args.Integer("height").value_or(h0);
  if (width < 320 || height < 256 || width > 8192 || height > 8192) {
    ThrowBadInput("options --width/--height must be within 320x256 .. 8192x8192");
  }
  if (width != scenario.rig.left.width_px || height != scenario.rig.left.height_px) {
    sim::SetResolution(scenario, static_cast<int>(width), static_cast<int>(height));
  }
  return scenario;
}

int RunAccuracy(const ParsedArgs& args, CommandContext& context) {
  for (const char* option : {"scenes"}) {
    if (args.Has(option)) {
      ThrowBadInput(std::string("option --") + option +
                    " does not apply to experiment marker-accuracy");
    }
  }
  experiments::MarkerAccuracyOptions options;
  if (const auto rig = args.Value("rig")) {
    const auto choice = experiments::ParseRigChoice(*rig);
    if (!choice) {
      ThrowBadInput("option --rig expects estimated, true or both, got '" + *rig +
                    "' (estimated: calibrate the pair from rendered views first and measure "
                    "with that; true: the simulator's rig, a reference only)");
    }
    options.rigs = *choice;
  }
  for (const char* option : {"calibration-views", "calibration"}) {
    if (options.rigs == experiments::RigChoice::kTrue && args.Has(option)) {
      ThrowBadInput(std::string("option --") + option +
                    " needs --rig estimated or both (with --rig true nothing is calibrated)");
    }
  }
  if (args.Has("calibration") && args.Has("calibration-views")) {
    ThrowBadInput(
        "options --calibration and --calibration-views exclude each other (the "
        "calibration file says how many views it was made from)");
  }
  options.calibration.views = CountOption(args, "calibration-views", 60, 6, 500);
  const std::string type_name = args.Required("type");
  const auto type = markers::ParseMarkerType(type_name);
  if (!type) {
    ThrowBadInput("option --type expects artm-m, artm-b, qrcm, fpm, apriltag or aruco, got '" +
                  type_name + "'");
  }
  const sim::Scenario scenario = LoadScenarioOption(args, 2560, 2048, true);
  options.seed = scenario.seed;
  options.calibration.seed = scenario.seed;
  options.static_detections = CountOption(args, "static", 70, 2, 10000);
  options.placements = CountOption(args, "placements", 70, 3, 10000);
  // The thesis ran the height study (5.5.5) with the FPM only; the other types at 450 mm.
  if (*type != markers::MarkerType::kFpm) options.heights_mm = {450.0};
  if (const auto heights = args.Value("heights")) options.heights_mm = ParseHeights(*heights);
  options.max_placement_tries = std::max(options.max_placement_tries, 100 * options.placements);
  const auto kit = experiments::MakeMarkerKit(*type, scenario.rig.left.width_px);
  if (!kit) {
    std::string available;
    for (const auto t : experiments::AvailableMarkerTypes()) {
      available += (available.empty() ? "" : ", ") + std::string(markers::MarkerTypeName(t));
    }
    context.err << "the detector for " << type_name << " is not part of this build (available: "
                << (available.empty() ? "none" : available) << ")\n";
    return kExitFailure;
  }
  StderrProgress progress(context.err);
  std::optional<experiments::RenderedCalibration> calibration;
  if (const auto path = args.Value("calibration")) {
    std::ifstream file(*path);
    if (!file) {
      ThrowBadInput("cannot read --calibration " + *path +
                    " (expected the --out JSON of an earlier marker-accuracy run)");
    }
    std::stringstream text;
    text << file.rdbuf();
    calibration = experiments::RenderedCalibrationFromJson(text.str());
    const auto& c = *calibration;
    const StereoRig truth(scenario.rig.left.Model(), scenario.rig.right.Model(),
                          scenario.right_from_left());
    if (c.rig.left().width() != truth.left().width() ||
        c.rig.left().height() != truth.left().height() ||
        c.true_rig.left().Parameters() != truth.left().Parameters() ||
        std::abs(c.true_rig.BaselineM() - truth.BaselineM()) > 1e-12) {
      ThrowBadInput("--calibration " + *path + " was made for another scenario or resolution (" +
                    std::to_string(c.rig.left().width()) + " x " +
                    std::to_string(c.rig.left().height()) + "); calibrate again without it");
    }
    options.calibration = c.options;
  }
  const auto result = calibration
                          ? experiments::RunMarkerAccuracyWithCalibration(scenario, *kit, options,
                                                                          &*calibration, progress)
                          : experiments::RunMarkerAccuracy(scenario, *kit, options, progress);
  Write(args, experiments::FormatMarkerAccuracy(result, options), context);
  return kExitOk;
}

int RunClutter(const ParsedArgs& args, CommandContext& context) {
  for (const char* option :
       {"type", "static", "placements", "heights", "rig", "calibration-views", "calibration"}) {
    if (args.Has(option)) {
      ThrowBadInput(std::string("option --") + option +
                    " does not apply to experiment marker-clutter");
    }
  }
  const sim::Scenario scenario = LoadScenarioOption(args, 640, 512, false);
  experiments::ClutterOptions options;
  options.seed = scenario.seed;
  options.scenes = CountOption(args, "scenes", 1000, 1, 100000);
  options.width_px = scenario.rig.left.width_px;
  options.height_px = scenario.rig.left.height_px;
  std::vector<experiments::MarkerKit> kits;
  for (const auto t : experiments::AvailableMarkerTypes()) {
    kits.push_back(*experiments::MakeMarkerKit(t, options.width_px));
  }
  if (kits.empty()) {
    context.err << "no marker detector is part of this build\n";
    return kExitFailure;
  }
  std::vector<const experiments::MarkerKit*> pointers;
  for (const auto& k : kits) pointers.push_back(&k);
  const auto result = experiments::RunClutterExperiment(scenario, pointers, options);
  Write(args, experiments::FormatClutter(result, options), context);
  for (const auto& d : result.detectors) {
    if (d.false_markers > 0) return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

bool IsMarkerExperiment(const std::string& name) {
  return name == "marker-accuracy" || name == "marker-clutter";
}

int RunMarkerExperiment(const std::vector<std::string>& raw_args, CommandContext& context) {
  const ParsedArgs args(raw_args, OptionSpec{{"out", "type", "scenario", "seed", "width", "height",
                                              "static", "placements", "heights", "scenes", "rig",
                                              "calibration-views", "calibration"},
                                             {}});
  if (args.positionals().size() != 1) {
    ThrowBadInput("experiment needs exactly one NAME");
  }
  const std::string& name = args.positionals()[0];
  if (name == "marker-accuracy") return RunAccuracy(args, context);
  if (name == "marker-clutter") return RunClutter(args, context);
  ThrowBadInput("not a marker experiment: '" + name + "'");
}

}  // namespace waymark::cli
