// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/setup_chain.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "engine/calibration/plate_description.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/robot/kinematics.h"
#include "engine/sim/capture_plan.h"
#include "engine/sim/platform.h"
#include "engine/sim/sim_robot.h"
#include "engine/sim/simulated_camera_pair.h"
#include "engine/workflows/hand_eye_session.h"
#include "engine/workflows/hand_eye_store.h"
#include "engine/workflows/sim_capture.h"
#include "engine/workflows/stereo_calibration_session.h"

namespace waymark::workflows {

std::vector<std::string> SetupChainOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  if ((width_px == 0) != (height_px == 0)) {
    problems.push_back("width_px, height_px: give both or neither, got " +
                       std::to_string(width_px) + " x " + std::to_string(height_px));
  } else if (width_px != 0) {
    check(width_px >= 160 && width_px <= 8192, "width_px", width_px, "must be in [160, 8192]");
    check(height_px >= 128 && height_px <= 8192, "height_px", height_px,
          "must be in [128, 8192]");
  }
  check(render_threads >= 0 && render_threads <= 256, "render_threads", render_threads,
        "must be in [0, 256]");
  check(stereo_views >= 6 && stereo_views <= 200, "stereo_views", stereo_views,
        "must be in [6, 200]");
  check(hand_eye_poses >= 6 && hand_eye_poses <= 200, "hand_eye_poses", hand_eye_poses,
        "must be in [6, 200]");
  check(map_views >= 2 && map_views <= 100, "map_views", map_views, "must be in [2, 100]");
  check(map_grabs_per_view >= 1 && map_grabs_per_view <= 100, "map_grabs_per_view",
        map_grabs_per_view, "must be in [1, 100]");
  if (rig_serial.empty()) problems.push_back("rig_serial: must not be empty");
  if (robot_serial.empty()) problems.push_back("robot_serial: must not be empty");
  if (workstation.empty()) problems.push_back("workstation: must not be empty");
  return problems;
}

std::string ToString(ChainStep step) {
  switch (step) {
    case ChainStep::kStereo:
      return "stereo calibration";
    case ChainStep::kHandEye:
      return "hand-eye calibration";
    case ChainStep::kMap:
      return "map creation";
    case ChainStep::kPickPlace:
      return "pick/place";
  }
  return "?";
}

std::string ToString(ChainStepStatus status) {
  switch (status) {
    case ChainStepStatus::kDone:
      return "done";
    case ChainStepStatus::kFailed:
      return "failed";
    case ChainStepStatus::kNotInBuild:
      return "not in this build";
    case ChainStepStatus::kSkipped:
      return "skipped";
  }
  return "?";
}

bool SetupChainResult::Ok() const {
  return !steps.empty() &&
         std::all_of(steps.begin(), steps.end(), [](const ChainStepResult& s) { return s.Ok(); });
}

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The mechanical drawing's hand-eye the live session plans its poses with: the simulated
// mounting off by a few millimetres and about a degree, as a real bracket's drawing is. Only the
// planner sees it; the calibration starts from its own closed form.
Pose DrawingFlangeFromCamera(const sim::Scenario& scenario) {
  Vector6d offset;
  offset << 1.5, -2.0, 1.0, 0.8, -0.6, 0.5;  // mm, degrees
  return scenario.rig.flange_from_camera.WithFrames({}, {}) * Pose::FromXyzMmEulerDeg(offset);
}

void AddNumber(std::vector<ChainNumber>& numbers, std::string key, std::string label,
               double value) {
  numbers.push_back({std::move(key), std::move(label), value});
}

}  // namespace

// The simulated cell: the scenario, the robot on its platform, the pair on the flange (or held by
// hand for the stereo calibration). Ground truth lives here only.
struct SimSetupChain::Cell {
  sim::Scenario scenario;
  sim::PatternPlacement plate;  // the scenario's calibration plate
  calibration::PlateDescription plate_description;
  std::unique_ptr<sim::Platform> platform;
  std::unique_ptr<sim::SimulatedRobot> robot;
  std::optional<Pose> hand_held_world_from_left;  // set: the pair is held by hand, not on the arm
  std::unique_ptr<sim::SimulatedCameraPair> cameras;

  Pose TrueWorldFromLeft() const {
    if (hand_held_world_from_left) return *hand_held_world_from_left;
    return platform->TrueWorkstationFromBase().WithFrames({}, {}) *
           robot->TrueBaseFromFlange().WithFrames({}, {}) *
           scenario.rig.flange_from_camera.WithFrames({}, {});
  }
};

SimSetupChain::SimSetupChain(sim::Scenario scenario, store::Store& store,
                             SetupChainOptions options)
    : options_(std::move(options)), store_(store), cell_(std::make_unique<Cell>()) {
  ThrowIfProblems("setup chain options", options_.Validate());
  Cell& c = *cell_;
  c.scenario = std::move(scenario);
  c.scenario.render.threads = options_.render_threads;
  if (options_.width_px != 0) {
    sim::SetResolution(c.scenario, options_.width_px, options_.height_px);
  }
  const sim::PatternPlacement* plate = FindCalibrationPlate(c.scenario);
  if (plate == nullptr) {
    ThrowBadInput(
        "workstation.patterns: the set-up needs a calibration plate (kind calibration_plate, "
        "chessboard or charuco) on the workstation; add one to the scenario");
  }
  c.plate = *plate;
  c.plate_description = DescribeScenarioPlate(c.plate);
  c.platform = std::make_unique<sim::Platform>(
      c.scenario.docking, c.scenario.seed,
      c.scenario.world_from_base.WithFrames(Frame::Workstation(), Frame::Base()));
  c.robot = std::make_unique<sim::SimulatedRobot>(c.scenario.robot, c.scenario.seed);
  Cell* cell = cell_.get();
  c.cameras = std::make_unique<sim::SimulatedCameraPair>(
      c.scenario, [cell] { return cell->TrueWorldFromLeft(); });
  c.cameras->Open();
}

SimSetupChain::~SimSetupChain() = default;

const sim::Scenario& SimSetupChain::scenario() const { return cell_->scenario; }

ChainStepResult SimSetupChain::CalibrateStereo(const CancellationToken& cancel,
                                               ProgressSink& progress) {
  const auto start = Clock::now();
  Cell& c = *cell_;
  ChainStepResult step;
  step.step = ChainStep::kStereo;

  // The technician holds the plate's stand... in the simulator the pair moves instead: the same
  // relative placements, planned so that both cameras see the whole plate.
  progress.Report(0.0, "stereo calibration: planning the plate placements");
  const sim::ScenePlane* plane = c.cameras->scene().FindPlane(c.plate.name);
  Require(plane != nullptr, "the scene lacks the plate pattern " + c.plate.name);
  sim::StereoCapturePlanOptions plan_options;
  plan_options.view_count = options_.stereo_views;
  plan_options.seed = c.scenario.seed;
  const sim::StereoCapturePlan plan =
      sim::PlanStereoCapture(c.scenario, plane->pattern, plan_options);

  StereoCalibrationSession session(c.plate_description, {}, &store_);
  const Pose world_from_plate = c.plate.world_from_plane.WithFrames({}, {});
  const int n = static_cast<int>(plan.placements.size());
  for (int k = 0; k < n; ++k) {
    cancel.ThrowIfCancelled();
    progress.Report(0.7 * k / n, "stereo calibration: view " + std::to_string(k + 1) + " of " +
                                     std::to_string(n));
    c.hand_held_world_from_left =
        world_from_plate *
        plan.placements[static_cast<std::size_t>(k)].left_from_plate.WithFrames({}, {}).inverse();
    session.AddView(c.cameras->Grab());
  }
  c.hand_held_world_from_left.reset();

  SubProgress solve_progress(progress, 0.7, 1.0);
  const StereoCalibrationSessionResult result =
      session.Solve(SessionCameras::kStereo, cancel, solve_progress);
  step.seconds = SecondsSince(start);
  if (!result.solved) {
    step.status = ChainStepStatus::kFailed;
    step.message = result.message;
    step.verdict = result.verdict;
    return step;
  }
  step.status = ChainStepStatus::kDone;
  step.verdict = result.verdict;
  int used = 0;
  for (const ViewOutcome& v : result.views) used += v.used_left && v.used_right ? 1 : 0;
  AddNumber(step.numbers, "views", "views rendered", n);
  AddNumber(step.numbers, "views_used", "views used in both cameras", used);
  AddNumber(step.numbers, "rms_px", "stereo RMS [px]", result.rms_px);
  AddNumber(step.numbers, "rectification_error_px", "rectification error, Eq. 39 [px]",
            result.stereo.rectification_error_px);
  const StereoRig& rig = result.rig();
  const sim::GroundTruth truth = c.cameras->Truth();
  const PoseDifference d =
      Difference(rig.right_from_left().WithFrames({}, {}), truth.right_from_left);
  AddNumber(step.reference, "right_from_left_error_mm", "true error of right_from_left [mm]",
            MmFromM(d.translation_m));
  AddNumber(step.reference, "right_from_left_error_deg", "true error of right_from_left [deg]",
            DegFromRad(d.rotation_rad));
  AddNumber(step.reference, "left_fx_error_px", "true error of the left focal length [px]",
            rig.left().Parameters()[0] - truth.left.Parameters()[0]);
  if (result.verdict.IsUsable()) {
    const store::StereoCalibrationId id = session.Save(result, /*activate=*/true,
                                                       options_.rig_serial);
    step.saved_id = id.value();
    step.saved = "stereo calibration " + std::to_string(id.value()) + " of rig " +
                 options_.rig_serial + " (active)";
    rig_ = rig;
  } else {
    step.message = "not saved: the calibration is not good enough";
  }
  step.seconds = SecondsSince(start);
  return step;
}

ChainStepResult SimSetupChain::CalibrateHandEye(const CancellationToken& cancel,
                                                ProgressSink& progress) {
  if (!rig_) ThrowBadInput("the hand-eye calibration needs the stereo calibration first");
  const auto start = Clock::now();
  Cell& c = *cell_;
  ChainStepResult step;
  step.step = ChainStep::kHandEye;

  // The technician jogs the robot to a pose with the plate in view and presses start.
  progress.Report(0.0, "hand-eye: moving to the start pose above the plate");
  const SimHandEyeStart start_pose = PlanSimHandEyeStart(c.scenario, c.plate);
  const robot::MoveResult moved = c.robot->MoveJ(start_pose.joints);
  if (!moved.Moved() && moved.status != robot::MoveStatus::kIgnoredTooSmall) {
    step.status = ChainStepStatus::kFailed;
    step.message = "the robot did not reach the hand-eye start pose: " + moved.message;
    step.seconds = SecondsSince(start);
    return step;
  }
  c.robot->AdvanceClock(1.0);

  HandEyeSessionOptions session_options;
  session_options.plan.pose_count = options_.hand_eye_poses;
  session_options.plan.candidates = std::max(800, 10 * options_.hand_eye_poses);
  session_options.plan.aim_offset_x_m = start_pose.aim_offset_x_m;
  session_options.plan.seed = c.scenario.seed;
  session_options.keep_images = true;
  HandEyeSession session(*rig_, c.plate_description, session_options);
  sim::SimulatedRobot* robot = c.robot.get();
  const HandEyeRobotSetup setup{DrawingFlangeFromCamera(c.scenario), robot::Ur10Kinematics{},
                                [robot](double s) { robot->AdvanceClock(s); }};
  SubProgress live_progress(progress, 0.02, 1.0);
  const HandEyeSessionResult result =
      session.RunLive(*c.robot, *c.cameras, setup, cancel, live_progress);
  step.verdict = result.verdict;
  if (!result.IsUsable()) {
    step.status = ChainStepStatus::kFailed;
    step.message = ToString(result.status) + ": " + result.message;
    step.seconds = SecondsSince(start);
    return step;
  }
  step.status = ChainStepStatus::kDone;
  const calibration::HandEyeResult& x = result.calibration;
  AddNumber(step.numbers, "poses_visited", "poses visited", result.poses_visited);
  AddNumber(step.numbers, "poses_with_plate", "poses with the plate in both images",
            result.poses_with_plate);
  AddNumber(step.numbers, "mean_chain_translation_mm", "mean chain error, Eq. 87 [mm]",
            x.mean_chain_translation_mm);
  AddNumber(step.numbers, "mean_chain_rotation_deg", "mean chain error, Eq. 87 [deg]",
            x.mean_chain_rotation_deg);
  AddNumber(step.numbers, "axis_spread_deg", "rotation axis spread [deg]",
            result.axis_spread_deg);
  const PoseDifference d = Difference(x.flange_from_camera.WithFrames({}, {}),
                                      c.scenario.rig.flange_from_camera.WithFrames({}, {}));
  AddNumber(step.reference, "flange_from_camera_error_mm", "true error of X [mm]",
            MmFromM(d.translation_m));
  AddNumber(step.reference, "flange_from_camera_error_deg", "true error of X [deg]",
            DegFromRad(d.rotation_rad));
  if (result.verdict.IsUsable()) {
    HandEyeSaveOptions save;
    save.robot_serial = options_.robot_serial;
    save.rig_serial = options_.rig_serial;
    save.activate = true;
    const SavedHandEye saved = SaveHandEyeCalibration(store_, result, save);
    step.saved_id = saved.id.value();
    step.saved = "hand-eye calibration " + std::to_string(saved.id.value()) + " of robot " +
                 options_.robot_serial + " and rig " + options_.rig_serial + " (active)";
    flange_from_camera_ = x.flange_from_camera.WithFrames({}, {});
  } else {
    step.message = "not saved: the calibration is not good enough";
  }
  step.seconds = SecondsSince(start);
  return step;
}

ChainStepResult SimSetupChain::BuildMap(const CancellationToken& /*cancel*/,
                                        ProgressSink& /*progress*/) {
  if (!flange_from_camera_) ThrowBadInput("the map creation needs the hand-eye calibration first");
  ChainStepResult step;
  step.step = ChainStep::kMap;
  step.status = ChainStepStatus::kNotInBuild;
  step.message =
      "this build has no map-building session yet (workflows::MapBuildSession, issue 14); no "
      "map was built or saved";
  return step;
}

ChainStepResult SimSetupChain::RunPickPlace(const CancellationToken& /*cancel*/,
                                            ProgressSink& /*progress*/) {
  ChainStepResult step;
  step.step = ChainStep::kPickPlace;
  step.status = ChainStepStatus::kNotInBuild;
  step.message =
      "this build has no pick/place job session yet (issue 15); no job ran, so there is no TCP "
      "error to report";
  return step;
}

SetupChainResult SimSetupChain::Run(const CancellationToken& cancel, ProgressSink& progress,
                                    const std::function<void(const ChainStepResult&)>& on_step) {
  const auto start = Clock::now();
  SetupChainResult result;
  // Shares of the overall progress: rendering and detection dominate each step.
  const double bounds[5] = {0.0, 0.3, 0.6, 0.8, 1.0};
  std::string blocked;  // why the later steps cannot run
  for (int k = 0; k < 4; ++k) {
    const ChainStep which = static_cast<ChainStep>(k);
    ChainStepResult step;
    if (!blocked.empty()) {
      step.step = which;
      step.status = ChainStepStatus::kSkipped;
      step.message = blocked;
    } else {
      SubProgress sub(progress, bounds[k], bounds[k + 1]);
      switch (which) {
        case ChainStep::kStereo:
          step = CalibrateStereo(cancel, sub);
          break;
        case ChainStep::kHandEye:
          step = CalibrateHandEye(cancel, sub);
          break;
        case ChainStep::kMap:
          step = BuildMap(cancel, sub);
          break;
        case ChainStep::kPickPlace:
          step = RunPickPlace(cancel, sub);
          break;
      }
      if (!step.Ok()) {
        blocked = "skipped: the " + ToString(which) +
                  (step.status == ChainStepStatus::kNotInBuild ? " is not in this build"
                                                               : " gave no usable result");
      }
    }
    if (on_step) on_step(step);
    result.steps.push_back(std::move(step));
  }
  progress.Report(1.0, "set-up chain finished");
  result.seconds = SecondsSince(start);
  return result;
}

}  // namespace waymark::workflows
