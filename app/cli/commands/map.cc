// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli map build|show|check`: marker maps (thesis 4.2, 5.6; issue 14), thin calls into
// workflows::MapBuildSession (build), workflows/map_store.h (the store) and mapping::CheckMap.
//   build --scenario S.json: the simulated robot and cameras of the scenario (as `sim capture`),
//         the session's live run (planned views, K grabs each);
//   build --captures DIR:    a map capture directory (docs/capture.md, kind "map");
//   show ID:                 the stored map with its relations and every view's decision;
//   check ID:                the markers re-observed (scenario render or captures): does the map
//                            still hold, which markers moved.
// The stereo calibration and the hand-eye come from files (`calibrate stereo|handeye --out`)
// or from the store's active ones. Text or JSON (--json, --out FILE); exit 0 / 1 / 2 (DESIGN.md).

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "app/cli/args.h"
#include "app/cli/cli_output.h"
#include "app/cli/command.h"
#include "app/cli/commands/calibrate_commands.h"
#include "app/cli/commands/markers_commands.h"
#include "app/cli/commands/sim_capture.h"
#include "engine/cad/cad_model.h"
#include "engine/cad/mesh.h"
#include "engine/calibration/calibration_io.h"
#include "engine/calibration/capture.h"
#include "engine/camera/image_io.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/detection/shape_model.h"
#include "engine/detection/stereo_detection.h"
#include "engine/mapping/map_use.h"
#include "engine/markers/detector_factory.h"
#include "engine/markers/marker_sheet.h"
#include "engine/robot/kinematics.h"
#include "engine/sim/scenario.h"
#include "engine/sim/sim_robot.h"
#include "engine/sim/simulated_camera_pair.h"
#include "engine/store/content_hash.h"
#include "engine/store/sqlite_store.h"
#include "engine/workflows/map_build_session.h"
#include "engine/workflows/map_store.h"
#include "engine/workflows/sim_capture.h"

namespace waymark::cli {
namespace {

constexpr const char* kUsage =
    "Usage:\n"
    "  waymark-cli map build (--scenario S.json | --captures DIR) [--kind m2o|m2m]\n"
    "                        [--type T] [--ids 5-8] [--size-mm S] [--reference ID |\n"
    "                        --virtual-frame IDS] [--cad FILE] [--model-cache DIR]\n"
    "                        [--calibration RIG.json] [--handeye HE.json] [--rig SERIAL]\n"
    "                        [--robot SERIAL] [--views N] [--grabs K] [--width W --height H]\n"
    "                        [--seed N] [--workstation NAME] [--name NAME] [--db PATH]\n"
    "                        [--sigma-px PX] [--tolerance-mm MM] [--tolerance-deg DEG]\n"
    "                        [--no-save] [--keep-previous] [--json]\n"
    "                        [--out FILE]\n"
    "      Builds a marker map: --scenario drives the scenario's simulated robot and cameras\n"
    "      through the planned views (the session's live run, as on the cell); --captures reads\n"
    "      a map capture directory (docs/capture.md). The map is saved into the store (--db,\n"
    "      default store) for the workstation (default: the scenario's or directory's name);\n"
    "      its previous map of the same kind is archived (--keep-previous: not).\n"
    "      --kind m2o (the object by its CAD model; default with a part or --cad) or m2m (markers\n"
    "        only: --reference ID, or --virtual-frame IDS, stands for the object; default the\n"
    "        smallest id).\n"
    "      --type, --ids, --size-mm: the map's markers (scenario: from its marker patterns).\n"
    "      --cad FILE: the object's CAD model (scenario: its first part's).\n"
    "      --calibration RIG.json (`calibrate stereo --out`) and --handeye HE.json (`calibrate\n"
    "        handeye --out`; --scenario only); without them the store's active calibrations of\n"
    "        --rig / --robot (needed only when the store has several).\n"
    "      --views N (default 10), --grabs K (default 5); --width/--height/--seed: the scenario.\n"
    "      --sigma-px PX: pixel noise of the marker points (default 0.03 for fpm, 0.3 for the\n"
    "        corner markers): weights the relations' covariances and the map check.\n"
    "      --tolerance-mm / --tolerance-deg: how far a view's object pose (or one marker's\n"
    "        relation in it) may be from the other views' before the proposal rejects it\n"
    "        (default 0.35 mm / 0.25 deg, FPM-grade).\n"
    "      Exit 0 with a usable map (saved unless --no-save), 1 when none was built.\n"
    "  waymark-cli map show ID [--db PATH] [--json] [--out FILE]\n"
    "      The stored map: workstation, kind, method, relations (mm, degrees, 1-sigma from the\n"
    "      covariance, spreads) and every view, accepted or rejected with its rule and note.\n"
    "  waymark-cli map check ID (--scenario S.json | --captures DIR) [--grabs K]\n"
    "                        [--calibration RIG.json] [--rig SERIAL] [--move-marker ID:MM]\n"
    "                        [--sigma-px PX]\n"
    "                        [--width W --height H] [--seed N] [--db PATH] [--json] [--out FILE]\n"
    "      Re-observes the map's markers (the scenario's view pose, K grabs; or the capture's\n"
    "      first view) and says whether the map still holds; moved markers are named with how\n"
    "      far. --move-marker ID:MM (scenario) moves marker ID by MM mm along its x first.\n"
    "      Exit 0 when the map holds, 1 when markers moved, are missing or too few were seen.";

// --- small parsers ----------------------------------------------------------------------------

// A scenario named on the command line: a missing file is the person's slip (exit 2), not the
// file system's.
sim::Scenario LoadScenarioOption(const std::string& path, const ParsedArgs& args) {
  if (!std::filesystem::is_regular_file(path)) {
    ThrowBadInput("--scenario: there is no file '" + path + "': check the path");
  }
  sim::Scenario scenario = sim::LoadScenario(path);
  ApplyResolutionAndSeed(args, 64, scenario);
  return scenario;
}

std::int64_t ParsePositive(const std::string& text, const std::string& what) {
  std::int64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || value <= 0) {
    ThrowBadInput(what + " must be a positive integer, got '" + text + "'");
  }
  return value;
}

int IntOption(const ParsedArgs& args, const std::string& name, int fallback, int low, int high) {
  const long long value = args.Integer(name).value_or(fallback);
  if (value < low || value > high) {
    ThrowBadInput("--" + name + ": must be in [" + std::to_string(low) + ", " +
                  std::to_string(high) + "], got " + std::to_string(value));
  }
  return static_cast<int>(value);
}

std::vector<int> IdsOption(const ParsedArgs& args, const std::string& name) {
  const auto text = args.Value(name);
  if (!text) return {};
  try {
    return markers::ParseIdList(*text);
  } catch (const std::invalid_argument& error) {
    ThrowBadInput("--" + name + ": " + error.what());
  }
}

std::string ReadFileText(const std::filesystem::path& file, const std::string& option) {
  std::ifstream in(file);
  if (!in) ThrowBadInput(option + ": cannot read '" + file.string() + "': check the path");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The hand-eye X of a `calibrate handeye --out` file: "flange_from_camera": {"xyz_mm": [3],
// "rotvec_rad": [3]}.
Pose LoadHandEyeFile(const std::filesystem::path& file) {
  const std::string where = "--handeye: " + file.string();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadFileText(file, "--handeye"));
  } catch (const nlohmann::json::parse_error& error) {
    ThrowBadInput(where + ": not valid JSON: " + error.what());
  }
  if (!j.is_object() || !j.contains("flange_from_camera")) {
    ThrowBadInput(where +
                  ": flange_from_camera: missing (expected a `calibrate handeye --out` file)");
  }
  const nlohmann::json& x = j["flange_from_camera"];
  auto vector3 = [&](const char* key) {
    if (!x.is_object() || !x.contains(key) || !x[key].is_array() || x[key].size() != 3) {
      ThrowBadInput(where + ": flange_from_camera." + key + ": expected 3 numbers");
    }
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      if (!x[key][i].is_number()) {
        ThrowBadInput(where + ": flange_from_camera." + key + ": expected 3 numbers");
      }
      v[i] = x[key][i].get<double>();
    }
    return v;
  };
  const Eigen::Vector3d t_mm = vector3("xyz_mm");
  const Eigen::Vector3d r = vector3("rotvec_rad");
  const Eigen::Matrix3d rotation =
      r.norm() > 0.0 ? Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix()
                     : Eigen::Matrix3d::Identity();
  return Pose(rotation, t_mm / kMmPerM, Frame::Flange(), Frame::Camera());
}

CameraModel CameraFromRecord(const store::CameraParameters& p) {
  const Intrinsics k{p.camera_matrix[0], p.camera_matrix[4], p.camera_matrix[2], p.camera_matrix[5],
                     p.camera_matrix[1]};
  Distortion d;
  const auto at = [&](std::size_t i) { return i < p.distortion.size() ? p.distortion[i] : 0.0; };
  d.k1 = at(0);
  d.k2 = at(1);
  d.p1 = at(2);
  d.p2 = at(3);
  d.k3 = at(4);
  return CameraModel(p.width_px, p.height_px, k, d);
}

// Which rig of the store: --rig SERIAL, or the only one.
store::CameraRigRecord StoreRig(store::Store& store, const ParsedArgs& args) {
  const auto rigs = store.CameraRigs();
  if (const auto serial = args.Value("rig")) {
    const auto rig = store.CameraRigBySerial(*serial);
    if (!rig) ThrowBadInput("--rig: no camera rig '" + *serial + "' in the store");
    return *rig;
  }
  if (rigs.size() != 1) {
    ThrowBadInput("--calibration: not given, and the store has " + std::to_string(rigs.size()) +
                  " camera rigs: give --calibration RIG.json or --rig SERIAL");
  }
  return rigs.front();
}

StereoRig LoadRig(const ParsedArgs& args, store::Store* store) {
  if (const auto file = args.Value("calibration")) {
    return calibration::LoadStereoCalibration(*file).rig;
  }
  if (store == nullptr)
    ThrowBadInput("--calibration RIG.json is required (no store to take it from)");
  const store::CameraRigRecord rig = StoreRig(*store, args);
  const auto active = store->ActiveStereoCalibration(rig.id);
  if (!active) {
    ThrowBadInput("--calibration: not given, and rig '" + rig.serial +
                  "' has no active stereo calibration in the store (`calibrate stereo --db "
                  "--activate`)");
  }
  return StereoRig(CameraFromRecord(active->left), CameraFromRecord(active->right),
                   active->right_from_left.WithFrames(Frame::RightCamera(), Frame::Camera()));
}

Pose LoadHandEye(const ParsedArgs& args, store::Store* store) {
  if (const auto file = args.Value("handeye")) return LoadHandEyeFile(*file);
  if (store == nullptr) ThrowBadInput("--handeye HE.json is required (no store to take it from)");
  const store::CameraRigRecord rig = StoreRig(*store, args);
  std::optional<store::RobotRecord> robot;
  if (const auto serial = args.Value("robot")) {
    robot = store->RobotBySerial(*serial);
    if (!robot) ThrowBadInput("--robot: no robot '" + *serial + "' in the store");
  } else {
    const auto robots = store->Robots();
    if (robots.size() != 1) {
      ThrowBadInput("--handeye: not given, and the store has " + std::to_string(robots.size()) +
                    " robots: give --handeye HE.json or --robot SERIAL");
    }
    robot = robots.front();
  }
  const auto active = store->ActiveHandEye(robot->id, rig.id);
  if (!active) {
    ThrowBadInput("--handeye: not given, and robot '" + robot->serial + "' with rig '" +
                  rig.serial + "' has no active hand-eye calibration in the store");
  }
  return active->flange_from_camera.WithFrames(Frame::Flange(), Frame::Camera());
}

markers::MarkerType TypeOption(const std::string& text) {
  const auto type = markers::ParseMarkerType(text);
  if (!type)
    ThrowBadInput("--type: unknown marker type '" + text + "' (one of " + MarkerTypeNames() + ")");
  return *type;
}

// --sigma-px: the pixel noise of the marker points the relations' covariances and the check's
// consistency test assume. Default: the FPM's measured 0.03 px (mapping's default); the corner
// markers (ARTM, AprilTag, ArUco, QRCM) locate their corners to a few tenths of a pixel
// (docs/results/marker_experiments.md, tests/cli/markers_images.sh: up to 0.5 px), 0.3 px.
double PositiveNumberOption(const ParsedArgs& args, const std::string& name) {
  const std::string text = args.Value(name).value_or("");
  double value = 0.0;
  try {
    std::size_t used = 0;
    value = std::stod(text, &used);
    if (used != text.size()) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    ThrowBadInput("--" + name + ": expected a number, got '" + text + "'");
  }
  if (!(value > 0.0) || !std::isfinite(value)) {
    ThrowBadInput("--" + name + ": must be > 0, got " + text);
  }
  return value;
}

double SigmaPxOption(const ParsedArgs& args, markers::MarkerType type) {
  if (args.Value("sigma-px")) return PositiveNumberOption(args, "sigma-px");
  return type == markers::MarkerType::kFpm ? 0.03 : 0.3;
}

std::shared_ptr<const markers::MarkerDetector> MakeMarkerDetector(markers::MarkerType type,
                                                                  double size_mm,
                                                                  const std::vector<int>& ids,
                                                                  int width_px) {
  markers::DetectorRequest request;
  request.type = type;
  request.size_mm = size_mm;
  request.ids = ids;
  request.image_width_px = width_px;
  markers::DetectorResult made = markers::MakeDetector(request);
  if (!made.detector) ThrowBadInput("--type/--ids/--size-mm: " + made.failure);
  return std::shared_ptr<const markers::MarkerDetector>(std::move(made.detector));
}

// --- the scenario's simulated cell ---------------------------------------------------------

// The scenario's robot and camera pair, the robot at the scenario's view pose (the start a
// technician jogs to: the camera looking at the object and its markers).
struct SimCell {
  sim::Scenario scenario;
  std::unique_ptr<sim::SimulatedRobot> robot;
  std::unique_ptr<sim::SimulatedCameraPair> cameras;
};

SimCell MakeSimCell(const sim::Scenario& scenario, const std::string& scenario_path) {
  SimCell cell;
  cell.scenario = scenario;
  const Pose x = scenario.rig.flange_from_camera.WithFrames({}, {});
  const Pose world_from_base = scenario.world_from_base.WithFrames({}, {});
  const Pose base_from_flange =
      world_from_base.inverse() * scenario.world_from_camera_view.WithFrames({}, {}) * x.inverse();
  const robot::Ur10Kinematics kinematics;
  const auto ik = kinematics.Solve(base_from_flange.WithFrames(Frame::Base(), Frame::Flange()));
  if (ik.solutions.empty()) {
    ThrowBadInput(scenario_path +
                  ": view_world_from_camera: the robot cannot reach this start pose; move the "
                  "view closer to the robot base");
  }
  robot::JointVector start = ik.solutions.front().joints;
  for (const auto& solution : ik.solutions) {
    if (solution.shoulder == robot::ShoulderBranch::kPlus &&
        solution.elbow == robot::ElbowBranch::kPlus &&
        solution.wrist == robot::WristBranch::kPlus) {
      start = solution.joints;
    }
  }
  cell.robot = std::make_unique<sim::SimulatedRobot>(scenario.robot, scenario.seed, start);
  sim::SimulatedRobot* robot = cell.robot.get();
  cell.cameras = std::make_unique<sim::SimulatedCameraPair>(scenario, [=] {
    return world_from_base * robot->TrueBaseFromFlange().WithFrames({}, {}) * x;
  });
  cell.cameras->Open();
  return cell;
}

// --- JSON and text of results -------------------------------------------------------------

std::vector<double> SigmaOf(const mapping::Matrix6d& c) {
  std::vector<double> s;
  for (int k = 0; k < 6; ++k) {
    const double v = std::sqrt(std::max(c(k, k), 0.0));
    s.push_back(k < 3 ? DegFromRad(v) : MmFromM(v));
  }
  return s;  // deg deg deg mm mm mm
}

nlohmann::json RelationJson(const mapping::MarkerRelation& r) {
  const std::vector<double> s = SigmaOf(r.covariance);
  return {{"marker",
           {{"type", std::string(markers::MarkerTypeName(r.marker.type))}, {"id", r.marker.id}}},
          {"marker_from_object", PoseJson(r.marker_from_object)},
          {"sigma_rotation_deg", {s[0], s[1], s[2]}},
          {"sigma_translation_mm", {s[3], s[4], s[5]}},
          {"views", r.views},
          {"spread_translation_mm", MmFromM(r.spread_translation_m)},
          {"spread_rotation_deg", DegFromRad(r.spread_rotation_rad)},
          {"max_translation_mm", MmFromM(r.max_translation_m)},
          {"max_rotation_deg", DegFromRad(r.max_rotation_rad)}};
}

nlohmann::json RelationsJson(const std::vector<mapping::MarkerRelation>& relations) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : relations) a.push_back(RelationJson(r));
  return a;
}

nlohmann::json MarkerMapJson(const mapping::MarkerMap& map) {
  nlohmann::json frame = nlohmann::json::array();
  for (const auto& key : map.virtual_frame_markers) frame.push_back(key.ToString());
  return {{"kind", mapping::ToString(map.kind)},
          {"method", mapping::ToString(map.method)},
          {"reference_marker",
           map.reference_marker ? nlohmann::json(map.reference_marker->ToString()) : nullptr},
          {"virtual_frame_markers", frame},
          {"relations", RelationsJson(map.relations)}};
}

nlohmann::json BuildJson(const workflows::MapBuildSessionResult& r) {
  nlohmann::json views = nlohmann::json::array();
  for (std::size_t v = 0; v < r.build.views.size(); ++v) {
    const mapping::ViewRecord& view = r.build.views[v];
    nlohmann::json reasons = nlohmann::json::array();
    for (const auto& reason : view.proposal.reasons) {
      reasons.push_back({{"rule", reason.rule},
                         {"value", reason.value},
                         {"limit", reason.limit},
                         {"unit", reason.unit},
                         {"message", reason.message}});
    }
    nlohmann::json j = {{"view", v},
                        {"grabs", view.summary.grabs},
                        {"markers", view.summary.marker_from_object.size()},
                        {"accepted", view.accepted},
                        {"proposal", view.proposal.accept ? "accept" : "reject"},
                        {"reasons", reasons},
                        {"error_mm", view.proposal.error_mm},
                        {"error_deg", view.proposal.error_deg}};
    if (view.summary.camera_from_object) {
      j["camera_from_object"] = PoseJson(view.summary.camera_from_object->mean);
    }
    if (v < r.evidence.size()) {
      const workflows::ViewEvidence& e = r.evidence[v];
      if (e.score_left) j["score_left"] = *e.score_left;
      if (e.score_right) j["score_right"] = *e.score_right;
      j["markers_seen"] = e.markers_seen;
      if (!e.left_file.empty()) j["left_file"] = e.left_file.string();
    }
    views.push_back(j);
  }
  return {{"status", workflows::ToString(r.status)},
          {"message", r.message},
          {"build_status", mapping::ToString(r.build.status)},
          {"build_message", r.build.message},
          {"map", MarkerMapJson(r.build.map)},
          {"view_mean", RelationsJson(r.build.view_mean)},
          {"joint", RelationsJson(r.build.joint)},
          {"joint_report", r.build.joint_report},
          {"unmapped", r.build.unmapped},
          {"views", views},
          {"usable", r.IsUsable()},
          {"verdict", VerdictJson(r.verdict)},
          {"seconds", r.seconds}};
}

void Emit(const ParsedArgs& args, CommandContext& context, const nlohmann::json& json,
          const std::string& text) {
  if (const auto out = args.Value("out")) {
    WriteJson(*out, json);
    context.out << text << "wrote " << *out << "\n";
  } else if (args.Has("json")) {
    context.out << json.dump(2) << "\n";
  } else {
    context.out << text;
  }
}

// --- map build -------------------------------------------------------------------------------

int RunBuild(const ParsedArgs& args, CommandContext& context) {
  const auto scenario_path = args.Value("scenario");
  const auto captures = args.Value("captures");
  if (scenario_path.has_value() == captures.has_value()) {
    ThrowBadInput("map build needs exactly one of --scenario S.json and --captures DIR");
  }
  if (captures && (args.Value("handeye") || args.Value("robot") || args.Value("views") ||
                   args.Value("width") || args.Value("height") || args.Value("seed"))) {
    ThrowBadInput(
        "--handeye, --robot, --views, --width, --height and --seed are options of map build "
        "--scenario (the live run); a capture directory has its own views");
  }
  if (args.Has("no-save") && args.Value("db"))
    ThrowBadInput("--no-save and --db exclude each other");

  // Everything from the files first, so bad input is reported before the long work.
  std::optional<sim::Scenario> scenario;
  if (scenario_path) {
    scenario = LoadScenarioOption(*scenario_path, args);
  } else if (!std::filesystem::is_directory(*captures)) {
    ThrowBadInput("--captures: '" + *captures + "' is not a directory");
  }
  const std::string source_name =
      std::filesystem::path(scenario_path ? *scenario_path : *captures).stem().string();

  // The map's markers.
  std::vector<int> ids = IdsOption(args, "ids");
  std::optional<markers::MarkerType> type;
  if (const auto t = args.Value("type")) type = TypeOption(*t);
  std::optional<double> size_mm;
  if (args.Value("size-mm")) size_mm = MarkerSizeArg(args);
  if (scenario) {
    std::set<markers::MarkerType> types;
    for (const sim::PatternPlacement& p : scenario->workstation.patterns) {
      const auto t = workflows::MarkerTypeOfPattern(p.kind);
      if (!t) continue;
      types.insert(*t);
      if ((!type || *type == *t) &&
          (ids.empty() || std::find(ids.begin(), ids.end(), p.marker_id) != ids.end())) {
        if (!size_mm) size_mm = p.marker_size_mm;
      }
    }
    if (!type) {
      if (types.size() != 1) {
        ThrowBadInput(*scenario_path + ": workstation.patterns: " + std::to_string(types.size()) +
                      " marker types; choose the map's with --type");
      }
      type = *types.begin();
    }
  }
  if (!type) type = markers::MarkerType::kFpm;
  if (!size_mm) size_mm = MarkerSizeArg(args);  // the default size

  // What the map is of.
  const std::string kind_text = args.Value("kind").value_or(
      args.Value("cad") || (scenario && !scenario->workstation.parts.empty()) ? "m2o" : "m2m");
  if (kind_text != "m2o" && kind_text != "m2m") {
    ThrowBadInput("--kind: expected m2o or m2m, got '" + kind_text + "'");
  }
  workflows::MapTarget target;
  target.kind =
      kind_text == "m2m" ? mapping::MapKind::kMarkerToMarker : mapping::MapKind::kMarkerToObject;
  for (const int id : ids) target.markers.push_back({*type, id});
  // M2O: the object's CAD model, its content hash (the store's key) and file name.
  std::optional<cad::CadModel> cad;
  std::string model_hash, model_file;
  if (target.kind == mapping::MapKind::kMarkerToObject) {
    if (args.Value("reference") || args.Value("virtual-frame")) {
      ThrowBadInput("--reference and --virtual-frame are options of --kind m2m");
    }
    const sim::PartPlacement* part = scenario && !scenario->workstation.parts.empty()
                                         ? &scenario->workstation.parts.front()
                                         : nullptr;
    if (!args.Value("cad") && part == nullptr) {
      ThrowBadInput("--cad FILE is required for --kind m2o (the object's CAD model)");
    }
    if (!args.Value("cad") && part->cad_model == "builtin:demo_cad") {
      // The demo part made in code: no file, its mesh fingerprint stands for the content.
      cad = cad::ModelFromMesh(cad::MakeDemoPart(cad::DemoCadPartOptions()), "demo_part");
      model_hash = store::Sha256Hex(std::string_view("builtin:demo_cad " + cad->fingerprint));
      model_file = "builtin:demo_cad";
    } else {
      const std::filesystem::path path = args.Value("cad")
                                             ? std::filesystem::path(*args.Value("cad"))
                                             : scenario->ResolvePath(part->cad_model);
      cad::CadImportOptions import;
      if (!args.Value("cad")) import.metres_per_unit = part->metres_per_unit;
      cad = cad::ImportCadModel(path, import);
      std::ifstream in(path, std::ios::binary);
      const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in),
                                            std::istreambuf_iterator<char>()};
      model_hash = store::Sha256Hex(bytes);
      model_file = path.string();
    }
  } else {
    if (args.Value("cad")) ThrowBadInput("--cad is an option of --kind m2o");
    if (args.Value("reference") && args.Value("virtual-frame")) {
      ThrowBadInput("--reference and --virtual-frame exclude each other");
    }
    if (const auto reference = args.Value("reference")) {
      target.reference_marker =
          mapping::MarkerKey{*type, static_cast<int>(ParsePositive(*reference, "--reference"))};
    } else if (args.Value("virtual-frame")) {
      for (const int id : IdsOption(args, "virtual-frame")) {
        target.virtual_frame_markers.push_back({*type, id});
      }
      if (target.virtual_frame_markers.size() < 2) {
        ThrowBadInput("--virtual-frame: needs at least two marker ids");
      }
    } else if (!ids.empty()) {
      target.reference_marker =
          mapping::MarkerKey{*type, *std::min_element(ids.begin(), ids.end())};
    } else {
      ThrowBadInput(
          "--kind m2m needs --reference ID, --virtual-frame IDS or --ids (the smallest "
          "id stands for the object)");
    }
  }

  // Calibrations: files, else the store's active ones.
  std::unique_ptr<store::Store> store;
  const bool save = !args.Has("no-save");
  if (save || !args.Value("calibration") || (scenario && !args.Value("handeye"))) {
    store = OpenCliStore(args.Value("db"), /*create=*/save, /*read_only=*/false);
  }
  const StereoRig rig = LoadRig(args, store.get());
  std::optional<Pose> flange_from_camera;
  if (scenario) flange_from_camera = LoadHandEye(args, store.get());

  workflows::MapBuildSessionOptions options;
  options.grabs_per_view = IntOption(args, "grabs", options.grabs_per_view, 1, 100);
  options.plan.views = IntOption(args, "views", options.plan.views, 2, 100);
  if (scenario) options.plan.seed = scenario->seed;
  options.keep_images = save;
  options.build.marker_sigma_px = SigmaPxOption(args, *type);
  // The proposal's limits on a view (and a relation in it) against the others.
  if (args.Value("tolerance-mm")) {
    options.build.max_view_error_mm = options.build.max_relation_change_mm =
        PositiveNumberOption(args, "tolerance-mm");
  }
  if (args.Value("tolerance-deg")) {
    options.build.max_view_error_deg = options.build.max_relation_change_deg =
        PositiveNumberOption(args, "tolerance-deg");
  }
  ThrowIfProblems("map build options", options.Validate());

  const std::optional<std::string> cache_dir = args.Value("model-cache");
  if (cache_dir && std::filesystem::exists(*cache_dir) &&
      !std::filesystem::is_directory(*cache_dir)) {
    ThrowBadInput("--model-cache: '" + *cache_dir + "' exists and is not a folder");
  }
  StderrProgress progress(context.err);
  std::shared_ptr<const detection::ObjectDetector> object;
  if (cad) {
    if (cad->feature_hole < 0 && !cad->holes.empty()) cad->feature_hole = 0;  // the largest rim
    if (cad->feature_hole < 0) {
      options.detection.method = detection::StereoMethod::kSot;  // no hole for SBM-ECT
    }
    const detection::ShapeModelOptions shape;
    auto model_for = [&](const CameraModel& camera) {
      return cache_dir ? detection::LoadOrCreateShapeModel(*cache_dir, cad->mesh, cad->fingerprint,
                                                           camera, shape, progress)
                       : detection::CreateShapeModel(cad->mesh, cad->fingerprint, camera, shape,
                                                     progress);
    };
    detection::ShapeModel left = model_for(rig.left());
    detection::ShapeModel right = model_for(rig.right());
    object = std::make_shared<const detection::ObjectDetector>(std::move(*cad), std::move(left),
                                                               std::move(right), rig);
  }
  const auto marker_detector = MakeMarkerDetector(*type, *size_mm, ids, rig.left().width());
  workflows::MapBuildSession session(rig, marker_detector, object, target, options);

  workflows::MapBuildSessionResult result;
  if (scenario) {
    SimCell cell = MakeSimCell(*scenario, *scenario_path);
    workflows::MapRobotSetup setup;
    setup.flange_from_camera = *flange_from_camera;
    sim::SimulatedRobot* robot = cell.robot.get();
    setup.wait = [robot](double seconds) { robot->AdvanceClock(seconds); };
    result = session.RunLive(*cell.robot, *cell.cameras, setup, {}, progress);
  } else {
    result = session.RunCapture(*captures, {}, progress);
  }
  progress.Finish();

  nlohmann::json json = BuildJson(result);
  std::string text = result.Report() + "\nVerdict: " + result.verdict.Report();
  if (!result.IsUsable()) {
    Emit(args, context, json, text);
    context.err << "waymark-cli map build: no usable map (" << workflows::ToString(result.status)
                << "): " << result.message << "\n";
    return kExitFailure;
  }
  if (save) {
    workflows::MapSaveOptions save_options;
    save_options.workstation = args.Value("workstation").value_or(source_name);
    save_options.name = args.Value("name").value_or("");
    save_options.archive_previous = !args.Has("keep-previous");
    if (object) {
      save_options.object_model_hash = model_hash;
      save_options.object_model_file = model_file;
    }
    const workflows::SavedMap saved = workflows::SaveMapBuild(*store, result, save_options);
    nlohmann::json archived = nlohmann::json::array();
    std::vector<std::string> archived_text;
    for (const store::MapId id : saved.archived) {
      archived.push_back(id.value());
      archived_text.push_back(std::to_string(id.value()));
    }
    json["store"] = {{"database", store->Info().database_path.string()},
                     {"map_id", saved.id.value()},
                     {"workstation", save_options.workstation},
                     {"workstation_created", saved.workstation_created},
                     {"archived", archived}};
    text += "\nsaved as map " + std::to_string(saved.id.value()) + " of workstation '" +
            save_options.workstation + "' in " + store->Info().database_path.string() +
            (saved.archived.empty() ? "" : " (archived map " + Join(archived_text, ", ") + ")") +
            "\n";
  }
  Emit(args, context, json, text);
  return kExitOk;
}

// --- map show --------------------------------------------------------------------------------

int RunShow(const ParsedArgs& args, CommandContext& context) {
  if (args.positionals().size() != 2) ThrowBadInput("expected `map show ID`");
  const store::MapId id(ParsePositive(args.positionals()[1], "map ID"));
  auto store = OpenCliStore(args.Value("db"), false, false);
  const auto record = store->Map(id);
  if (!record)
    ThrowBadInput("map ID: there is no map " + std::to_string(id.value()) + " in the store");
  const mapping::MarkerMap map = workflows::LoadMarkerMap(*store, id);
  const auto station = store->Workstation(record->workstation);
  const std::string station_name = station ? station->name : "?";

  std::ostringstream text;
  text << "map " << id.value() << " '" << record->name << "' of workstation '" << station_name
       << "': " << store::ToString(record->kind) << ", " << store::ToString(record->method)
       << " relations, " << store::ToString(record->status) << ", created "
       << store::FormatUtc(record->created) << "\n";
  if (map.reference_marker)
    text << "  the object is marker " << map.reference_marker->ToString() << "\n";
  if (!map.virtual_frame_markers.empty()) {
    std::vector<std::string> keys;
    for (const auto& k : map.virtual_frame_markers) keys.push_back(k.ToString());
    text << "  the object is the virtual frame of " << Join(keys, ", ") << "\n";
  }
  if (record->object_model.IsValid()) {
    const auto model = store->CadModel(record->object_model);
    if (model)
      text << "  object: " << model->file_name << " (" << model->content_hash.substr(0, 12)
           << "...)\n";
  }
  const store::MapQuality& q = record->quality;
  text << "  views: " << q.accepted_view_count << " of " << q.view_count
       << " accepted; relation spread RMS " << Fixed(q.rms_translation_mm, 3) << " mm / "
       << Fixed(q.rms_rotation_deg, 3) << " deg (worst " << Fixed(q.max_spread_translation_mm, 3)
       << " mm)\n";
  for (const mapping::MarkerRelation& r : map.relations) {
    const Vector6d p = r.marker_from_object.ToXyzMmEulerDeg();
    const std::vector<double> s = SigmaOf(r.covariance);
    text << "  " << r.marker.ToString() << ": marker_from_object xyz_mm [" << Fixed(p[0], 3) << ", "
         << Fixed(p[1], 3) << ", " << Fixed(p[2], 3) << "] abg_deg [" << Fixed(p[3], 3) << ", "
         << Fixed(p[4], 3) << ", " << Fixed(p[5], 3) << "], sigma "
         << Fixed(std::max({s[3], s[4], s[5]}), 4) << " mm / "
         << Fixed(std::max({s[0], s[1], s[2]}), 4) << " deg, " << r.views << " views, spread "
         << Fixed(MmFromM(r.spread_translation_m), 3) << " mm\n";
  }
  // Per view: accepted or rejected with the rule, reason and note (from the observations).
  struct ViewRow {
    bool accepted = true;
    std::string rule, reason, note;
    int grabs = 0, observations = 0;
    bool images = false;
  };
  std::map<int, ViewRow> views;
  for (const store::MapObservationRecord& o : record->observations) {
    ViewRow& row = views[o.view_index];
    ++row.observations;
    row.grabs = std::max(row.grabs, o.grab_index + 1);
    row.images = row.images || !o.image.empty();
    if (o.marker.IsValid() || row.rule.empty()) {
      // A view's marker rows carry its decision (an object row may be a left-out grab).
      if (o.marker.IsValid()) {
        row.accepted = o.accepted;
        row.rule = o.rejection_rule;
        row.reason = o.rejection_reason;
        row.note = o.technician_note;
      }
    }
  }
  nlohmann::json views_json = nlohmann::json::array();
  for (const auto& [index, row] : views) {
    text << "  view " << index << ": " << (row.accepted ? "accepted" : "rejected") << ", "
         << row.grabs << " grabs, " << row.observations << " observations";
    if (!row.rule.empty()) text << "; rule " << row.rule;
    if (!row.reason.empty()) text << ": " << row.reason;
    if (!row.note.empty()) text << " (technician: " << row.note << ")";
    text << "\n";
    views_json.push_back({{"view", index},
                          {"accepted", row.accepted},
                          {"grabs", row.grabs},
                          {"observations", row.observations},
                          {"rejection_rule", row.rule},
                          {"rejection_reason", row.reason},
                          {"technician_note", row.note},
                          {"images", row.images}});
  }
  nlohmann::json json = MarkerMapJson(map);
  json["id"] = id.value();
  json["name"] = record->name;
  json["workstation"] = station_name;
  json["status"] = std::string(store::ToString(record->status));
  json["created_utc"] = store::FormatUtc(record->created);
  json["quality"] = {{"view_count", q.view_count},
                     {"accepted_view_count", q.accepted_view_count},
                     {"rms_translation_mm", q.rms_translation_mm},
                     {"rms_rotation_deg", q.rms_rotation_deg},
                     {"max_spread_translation_mm", q.max_spread_translation_mm},
                     {"max_spread_rotation_deg", q.max_spread_rotation_deg}};
  json["observations"] = record->observations.size();
  json["views"] = views_json;
  Emit(args, context, json, text.str());
  return kExitOk;
}

// --- map check -------------------------------------------------------------------------------

int RunCheck(const ParsedArgs& args, CommandContext& context) {
  if (args.positionals().size() != 2) ThrowBadInput("expected `map check ID --scenario S.json`");
  const store::MapId id(ParsePositive(args.positionals()[1], "map ID"));
  const auto scenario_path = args.Value("scenario");
  const auto captures = args.Value("captures");
  if (scenario_path.has_value() == captures.has_value()) {
    ThrowBadInput("map check needs exactly one of --scenario S.json and --captures DIR");
  }
  if (captures && (args.Value("move-marker") || args.Value("width") || args.Value("height") ||
                   args.Value("seed"))) {
    ThrowBadInput("--move-marker, --width, --height and --seed are options of --scenario");
  }
  auto store = OpenCliStore(args.Value("db"), false, false);
  const mapping::MarkerMap map = workflows::LoadMarkerMap(*store, id);
  const auto record = store->Map(id);
  if (map.relations.empty())
    ThrowBadInput("map ID: map " + std::to_string(id.value()) + " has no relations");
  const markers::MarkerType type = map.relations.front().marker.type;
  double size_mm = 60.0;
  std::vector<int> ids;
  for (const store::MapMarkerRecord& m : record->markers) {
    const auto marker = store->Marker(m.marker);
    if (marker && markers::ParseMarkerType(marker->type) == type) {
      size_mm = marker->size_mm;
      ids.push_back(static_cast<int>(marker->code));
    }
  }
  if (map.reference_marker) ids.push_back(map.reference_marker->id);
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  const int grabs = IntOption(args, "grabs", 5, 1, 100);

  std::optional<sim::Scenario> scenario;
  if (scenario_path) {
    scenario = LoadScenarioOption(*scenario_path, args);
    if (const auto move = args.Value("move-marker")) {
      const auto colon = move->find(':');
      if (colon == std::string::npos)
        ThrowBadInput("--move-marker: expected ID:MM, got '" + *move + "'");
      const int marker_id =
          static_cast<int>(ParsePositive(move->substr(0, colon), "--move-marker ID"));
      double mm = 0.0;
      try {
        mm = std::stod(move->substr(colon + 1));
      } catch (const std::exception&) {
        ThrowBadInput("--move-marker: '" + move->substr(colon + 1) + "' is not a distance in mm");
      }
      bool found = false;
      for (sim::PatternPlacement& p : scenario->workstation.patterns) {
        if (workflows::MarkerTypeOfPattern(p.kind) == type && p.marker_id == marker_id) {
          p.world_from_plane =
              p.world_from_plane * Pose(Eigen::Matrix3d::Identity(),
                                        Eigen::Vector3d(MFromMm(mm), 0.0, 0.0),
                                        p.world_from_plane.source(), p.world_from_plane.source());
          found = true;
        }
      }
      if (!found) {
        ThrowBadInput("--move-marker: the scenario has no " +
                      std::string(markers::MarkerTypeName(type)) + " marker " +
                      std::to_string(marker_id));
      }
    }
  } else if (!std::filesystem::is_directory(*captures)) {
    ThrowBadInput("--captures: '" + *captures + "' is not a directory");
  }
  const StereoRig rig = LoadRig(args, store.get());
  const auto detector = MakeMarkerDetector(type, size_mm, ids, rig.left().width());

  StderrProgress progress(context.err);
  std::vector<markers::StereoDetections> detections;
  if (scenario) {
    // The camera at the scenario's view pose (the start pose of the map build).
    sim::SimulatedCameraPair pair(*scenario);
    pair.Open();
    for (int k = 0; k < grabs; ++k) {
      progress.Report(static_cast<double>(k) / grabs,
                      "grab " + std::to_string(k + 1) + " of " + std::to_string(grabs));
      detections.push_back(markers::DetectStereo(*detector, pair.Grab(), rig));
    }
  } else {
    const calibration::CaptureManifest manifest = calibration::LoadCaptureManifest(*captures);
    std::vector<std::pair<std::string, std::string>> files;
    const calibration::CaptureView& first = manifest.views.front();
    if (!first.pairs.empty()) {
      for (const auto& p : first.pairs) files.emplace_back(p.left, p.right);
    } else {
      for (const auto& v : manifest.views) files.emplace_back(v.left, v.right);
    }
    for (std::size_t k = 0; k < files.size() && static_cast<int>(k) < grabs; ++k) {
      progress.Report(static_cast<double>(k) / files.size(), "pair " + std::to_string(k + 1));
      FramePair frames;
      frames.left = LoadGreyImage((std::filesystem::path(*captures) / files[k].first).string());
      frames.right = LoadGreyImage((std::filesystem::path(*captures) / files[k].second).string());
      if (frames.left.width != rig.left().width() || frames.left.height != rig.left().height()) {
        ThrowBadInput("--captures: " + files[k].first + " is " + std::to_string(frames.left.width) +
                      " x " + std::to_string(frames.left.height) +
                      ", but the stereo calibration is for " + std::to_string(rig.left().width()) +
                      " x " + std::to_string(rig.left().height()));
      }
      detections.push_back(markers::DetectStereo(*detector, frames, rig));
    }
  }
  progress.Finish();
  mapping::LocateOptions locate;
  locate.marker_sigma_px = SigmaPxOption(args, type);
  const mapping::MapCheckResult check = mapping::CheckMap(map, rig, detections, locate);

  std::ostringstream text;
  text << "map " << id.value() << ": " << mapping::ToString(check.status) << ": " << check.message
       << "\n";
  nlohmann::json markers_json = nlohmann::json::array();
  std::vector<std::string> moved;
  for (const mapping::MarkerCheck& m : check.markers) {
    text << "  " << m.marker.ToString() << ": "
         << (!m.seen   ? "not seen"
             : m.moved ? "moved"
                       : "in place");
    if (m.seen) {
      text << " (" << Fixed(m.moved_mm, 3) << " mm, " << Fixed(m.moved_deg, 3) << " deg, "
           << Fixed(m.mahalanobis, 1) << " sigma)";
    }
    if (!m.message.empty()) text << ": " << m.message;
    text << "\n";
    if (m.moved) moved.push_back(m.marker.ToString());
    markers_json.push_back({{"marker", m.marker.ToString()},
                            {"seen", m.seen},
                            {"moved", m.moved},
                            {"moved_mm", m.moved_mm},
                            {"moved_deg", m.moved_deg},
                            {"mahalanobis", m.mahalanobis},
                            {"message", m.message}});
  }
  nlohmann::json json = {{"map_id", id.value()},       {"status", mapping::ToString(check.status)},
                         {"holds", check.holds()},     {"message", check.message},
                         {"grabs", detections.size()}, {"moved", moved},
                         {"markers", markers_json}};
  if (check.located.camera_from_object) {
    json["camera_from_object"] = PoseJson(*check.located.camera_from_object);
  }
  Emit(args, context, json, text.str());
  return check.holds() ? kExitOk : kExitFailure;
}

int RunMap(const std::vector<std::string>& raw, CommandContext& context) {
  const ParsedArgs args(
      raw,
      OptionSpec{{"scenario",     "captures",     "kind",          "type",        "ids",
                  "size-mm",      "reference",    "virtual-frame", "cad",         "model-cache",
                  "calibration",  "handeye",      "rig",           "robot",       "views",
                  "grabs",        "width",        "height",        "seed",        "workstation",
                  "name",         "db",           "out",           "move-marker", "sigma-px",
                  "tolerance-mm", "tolerance-deg"},
                 {"json", "no-save", "keep-previous"}});
  if (args.positionals().empty()) ThrowBadInput("map needs a subcommand: build, show or check");
  const std::string& sub = args.positionals()[0];
  if (sub == "build") {
    if (args.positionals().size() != 1) ThrowBadInput("map build takes no positional arguments");
    if (args.Value("move-marker")) ThrowBadInput("--move-marker is an option of map check");
    return RunBuild(args, context);
  }
  if (sub == "show") {
    for (const char* option : {"scenario", "captures", "calibration", "handeye", "move-marker"}) {
      if (args.Value(option))
        ThrowBadInput(std::string("--") + option + " is not an option of map show");
    }
    return RunShow(args, context);
  }
  if (sub == "check") return RunCheck(args, context);
  ThrowBadInput("unknown map subcommand '" + sub + "' (expected build, show or check)");
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"map", "build, show and check marker maps (M2O, M2M) in the store", kUsage, RunMap});

}  // namespace
}  // namespace waymark::cli
