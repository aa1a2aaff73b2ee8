// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli sim capture --scenario S.json --out DIR --kind stereo|handeye [--views N]
//                          [--width W --height H]`
// Renders a capture directory from the simulator: the scenario's first calibration plate
// (calibration_plate, chessboard or charuco pattern) seen by the stereo pair from N views, the
// manifest capture.json, plate.json (the plate description of what was rendered) and, beside
// them for tests and experiments only, ground_truth.json and scenario.json.
//   stereo:  the plate moved and tilted in front of a still camera pair (as the thesis's 5.2: a
//            third of the views flat, the rest tilted up to ±35°), plate centre spread over the
//            image (partly outside it for circle and ChArUco plates), distances 420–480 mm.
//   handeye: the simulated UR10 (with the scenario's robot errors) drives the automatic hand-eye
//            poses of engine/workflows/hand_eye_poses.h; the manifest holds the poses the
//            controller reports, the images show the true ones.

#include "app/cli/commands/sim_capture.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>

#include "app/cli/args.h"
#include "app/cli/cli_output.h"
#include "engine/calibration/capture.h"
#include "engine/calibration/plate_description.h"
#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/robot/kinematics.h"
#include "engine/sim/ground_truth.h"
#include "engine/sim/scenario.h"
#include "engine/sim/sim_robot.h"
#include "engine/sim/simulated_camera_pair.h"
#include "engine/workflows/hand_eye_poses.h"

namespace waymark::cli {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
using namespace waymark::workflows;    // PlanHandEyePoses

const char* const kSimCaptureUsage =
    "  waymark-cli sim capture --scenario S.json --out DIR --kind stereo|handeye [--views N]\n"
    "                          [--width W --height H] [--seed N]\n"
    "      Renders a capture directory (docs/capture.md): view_NNN_left/right.png, capture.json,\n"
    "      plate.json, and ground_truth.json + scenario.json beside them. stereo: the scenario's\n"
    "      first plate moved and tilted in front of the pair (default 12 views); handeye: the\n"
    "      simulated robot drives the automatic hand-eye poses (default 10).\n";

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

// The plate description a detector needs for the rendered pattern.
PlateDescription DescribePlate(const sim::PatternPlacement& p) {
  PlateDescription plate;
  switch (p.kind) {
    case sim::PatternKind::kCalibrationPlate:
      plate.kind = PlateKind::kCircleMarks;
      plate.circle.name = p.name;
      plate.circle.rows = p.plate.rows;
      plate.circle.cols = p.plate.cols;
      plate.circle.pitch_m = MFromMm(p.plate.pitch_mm);
      plate.circle.mark_diameter_m = MFromMm(p.plate.mark_diameter_mm);
      plate.circle.frame_size_m = MFromMm(p.plate.frame_size_mm);
      plate.circle.frame_width_m = MFromMm(p.plate.frame_width_mm);
      plate.circle.tolerance_m = MFromMm(p.plate.tolerance_mm);
      break;
    case sim::PatternKind::kChessboard:
      plate.kind = PlateKind::kChessboard;
      plate.chessboard.name = p.name;
      plate.chessboard.squares_x = p.chessboard.squares_x;
      plate.chessboard.squares_y = p.chessboard.squares_y;
      plate.chessboard.square_m = MFromMm(p.chessboard.square_mm);
      plate.chessboard.tolerance_m = MFromMm(p.chessboard.tolerance_mm);
      break;
    case sim::PatternKind::kCharuco:
      plate.kind = PlateKind::kCharuco;
      plate.charuco.name = p.name;
      plate.charuco.squares_x = p.charuco.squares_x;
      plate.charuco.squares_y = p.charuco.squares_y;
      plate.charuco.square_m = MFromMm(p.charuco.square_mm);
      plate.charuco.marker_m = MFromMm(p.charuco.marker_mm);
      plate.charuco.dictionary = p.charuco.dictionary;
      plate.charuco.tolerance_m = MFromMm(p.charuco.tolerance_mm);
      break;
    default:
      ThrowBadInput("pattern '" + p.name + "' is not a calibration plate");
  }
  return plate;
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write " + path.string());
}

// Left camera poses in the plate frame for the stereo capture (thesis 5.2: flat and tilted
// placements). The left camera aims half a baseline beside the plate centre so that both
// cameras see the plate.
// Plates whose detector takes partly visible plates (circle marks, ChArUco) are spread over the
// whole image, as the coverage advice asks; a chessboard must stay wholly in view.
std::vector<Pose> StereoPlateFromCamera(int views, std::uint64_t seed, double half_baseline_m,
                                        bool partial_views_ok) {
  const double spread_x = partial_views_ok ? 0.15 : 0.06;
  const double spread_y = partial_views_ok ? 0.11 : 0.04;
  Random rng(MixSeed(seed, HashName("sim capture stereo")));
  std::vector<Pose> poses;
  for (int k = 0; k < views; ++k) {
    const bool flat = k < (views + 2) / 3;
    const double tilt_x = flat ? 0.0 : rng.Uniform(-35.0, 35.0);
    const double tilt_y = flat ? 0.0 : rng.Uniform(-35.0, 35.0);
    const double spin = rng.Uniform(-180.0, 180.0);
    const double x = rng.Uniform(-spread_x, spread_x);
    const double y = rng.Uniform(-spread_y, spread_y);
    const double distance = rng.Uniform(0.42, 0.48);
    const Eigen::Matrix3d r =
        RotationFromEuler({RadFromDeg(tilt_x), RadFromDeg(tilt_y), RadFromDeg(spin)}) *
        Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
    poses.emplace_back(r, r * Eigen::Vector3d(-half_baseline_m - x, -y, -distance));
  }
  return poses;
}

}  // namespace

int RunSimCapture(const std::vector<std::string>& raw, CommandContext& context) {
  const ParsedArgs args(
      raw, OptionSpec{{"scenario", "out", "kind", "views", "width", "height", "seed"}, {}});
  if (args.positionals().size() != 1) ThrowBadInput("sim capture takes no extra arguments");
  const std::string kind = args.Required("kind");
  if (kind != "stereo" && kind != "handeye") {
    ThrowBadInput("--kind: expected stereo or handeye, got '" + kind + "'");
  }
  const bool handeye = kind == "handeye";
  sim::Scenario scenario = sim::LoadScenario(args.Required("scenario"));
  const std::filesystem::path out = args.Required("out");
  const long long views = args.Integer("views").value_or(handeye ? 10 : 12);
  if (views < 3 || views > 500) {
    ThrowBadInput("--views: must be in [3, 500], got " + std::to_string(views));
  }
  ApplyResolutionAndSeed(args, 64, scenario);
  const sim::PatternPlacement* plate_pattern = nullptr;
  for (const auto& p : scenario.workstation.patterns) {
    if (p.kind == sim::PatternKind::kCalibrationPlate || p.kind == sim::PatternKind::kChessboard ||
        p.kind == sim::PatternKind::kCharuco) {
      plate_pattern = &p;
      break;
    }
  }
  if (plate_pattern == nullptr) {
    ThrowBadInput(args.Required("scenario") +
                         ": workstation.patterns: no calibration plate (kind calibration_plate, "
                         "chessboard or charuco) to capture");
  }
  const PlateDescription plate = DescribePlate(*plate_pattern);
  const Pose world_from_plate = plate_pattern->world_from_plane.WithFrames({}, {});
  std::error_code error;
  std::filesystem::create_directories(out, error);
  if (error) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "cannot create '" + out.string() + "': " + error.message());
  }

  const Pose flange_from_camera = scenario.rig.flange_from_camera.WithFrames({}, {});
  const Pose world_from_base = scenario.world_from_base.WithFrames({}, {});
  Pose world_from_left = scenario.world_from_camera_view.WithFrames({}, {});
  std::unique_ptr<sim::SimulatedRobot> robot;
  std::vector<robot::JointVector> joints;
  std::vector<Pose> stereo_poses;
  if (handeye) {
    const Pose plate_from_start(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                                Eigen::Vector3d(-0.057, 0.0, 0.45));
    const Pose base_from_flange = world_from_base.inverse() * world_from_plate * plate_from_start *
                                  flange_from_camera.inverse();
    const robot::Ur10Kinematics kinematics;
    const auto ik = kinematics.Solve(base_from_flange.WithFrames(Frame::Base(), Frame::Flange()));
    if (ik.solutions.empty()) {
      throw std::runtime_error("the robot cannot reach the start pose 450 mm above the plate '" +
                               plate_pattern->name + "'; place the plate within the UR10's reach");
    }
    robot::JointVector start = ik.solutions.front().joints;
    for (const auto& s : ik.solutions) {
      if (s.shoulder == robot::ShoulderBranch::kPlus && s.elbow == robot::ElbowBranch::kPlus &&
          s.wrist == robot::WristBranch::kPlus) {
        start = s.joints;
      }
    }
    robot = std::make_unique<sim::SimulatedRobot>(scenario.robot, scenario.seed, start);
    HandEyePosePlanOptions plan_options;
    plan_options.pose_count = static_cast<int>(views);
    plan_options.seed = scenario.seed;
    plan_options.candidates = std::max(800, 10 * static_cast<int>(views));
    const HandEyePosePlan plan =
        PlanHandEyePoses(kinematics, start, world_from_base.inverse() * world_from_plate,
                         flange_from_camera, plan_options);
    if (!plan.ok) throw std::runtime_error("hand-eye pose planning failed: " + plan.message);
    for (const PlannedPose& p : plan.poses) joints.push_back(p.joints);
  } else {
    const double half_baseline = 0.5 * scenario.rig.left_from_right.translation().norm();
    stereo_poses = StereoPlateFromCamera(static_cast<int>(views), scenario.seed, half_baseline,
                                         plate.kind != PlateKind::kChessboard);
  }
  sim::SimulatedRobot* robot_ptr = robot.get();
  sim::SimulatedCameraPair pair(scenario, [&]() {
    if (robot_ptr != nullptr) {
      return world_from_base * robot_ptr->TrueBaseFromFlange().WithFrames({}, {}) *
             flange_from_camera;
    }
    return world_from_left;
  });
  pair.Open();

  CaptureManifest manifest;
  manifest.kind = handeye ? CaptureKind::kHandEye : CaptureKind::kStereo;
  manifest.source =
      "waymark-cli sim capture (simulator, seed " + std::to_string(scenario.seed) + ")";
  nlohmann::json truth_views = nlohmann::json::array();
  const int n = handeye ? static_cast<int>(joints.size()) : static_cast<int>(stereo_poses.size());
  for (int k = 0; k < n; ++k) {
    context.err << "[sim capture] rendering view " << (k + 1) << " of " << n << "\n";
    nlohmann::json truth_view;
    CaptureView view;
    if (handeye) {
      const robot::MoveResult move = robot->MoveJ(joints[static_cast<std::size_t>(k)]);
      if (!move.Moved() && move.status != robot::MoveStatus::kIgnoredTooSmall) {
        throw std::runtime_error("the simulated robot did not reach hand-eye pose " +
                                 std::to_string(k + 1) + ": " + move.message);
      }
      robot->AdvanceClock(1.0);  // let the vibration settle
      view.base_from_flange = robot->BaseFromFlange().WithFrames({}, {});
      truth_view["base_from_flange_reported"] = PoseJson(*view.base_from_flange);
      truth_view["base_from_flange_true"] =
          PoseJson(robot->TrueBaseFromFlange().WithFrames({}, {}));
      world_from_left =
          world_from_base * robot->TrueBaseFromFlange().WithFrames({}, {}) * flange_from_camera;
    } else {
      world_from_left = world_from_plate * stereo_poses[static_cast<std::size_t>(k)];
    }
    const FramePair frames = pair.Grab();
    char name[64];
    std::snprintf(name, sizeof(name), "view_%03d_left.png", k);
    view.left = name;
    std::snprintf(name, sizeof(name), "view_%03d_right.png", k);
    view.right = name;
    SaveGreyImage(out / view.left, frames.left);
    SaveGreyImage(out / view.right, frames.right);
    truth_view["left"] = view.left;
    truth_view["camera_from_plate"] = PoseJson(world_from_left.inverse() * world_from_plate);
    truth_views.push_back(truth_view);
    manifest.views.push_back(view);
  }
  SaveCaptureManifest(out, manifest);
  WriteText(out / "plate.json", ToJson(plate));
  const sim::GroundTruth truth = pair.Truth();
  nlohmann::json features = nlohmann::json::array();
  for (const auto& plane : truth.planes) {
    if (plane.name != plate_pattern->name) continue;
    for (const auto& f : plane.features) {
      features.push_back(
          {{"name", f.name},
           {"nominal_mm", {MmFromM(f.nominal_in_plane.x()), MmFromM(f.nominal_in_plane.y())}},
           {"true_mm", {MmFromM(f.true_in_plane.x()), MmFromM(f.true_in_plane.y())}}});
    }
  }
  const nlohmann::json root = {
      {"note", "ground truth of the simulated capture, for tests and experiments only"},
      {"kind", kind},
      {"plate", plate_pattern->name},
      {"plate_kind", ToString(plate.kind)},
      {"left", CameraJson(truth.left)},
      {"right", CameraJson(truth.right)},
      {"right_from_left", PoseJson(truth.right_from_left)},
      {"flange_from_camera", PoseJson(flange_from_camera)},
      {"base_from_plate", PoseJson(world_from_base.inverse() * world_from_plate)},
      {"plate_features", features},
      {"views", truth_views}};
  WriteText(out / "ground_truth.json", root.dump(2) + "\n");
  WriteText(out / "scenario.json", sim::ScenarioToJson(scenario));
  context.out << "rendered " << n << " " << kind << " views of '" << plate_pattern->name << "' ("
              << ToString(plate.kind) << ") at " << scenario.rig.left.width_px << " x "
              << scenario.rig.left.height_px << " into " << out.string() << "\n"
              << "  capture.json, plate.json, ground_truth.json, scenario.json\n";
  return kExitOk;
}

}  // namespace waymark::cli
