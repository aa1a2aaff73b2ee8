// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli sim capture --scenario S.json --out DIR --kind stereo|handeye|map [--views N]
//                          [--grabs K] [--width W --height H]`
// Renders a capture directory from the simulator: the scenario's first calibration plate
// (calibration_plate, chessboard or charuco pattern) seen by the stereo pair from N views, the
// manifest capture.json, plate.json (the plate description of what was rendered) and, beside
// them for tests and experiments only, ground_truth.json and scenario.json.
//   stereo:  the plate moved and tilted in front of the still pair at placements both cameras
//            see whole (engine/sim/capture_plan.h);
//   handeye: the simulated UR10 drives the automatic hand-eye poses;
//   map:     the simulated UR10 drives the map views around the part and its markers, K pairs
//            per view.
// The work is engine/workflows/sim_capture.h's; this file parses, calls and writes the truth.

#include "app/cli/commands/sim_capture.h"

#include <nlohmann/json.hpp>
#include <ostream>

#include "app/cli/args.h"
#include "app/cli/cli_output.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/sim/scenario.h"
#include "engine/workflows/sim_capture.h"

namespace waymark::cli {

const char* const kSimCaptureUsage =
    "  waymark-cli sim capture --scenario S.json --out DIR --kind stereo|handeye|map [--views N]\n"
    "                          [--grabs K] [--width W --height H] [--seed N]\n"
    "      Renders a capture directory (docs/capture.md): view_NNN_left/right.png, capture.json,\n"
    "      plate.json, and ground_truth.json + scenario.json beside them. stereo: the scenario's\n"
    "      first plate moved and tilted in front of the pair, every placement seen whole by both\n"
    "      cameras (default 12 views); handeye: the simulated robot drives the automatic\n"
    "      hand-eye poses (default 10); map: the simulated robot drives the map views around\n"
    "      the part and its markers (default 10 views of --grabs 5 pairs).\n";

namespace {

nlohmann::json CameraJson(const CameraModel& c) {
  const Intrinsics& k = c.intrinsics();
  const Distortion& d = c.distortion();
  return {{"width_px", c.width()},
          {"height_px", c.height()},
          {"fx", k.fx},
          {"fy", k.fy},
          {"cx", k.cx},
          {"cy", k.cy},
          {"k1", d.k1},
          {"k2", d.k2},
          {"k3", d.k3},
          {"p1", d.p1},
          {"p2", d.p2}};
}

// ground_truth.json of a map capture.
nlohmann::json MapTruthJson(const workflows::SimCaptureResult& r) {
  nlohmann::json markers = nlohmann::json::array();
  for (const auto& m : r.markers) {
    markers.push_back({{"name", m.name}, {"world_from_marker", PoseJson(m.world_from_plane)}});
  }
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : r.views) {
    nlohmann::json view;
    view["left"] = v.left;
    view["base_from_flange_reported"] = PoseJson(*v.base_from_flange_reported);
    view["base_from_flange_true"] = PoseJson(*v.base_from_flange_true);
    if (v.left_from_object) view["camera_from_object"] = PoseJson(*v.left_from_object);
    views.push_back(view);
  }
  nlohmann::json truth = {
      {"note", "ground truth of the simulated capture, for tests and experiments only"},
      {"kind", "map"},
      {"left", CameraJson(r.left)},
      {"right", CameraJson(r.right)},
      {"right_from_left", PoseJson(r.right_from_left)},
      {"flange_from_camera", PoseJson(r.flange_from_camera)},
      {"world_from_base", PoseJson(r.world_from_base)},
      {"markers", markers},
      {"views", views}};
  if (r.world_from_object) truth["world_from_object"] = PoseJson(*r.world_from_object);
  return truth;
}

// ground_truth.json (docs/capture.md), for tests and experiments only.
nlohmann::json TruthJson(const workflows::SimCaptureResult& r) {
  if (r.manifest.kind == calibration::CaptureKind::kMap) return MapTruthJson(r);
  nlohmann::json features = nlohmann::json::array();
  for (const auto& f : r.plate_features) {
    features.push_back(
        {{"name", f.name},
         {"nominal_mm", {MmFromM(f.nominal_in_plane.x()), MmFromM(f.nominal_in_plane.y())}},
         {"true_mm", {MmFromM(f.true_in_plane.x()), MmFromM(f.true_in_plane.y())}}});
  }
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : r.views) {
    nlohmann::json view;
    if (v.base_from_flange_reported) {
      view["base_from_flange_reported"] = PoseJson(*v.base_from_flange_reported);
      view["base_from_flange_true"] = PoseJson(*v.base_from_flange_true);
    }
    view["left"] = v.left;
    view["camera_from_plate"] = PoseJson(v.left_from_plate);
    views.push_back(view);
  }
  return {{"note", "ground truth of the simulated capture, for tests and experiments only"},
          {"kind", calibration::ToString(r.manifest.kind)},
          {"plate", r.plate_name},
          {"plate_kind", calibration::ToString(r.plate.kind)},
          {"left", CameraJson(r.left)},
          {"right", CameraJson(r.right)},
          {"right_from_left", PoseJson(r.right_from_left)},
          {"flange_from_camera", PoseJson(r.flange_from_camera)},
          {"base_from_plate", PoseJson(r.base_from_plate)},
          {"plate_features", features},
          {"views", views}};
}

}  // namespace

int RunSimCapture(const std::vector<std::string>& raw, CommandContext& context) {
  const ParsedArgs args(
      raw,
      OptionSpec{{"scenario", "out", "kind", "views", "grabs", "width", "height", "seed"}, {}});
  if (args.positionals().size() != 1) ThrowBadInput("sim capture takes no extra arguments");
  const std::string kind = args.Required("kind");
  if (kind != "stereo" && kind != "handeye" && kind != "map") {
    ThrowBadInput("--kind: expected stereo, handeye or map, got '" + kind + "'");
  }
  workflows::SimCaptureOptions options;
  options.kind = kind == "handeye" ? calibration::CaptureKind::kHandEye
                 : kind == "map"   ? calibration::CaptureKind::kMap
                                   : calibration::CaptureKind::kStereo;
  if (const auto grabs = args.Integer("grabs")) {
    if (kind != "map") ThrowBadInput("--grabs: only for --kind map");
    if (*grabs < 1 || *grabs > 100) {
      ThrowBadInput("--grabs: must be in [1, 100], got " + std::to_string(*grabs));
    }
    options.map_grabs = static_cast<int>(*grabs);
  }
  const std::string scenario_path = args.Required("scenario");
  sim::Scenario scenario = sim::LoadScenario(scenario_path);
  const std::filesystem::path out = args.Required("out");
  const long long views = args.Integer("views").value_or(kind == "stereo" ? 12 : 10);
  if (views < 3 || views > 500) {
    ThrowBadInput("--views: must be in [3, 500], got " + std::to_string(views));
  }
  options.views = static_cast<int>(views);
  ApplyResolutionAndSeed(args, 64, scenario);
  options.source =
      "waymark-cli sim capture (simulator, seed " + std::to_string(scenario.seed) + ")";
  StderrProgress progress(context.err);
  workflows::SimCaptureResult result;
  try {
    result = workflows::RenderSimCapture(scenario, out, options, {}, progress);
  } catch (const BadInput& e) {
    ThrowBadInput(scenario_path + ": " + e.what());
  }
  WriteJson(out / "ground_truth.json", TruthJson(result));
  progress.Finish();
  context.out << result.summary << "\n"
              << (kind == "map" ? "  capture.json, ground_truth.json, scenario.json\n"
                                : "  capture.json, plate.json, ground_truth.json, scenario.json\n");
  return kExitOk;
}

}  // namespace waymark::cli
