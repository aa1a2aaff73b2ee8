// SPDX-License-Identifier: GPL-3.0-or-later
// The automatic hand-eye calibration end to end on the simulator: the simulated UR10 carries the
// simulated stereo pair; HandEyeSession plans the poses, drives the robot, renders and detects
// the plate, and solves. The result is compared with the simulator's true flange_from_camera.
// Cameras at half resolution (1280 x 1024, 10 µm pixels: the thesis field of view) for speed.

#include <gtest/gtest.h>

#include <iostream>

#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/robot/kinematics.h"
#include "engine/sim/sim_robot.h"
#include "engine/sim/simulated_camera_pair.h"
#include "engine/workflows/hand_eye_session.h"

namespace waymark {
namespace {

sim::Scenario PlateOnlyScenario() {
  sim::Scenario s = sim::DefaultScenario();
  for (sim::CameraOptions* cam : {&s.rig.left, &s.rig.right}) {
    cam->width_px = 1280;
    cam->height_px = 1024;
    cam->pixel_size_um = 10.0;
    cam->principal_offset_x_px /= 2.0;
    cam->principal_offset_y_px /= 2.0;
  }
  s.workstation.parts.clear();
  std::vector<sim::PatternPlacement> plates;
  for (const auto& p : s.workstation.patterns) {
    if (p.kind == sim::PatternKind::kCalibrationPlate) plates.push_back(p);
  }
  plates.at(0).world_from_plane = Pose(RotationFromEuler({0, 0, RadFromDeg(10)}), Eigen::Vector3d(0.0, -0.05, 0.001));
  s.workstation.patterns = plates;
  return s;
}

struct Cell {
  sim::Scenario scenario = PlateOnlyScenario();
  std::unique_ptr<sim::SimulatedRobot> robot;
  std::unique_ptr<sim::SimulatedCameraPair> cameras;
  StereoRig rig;  // the calibrated rig (here: the true one)
};

Cell MakeCell(bool perfect_robot) {
  Cell cell;
  const sim::Scenario& s = cell.scenario;
  const Pose base_from_world = s.world_from_base.inverse();
  const Pose x_true = s.rig.flange_from_camera;
  // Start: the left camera 450 mm above the plate, looking down, aimed half a baseline left.
  const Pose world_from_plate = s.workstation.patterns[0].world_from_plane;
  const Pose world_from_camera =
      world_from_plate * Pose(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                              Eigen::Vector3d(-0.057, 0.0, 0.45));
  const Pose base_from_flange = base_from_world * world_from_camera * x_true.inverse();
  const robot::Ur10Kinematics kin;
  const auto ik = kin.Solve(base_from_flange.WithFrames(Frame::Base(), Frame::Flange()));
  robot::JointVector start = ik.solutions.at(0).joints;
  for (const auto& sol : ik.solutions) {
    if (sol.shoulder == robot::ShoulderBranch::kPlus && sol.elbow == robot::ElbowBranch::kPlus &&
        sol.wrist == robot::WristBranch::kPlus) {
      start = sol.joints;
    }
  }
  sim::RobotErrorOptions errors = s.robot;
  errors.perfect = perfect_robot;
  cell.robot = std::make_unique<sim::SimulatedRobot>(errors, s.seed, start);
  sim::SimulatedRobot* robot = cell.robot.get();
  const Pose world_from_base = s.world_from_base;
  cell.cameras = std::make_unique<sim::SimulatedCameraPair>(
      s, [robot, world_from_base, x_true] {
        return world_from_base.WithFrames({}, {}) * robot->TrueBaseFromFlange().WithFrames({}, {}) *
               x_true.WithFrames({}, {});
      });
  cell.cameras->Open();
  cell.rig = StereoRig(s.rig.left.Model(), s.rig.right.Model(), s.right_from_left());
  return cell;
}

HandEyeSessionResult RunSession(Cell& cell, int poses) {
  HandEyeSessionOptions options;
  options.plan.pose_count = poses;
  Vector6d nominal;  // the mechanical drawing's hand-eye: a few mm / degrees off the truth
  nominal << 70.0, 122.0, -55.0, 12.0, -8.5, 3.0;
  HandEyeSession session(*cell.robot, *cell.cameras, cell.rig, CirclePlate{},
                         Pose::FromXyzMmEulerDeg(nominal).inverse(), robot::Ur10Kinematics{},
                         [&cell](double s) { cell.robot->AdvanceClock(s); }, options);
  return session.Run();
}

TEST(HandEyeSessionSim, PerfectRobotTwentyAutomaticPoses) {
  Cell cell = MakeCell(true);
  const HandEyeSessionResult r = RunSession(cell, 20);
  ASSERT_EQ(r.status, HandEyeSessionStatus::kOk) << r.message;
  const PoseDifference dx = Difference(r.calibration.flange_from_camera, cell.scenario.rig.flange_from_camera);
  std::cout << "session, perfect robot, 20 poses: " << r.message << "\n  X error "
            << MmFromM(dx.translation_m) << " mm / " << DegFromRad(dx.rotation_rad) << " deg\n";
  EXPECT_EQ(r.poses_with_plate, 20);
  EXPECT_LT(MmFromM(dx.translation_m), 0.05);  // issue 6 target
  EXPECT_LT(DegFromRad(dx.rotation_rad), 0.01);
}

TEST(HandEyeSessionSim, DefaultRobotErrorsShowInTheChain) {
  Cell cell = MakeCell(false);
  const HandEyeSessionResult r = RunSession(cell, 20);
  ASSERT_EQ(r.status, HandEyeSessionStatus::kOk) << r.message;
  const PoseDifference dx = Difference(r.calibration.flange_from_camera, cell.scenario.rig.flange_from_camera);
  std::cout << "session, default robot errors, 20 poses: " << r.message << "\n  X error "
            << MmFromM(dx.translation_m) << " mm / " << DegFromRad(dx.rotation_rad) << " deg\n";
  // The robot's absolute error enters the loop: the chain error is far above the perfect case.
  EXPECT_GT(r.calibration.mean_chain_translation_mm, 0.05);
  // Still a consistent solve (the loop closes to a few mm), not a numerical failure. The true X
  // error under the default error model is reported, not asserted: it is far above the issue's
  // goal of 0.3 mm (see the issue note).
  EXPECT_LT(r.calibration.mean_chain_translation_mm, 20.0);
}

TEST(HandEyeSessionSim, CancelledSessionStopsTheRobot) {
  Cell cell = MakeCell(true);
  const CancellationToken token;
  token.Cancel();
  HandEyeSession session(*cell.robot, *cell.cameras, cell.rig, CirclePlate{},
                         cell.scenario.rig.flange_from_camera, robot::Ur10Kinematics{},
                         [&cell](double s) { cell.robot->AdvanceClock(s); });
  const HandEyeSessionResult r = session.Run(token);
  EXPECT_EQ(r.status, HandEyeSessionStatus::kCancelled);
  EXPECT_EQ(cell.robot->State(), robot::RobotState::kStopped);
}

}  // namespace
}  // namespace waymark
