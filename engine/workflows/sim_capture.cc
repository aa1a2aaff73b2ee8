// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/sim_capture.h"

#include <cstdio>
#include <fstream>
#include <memory>

#include "engine/cad/cad_model.h"
#include "engine/cad/mesh.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/robot/kinematics.h"
#include "engine/sim/sim_robot.h"
#include "engine/sim/simulated_camera_pair.h"

namespace waymark::workflows {
using calibration::CaptureKind;
using calibration::PlateDescription;
using calibration::PlateKind;

bool IsCalibrationPlate(sim::PatternKind kind) {
  return kind == sim::PatternKind::kCalibrationPlate || kind == sim::PatternKind::kChessboard ||
         kind == sim::PatternKind::kCharuco;
}

const sim::PatternPlacement* FindCalibrationPlate(const sim::Scenario& scenario) {
  for (const auto& p : scenario.workstation.patterns) {
    if (IsCalibrationPlate(p.kind)) return &p;
  }
  return nullptr;
}

PlateDescription DescribeScenarioPlate(const sim::PatternPlacement& p) {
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
      return plate;
    case sim::PatternKind::kChessboard:
      plate.kind = PlateKind::kChessboard;
      plate.chessboard.name = p.name;
      plate.chessboard.squares_x = p.chessboard.squares_x;
      plate.chessboard.squares_y = p.chessboard.squares_y;
      plate.chessboard.square_m = MFromMm(p.chessboard.square_mm);
      plate.chessboard.tolerance_m = MFromMm(p.chessboard.tolerance_mm);
      return plate;
    case sim::PatternKind::kCharuco:
      plate.kind = PlateKind::kCharuco;
      plate.charuco.name = p.name;
      plate.charuco.squares_x = p.charuco.squares_x;
      plate.charuco.squares_y = p.charuco.squares_y;
      plate.charuco.square_m = MFromMm(p.charuco.square_mm);
      plate.charuco.marker_m = MFromMm(p.charuco.marker_mm);
      plate.charuco.dictionary = p.charuco.dictionary;
      plate.charuco.tolerance_m = MFromMm(p.charuco.tolerance_mm);
      return plate;
    default:
      ThrowBadInput("pattern '" + p.name +
                    "' is not a calibration plate (expected kind calibration_plate, chessboard "
                    "or charuco)");
  }
}

std::vector<std::string> SimCaptureOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(views >= 3 && views <= 500, "views", views, "must be in [3, 500]");
  if (kind == calibration::CaptureKind::kMap) {
    check(map_grabs >= 1 && map_grabs <= 100, "map_grabs", map_grabs, "must be in [1, 100]");
    check(views <= 100, "views", views, "must be <= 100 for a map capture");
    MapViewPlanOptions plan = map_plan;
    plan.views = std::min(views, 100);
    if (plan.candidates < plan.views) plan.candidates = plan.views;
    for (const std::string& p : plan.Validate()) problems.push_back("map_plan." + p);
  }
  // Hand-eye captures check their poses with the stereo options too.
  for (const std::string& p : stereo.Validate()) problems.push_back("stereo." + p);
  return problems;
}

namespace {

constexpr double kHandEyeStartDistanceM = 0.45;  // the thesis's working distance

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) {
    throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write '" + path.string() + "'");
  }
}

// The automatic hand-eye poses, each checked like a stereo placement (sim::CheckStereoPlacement
// at the nominal pose: both cameras see the plate whole). When some are not, more poses are
// planned and the visible ones taken, evenly along the driving order.
HandEyePosePlan PlanVisibleHandEyePoses(const sim::Scenario& scenario,
                                        const pattern::PlanarPattern& plate,
                                        const robot::Ur10Kinematics& kinematics,
                                        const robot::JointVector& start,
                                        const Pose& base_from_plate, const Pose& flange_from_camera,
                                        double aim_x_m, const SimCaptureOptions& options) {
  sim::StereoCapturePlanOptions check = options.stereo;
  check.max_view_angle_deg = 89.0;  // the hand-eye plan has its own tilts: the face only has
                                    // to be towards both cameras
  int unseen = 0;
  std::string problem;
  for (int count = options.views; count <= 4 * options.views; count = count * 3 / 2 + 1) {
    HandEyePosePlanOptions plan_options;
    plan_options.pose_count = count;
    plan_options.aim_offset_x_m = aim_x_m;
    plan_options.seed = scenario.seed;
    plan_options.candidates = std::max(800, 10 * count);
    HandEyePosePlan plan =
        PlanHandEyePoses(kinematics, start, base_from_plate, flange_from_camera, plan_options);
    if (!plan.ok) throw std::runtime_error("hand-eye pose planning failed: " + plan.message);
    std::vector<PlannedPose> visible;
    unseen = 0;
    for (const PlannedPose& p : plan.poses) {
      const Pose left_from_plate =
          (p.base_from_flange.WithFrames({}, {}) * flange_from_camera).inverse() * base_from_plate;
      const sim::PlacementVisibility v =
          sim::CheckStereoPlacement(scenario, plate, left_from_plate, check);
      if (v.visible) {
        visible.push_back(p);
      } else {
        ++unseen;
        problem = v.problem;
      }
    }
    if (static_cast<int>(visible.size()) < options.views) continue;
    if (unseen > 0) {
      std::vector<PlannedPose> chosen;
      for (int i = 0; i < options.views; ++i) {
        chosen.push_back(visible[static_cast<std::size_t>(i) * visible.size() / options.views]);
      }
      plan.poses = std::move(chosen);
      plan.message +=
          "; " + std::to_string(unseen) + " of " + std::to_string(count) +
          " planned poses did not show the plate whole to both cameras and were left out";
    }
    return plan;
  }
  ThrowBadInput("the hand-eye poses do not show plate '" + plate.name() +
                "' whole to both cameras (" + std::to_string(unseen) +
                " planned poses missed it; last: " + problem +
                "); use a smaller plate or a lens with a wider field of view");
}

std::string ViewName(int k, const char* side) {
  char name[64];
  std::snprintf(name, sizeof(name), "view_%03d_%s.png", k, side);
  return name;
}

std::string PairName(int k, int g, const char* side) {
  char name[64];
  std::snprintf(name, sizeof(name), "view_%03d_%02d_%s.png", k, g, side);
  return name;
}

void CreateDirectory(const std::filesystem::path& directory) {
  std::error_code error;
  std::filesystem::create_directories(directory, error);
  if (error) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "cannot create '" + directory.string() + "': " + error.message());
  }
}

// A map capture: the robot from the scenario's view pose through PlanMapViews (planned from the
// true part and marker poses, which is what the start detections would give), K pairs per view.
SimCaptureResult RenderMapCapture(const sim::Scenario& scenario,
                                  const std::filesystem::path& directory,
                                  const SimCaptureOptions& options, const CancellationToken& cancel,
                                  ProgressSink& progress) {
  SimCaptureResult result;
  result.directory = directory;
  const Pose flange_from_camera = scenario.rig.flange_from_camera.WithFrames({}, {});
  const Pose world_from_base = scenario.world_from_base.WithFrames({}, {});
  result.flange_from_camera = flange_from_camera;
  result.world_from_base = world_from_base;
  std::vector<const sim::PatternPlacement*> marker_patterns;
  for (const auto& p : scenario.workstation.patterns) {
    if (MarkerTypeOfPattern(p.kind)) marker_patterns.push_back(&p);
  }
  if (marker_patterns.empty()) {
    ThrowBadInput(
        "workstation.patterns: no markers (kind fpm, square_marker, apriltag, aruco or qrcm) for "
        "a map capture; add the markers around the part");
  }
  const Pose world_from_start = scenario.world_from_camera_view.WithFrames({}, {});
  const robot::Ur10Kinematics kinematics;
  const Pose base_from_flange_start =
      world_from_base.inverse() * world_from_start * flange_from_camera.inverse();
  const auto ik =
      kinematics.Solve(base_from_flange_start.WithFrames(Frame::Base(), Frame::Flange()));
  if (ik.solutions.empty()) {
    throw std::runtime_error(
        "the robot cannot reach the scenario's view pose (view_world_from_camera); place the "
        "workstation within the UR10's reach");
  }
  robot::JointVector start = ik.solutions.front().joints;
  for (const auto& s : ik.solutions) {
    if (s.shoulder == robot::ShoulderBranch::kPlus && s.elbow == robot::ElbowBranch::kPlus &&
        s.wrist == robot::WristBranch::kPlus) {
      start = s.joints;
    }
  }
  auto robot = std::make_unique<sim::SimulatedRobot>(scenario.robot, scenario.seed, start);
  sim::SimulatedRobot* r = robot.get();
  sim::SimulatedCameraPair pair(scenario, [&]() {
    return world_from_base * r->TrueBaseFromFlange().WithFrames({}, {}) * flange_from_camera;
  });
  pair.Open();
  const sim::GroundTruth start_truth = pair.Truth();
  const StereoRig rig(start_truth.left, start_truth.right, start_truth.right_from_left);

  // The planner's input from the truth at the start pose.
  const Pose camera_from_world = start_truth.world_from_left.WithFrames({}, {}).inverse();
  MapPlanInput in;
  in.base_from_flange_start = robot->BaseFromFlange();
  in.joints_start = robot->Joints();
  in.flange_from_camera = flange_from_camera;
  in.rig = rig;
  in.kinematics = kinematics;
  for (const sim::PatternPlacement* p : marker_patterns) {
    markers::MarkerPose3d m;
    m.type = *MarkerTypeOfPattern(p->kind);
    m.id = p->marker_id;
    m.camera_from_marker = camera_from_world * p->world_from_plane.WithFrames({}, {});
    in.markers_start.push_back(m);
    in.layouts.push_back(markers::SquareCornerLayout(m.type, m.id, MFromMm(p->marker_size_mm)));
  }
  for (const sim::PlaneTruth& plane : start_truth.planes) {
    for (const sim::PatternPlacement* p : marker_patterns) {
      if (p->name == plane.name) result.markers.push_back(plane);
    }
  }
  if (!start_truth.parts.empty()) {
    result.world_from_object = start_truth.parts.front().world_from_object.WithFrames({}, {});
    in.camera_from_object_start = camera_from_world * *result.world_from_object;
    const cad::CadModel cad = [&] {
      const std::string& file = scenario.workstation.parts.front().cad_model;
      if (file == "builtin:demo_cad") {
        return cad::ModelFromMesh(cad::MakeDemoPart(cad::DemoCadPartOptions()), "demo_part");
      }
      cad::CadImportOptions import;
      import.metres_per_unit = scenario.workstation.parts.front().metres_per_unit;
      return cad::ImportCadModel(scenario.ResolvePath(file), import);
    }();
    const Eigen::Vector3d lo = cad.mesh.BoundsMin(), hi = cad.mesh.BoundsMax();
    for (int c = 0; c < 8; ++c) {
      in.object_points_m.emplace_back(c & 1 ? hi.x() : lo.x(), c & 2 ? hi.y() : lo.y(),
                                      c & 4 ? hi.z() : lo.z());
    }
  } else {
    in.camera_from_object_start = in.markers_start.front().camera_from_marker;
  }
  MapViewPlanOptions plan_options = options.map_plan;
  plan_options.views = options.views;
  plan_options.seed = scenario.seed;
  plan_options.candidates = std::max(plan_options.candidates, options.views);
  result.map_plan = PlanMapViews(in, plan_options);
  if (!result.map_plan.ok) ThrowBadInput("map views: " + result.map_plan.message);

  CreateDirectory(directory);
  result.manifest.kind = calibration::CaptureKind::kMap;
  result.manifest.source =
      options.source.empty() ? "simulator, seed " + std::to_string(scenario.seed) : options.source;
  const int n = static_cast<int>(result.map_plan.views.size());
  for (int k = 0; k < n; ++k) {
    cancel.ThrowIfCancelled();
    progress.Report(static_cast<double>(k) / n,
                    "rendering view " + std::to_string(k + 1) + " of " + std::to_string(n));
    const robot::MoveResult move =
        robot->MoveL(result.map_plan.views[static_cast<std::size_t>(k)].base_from_flange);
    if (!move.Moved() && move.status != robot::MoveStatus::kIgnoredTooSmall) {
      throw std::runtime_error("the simulated robot did not reach map view " +
                               std::to_string(k + 1) + ": " + move.message);
    }
    robot->AdvanceClock(1.0);  // let the vibration settle
    calibration::CaptureView view;
    view.base_from_flange = robot->BaseFromFlange().WithFrames({}, {});
    SimViewTruth truth;
    truth.base_from_flange_reported = *view.base_from_flange;
    truth.base_from_flange_true = robot->TrueBaseFromFlange().WithFrames({}, {});
    for (int g = 0; g < options.map_grabs; ++g) {
      const FramePair frames = pair.Grab();
      calibration::CapturePair names{PairName(k, g, "left"), PairName(k, g, "right")};
      SaveGreyImage(directory / names.left, frames.left);
      SaveGreyImage(directory / names.right, frames.right);
      view.pairs.push_back(names);
    }
    view.left = view.pairs.front().left;
    view.right = view.pairs.front().right;
    truth.left = view.left;
    truth.right = view.right;
    truth.left_from_plate = Pose();
    if (result.world_from_object) {
      truth.left_from_object = pair.TrueWorldFromLeft().inverse() * *result.world_from_object;
    }
    result.views.push_back(std::move(truth));
    result.manifest.views.push_back(std::move(view));
  }
  calibration::SaveCaptureManifest(directory, result.manifest);
  WriteText(directory / "scenario.json", sim::ScenarioToJson(scenario));
  result.left = start_truth.left;
  result.right = start_truth.right;
  result.right_from_left = start_truth.right_from_left;
  result.summary = "rendered " + std::to_string(n) + " map views of " +
                   std::to_string(options.map_grabs) + " pairs each (" +
                   std::to_string(marker_patterns.size()) + " markers" +
                   (result.world_from_object ? ", part '" + start_truth.parts.front().name + "'"
                                             : std::string(", no part")) +
                   ") at " + std::to_string(scenario.rig.left.width_px) + " x " +
                   std::to_string(scenario.rig.left.height_px) + " into " + directory.string() +
                   "\n  " + result.map_plan.message;
  progress.Report(1.0, "rendered");
  return result;
}

}  // namespace

SimHandEyeStart PlanSimHandEyeStart(const sim::Scenario& scenario,
                                    const sim::PatternPlacement& plate) {
  SimHandEyeStart start;
  const Pose flange_from_camera = scenario.rig.flange_from_camera.WithFrames({}, {});
  start.base_from_plate = scenario.world_from_base.WithFrames({}, {}).inverse() *
                          plate.world_from_plane.WithFrames({}, {});
  // Aim where both cameras look (the planner's default of half a baseline only suits a parallel
  // rig; with a 16 mm lens it put the plate at the border of the toed-in pair's view).
  start.aim_offset_x_m = sim::SharedViewMiddle(scenario, kHandEyeStartDistanceM).x();
  const Pose plate_from_start(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                              Eigen::Vector3d(-start.aim_offset_x_m, 0.0, kHandEyeStartDistanceM));
  const Pose base_from_flange =
      start.base_from_plate * plate_from_start * flange_from_camera.inverse();
  const robot::Ur10Kinematics kinematics;
  const auto ik = kinematics.Solve(base_from_flange.WithFrames(Frame::Base(), Frame::Flange()));
  if (ik.solutions.empty()) {
    throw std::runtime_error("the robot cannot reach the start pose 450 mm above the plate '" +
                             plate.name + "'; place the plate within the UR10's reach");
  }
  start.joints = ik.solutions.front().joints;
  for (const auto& s : ik.solutions) {
    if (s.shoulder == robot::ShoulderBranch::kPlus && s.elbow == robot::ElbowBranch::kPlus &&
        s.wrist == robot::WristBranch::kPlus) {
      start.joints = s.joints;
    }
  }
  return start;
}

SimCaptureResult RenderSimCapture(const sim::Scenario& scenario,
                                  const std::filesystem::path& directory,
                                  const SimCaptureOptions& options, const CancellationToken& cancel,
                                  ProgressSink& progress) {
  ThrowIfProblems("sim capture options", options.Validate());
  if (options.kind == CaptureKind::kMap) {
    return RenderMapCapture(scenario, directory, options, cancel, progress);
  }
  const sim::PatternPlacement* plate_pattern = FindCalibrationPlate(scenario);
  if (plate_pattern == nullptr) {
    ThrowBadInput(
        "workstation.patterns: no calibration plate (kind calibration_plate, chessboard or "
        "charuco) to capture; add one to the scenario");
  }
  const bool handeye = options.kind == CaptureKind::kHandEye;
  SimCaptureResult result;
  result.directory = directory;
  result.plate = DescribeScenarioPlate(*plate_pattern);
  result.plate_name = plate_pattern->name;

  const Pose world_from_plate = plate_pattern->world_from_plane.WithFrames({}, {});
  const Pose flange_from_camera = scenario.rig.flange_from_camera.WithFrames({}, {});
  const Pose world_from_base = scenario.world_from_base.WithFrames({}, {});
  result.flange_from_camera = flange_from_camera;
  result.world_from_base = world_from_base;
  result.base_from_plate = world_from_base.inverse() * world_from_plate;

  // The camera pair follows the robot (hand-eye) or the planned placement (stereo).
  std::unique_ptr<sim::SimulatedRobot> robot;
  Pose world_from_left = scenario.world_from_camera_view.WithFrames({}, {});
  sim::SimulatedCameraPair pair(scenario, [&]() {
    if (robot) {
      return world_from_base * robot->TrueBaseFromFlange().WithFrames({}, {}) * flange_from_camera;
    }
    return world_from_left;
  });
  const sim::ScenePlane* plane = pair.scene().FindPlane(plate_pattern->name);
  Require(plane != nullptr, "the scene lacks the plate pattern " + plate_pattern->name);

  progress.Report(0.0, "planning the views");
  std::vector<robot::JointVector> joints;
  if (handeye) {
    const robot::Ur10Kinematics kinematics;
    const SimHandEyeStart start_pose = PlanSimHandEyeStart(scenario, *plate_pattern);
    const robot::JointVector& start = start_pose.joints;
    const double aim_x_m = start_pose.aim_offset_x_m;
    robot = std::make_unique<sim::SimulatedRobot>(scenario.robot, scenario.seed, start);
    result.hand_eye_plan =
        PlanVisibleHandEyePoses(scenario, plane->pattern, kinematics, start, result.base_from_plate,
                                flange_from_camera, aim_x_m, options);
    for (const PlannedPose& p : result.hand_eye_plan.poses) joints.push_back(p.joints);
  } else {
    sim::StereoCapturePlanOptions plan_options = options.stereo;
    plan_options.view_count = options.views;
    plan_options.seed = scenario.seed;
    result.stereo_plan = sim::PlanStereoCapture(scenario, plane->pattern, plan_options);
  }

  std::error_code error;
  std::filesystem::create_directories(directory, error);
  if (error) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "cannot create '" + directory.string() + "': " + error.message());
  }
  pair.Open();
  result.manifest.kind = options.kind;
  result.manifest.source =
      options.source.empty() ? "simulator, seed " + std::to_string(scenario.seed) : options.source;
  const int n = handeye ? static_cast<int>(joints.size())
                        : static_cast<int>(result.stereo_plan.placements.size());
  for (int k = 0; k < n; ++k) {
    cancel.ThrowIfCancelled();
    progress.Report(static_cast<double>(k) / n,
                    "rendering view " + std::to_string(k + 1) + " of " + std::to_string(n));
    SimViewTruth truth;
    calibration::CaptureView view;
    if (handeye) {
      const robot::MoveResult move = robot->MoveJ(joints[static_cast<std::size_t>(k)]);
      if (!move.Moved() && move.status != robot::MoveStatus::kIgnoredTooSmall) {
        throw std::runtime_error("the simulated robot did not reach hand-eye pose " +
                                 std::to_string(k + 1) + ": " + move.message);
      }
      robot->AdvanceClock(1.0);  // let the vibration settle
      view.base_from_flange = robot->BaseFromFlange().WithFrames({}, {});
      truth.base_from_flange_reported = *view.base_from_flange;
      truth.base_from_flange_true = robot->TrueBaseFromFlange().WithFrames({}, {});
      world_from_left = world_from_base * *truth.base_from_flange_true * flange_from_camera;
    } else {
      world_from_left =
          world_from_plate *
          result.stereo_plan.placements[static_cast<std::size_t>(k)].left_from_plate.inverse();
    }
    const FramePair frames = pair.Grab();
    view.left = ViewName(k, "left");
    view.right = ViewName(k, "right");
    SaveGreyImage(directory / view.left, frames.left);
    SaveGreyImage(directory / view.right, frames.right);
    truth.left = view.left;
    truth.right = view.right;
    truth.left_from_plate = pair.TrueWorldFromLeft().inverse() * world_from_plate;
    result.views.push_back(std::move(truth));
    result.manifest.views.push_back(view);
  }
  calibration::SaveCaptureManifest(directory, result.manifest);
  WriteText(directory / "plate.json", calibration::ToJson(result.plate));
  WriteText(directory / "scenario.json", sim::ScenarioToJson(scenario));

  const sim::GroundTruth truth = pair.Truth();
  result.left = truth.left;
  result.right = truth.right;
  result.right_from_left = truth.right_from_left;
  for (const auto& p : truth.planes) {
    if (p.name == result.plate_name) result.plate_features = p.features;
  }
  result.summary = "rendered " + std::to_string(n) + " " + calibration::ToString(options.kind) +
                   " views of '" + result.plate_name + "' (" +
                   calibration::ToString(result.plate.kind) + ") at " +
                   std::to_string(scenario.rig.left.width_px) + " x " +
                   std::to_string(scenario.rig.left.height_px) + " into " + directory.string() +
                   "\n  " + (handeye ? result.hand_eye_plan.message : result.stereo_plan.summary);
  progress.Report(1.0, "rendered");
  return result;
}

std::optional<markers::MarkerType> MarkerTypeOfPattern(sim::PatternKind kind) {
  switch (kind) {
    case sim::PatternKind::kSquareMarker:
      return markers::MarkerType::kArtmBinocular;
    case sim::PatternKind::kFpm:
      return markers::MarkerType::kFpm;
    case sim::PatternKind::kAprilTag:
      return markers::MarkerType::kAprilTag;
    case sim::PatternKind::kAruco:
      return markers::MarkerType::kAruco;
    case sim::PatternKind::kQrcm:
      return markers::MarkerType::kQrcm;
    default:
      return std::nullopt;
  }
}

}  // namespace waymark::workflows
