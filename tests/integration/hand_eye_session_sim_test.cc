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
#include "tests/experiments/sim_cell.h"

namespace waymark {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
using namespace waymark::workflows;  // HandEyeSession
namespace {

using experiments::MakePlateCell;
using experiments::SimCell;
using experiments::SimCellOptions;

SimCell MakeCell(bool perfect_robot) {
  SimCellOptions options;
  options.width_px = 1280;  // half resolution, the thesis field of view
  options.height_px = 1024;
  options.perfect_robot = perfect_robot;
  return MakePlateCell(options);
}

HandEyeSessionResult RunSession(SimCell& cell, int poses) {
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
  SimCell cell = MakeCell(true);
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
  SimCell cell = MakeCell(false);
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
  SimCell cell = MakeCell(true);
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
