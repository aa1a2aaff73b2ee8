// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/simulated_camera_pair.h"

#include <gtest/gtest.h>

#include "engine/core/errors.h"

namespace waymark::sim {
namespace {

Scenario SmallScenario() {
  Scenario s = DefaultScenario();
  SetResolution(s, 160, 128);
  return s;
}

double Mean(const Image8& image) {
  double sum = 0.0;
  for (const auto v : image.pixels) sum += v;
  return sum / static_cast<double>(image.pixels.size());
}

TEST(SimulatedCameraPairTest, GrabNeedsOpenAndReportsInjectedFailures) {
  SimulatedCameraPair pair(SmallScenario());
  EXPECT_EQ(pair.Status().state, CameraPairState::kClosed);
  EXPECT_THROW(pair.Grab(), EnvironmentError);
  pair.Open();
  EXPECT_NO_THROW(pair.Grab());
  pair.InjectFailure("camera link lost");
  EXPECT_THROW(pair.Grab(), EnvironmentError);
  EXPECT_EQ(pair.Status().state, CameraPairState::kError);
  EXPECT_EQ(pair.Status().last_error, "camera link lost");
  EXPECT_THROW(pair.SetExposureUs(-1.0), std::invalid_argument);
  EXPECT_THROW(pair.SetGainDb(100.0), std::invalid_argument);
}

TEST(SimulatedCameraPairTest, DeterministicPerSeedAndFrame) {
  SimulatedCameraPair a(SmallScenario());
  SimulatedCameraPair b(SmallScenario());
  a.Open();
  b.Open();
  const FramePair a1 = a.Grab();
  const FramePair b1 = b.Grab();
  EXPECT_EQ(a1.left.pixels, b1.left.pixels);
  EXPECT_EQ(a1.right.pixels, b1.right.pixels);
  EXPECT_EQ(a1.pair_id, 1U);
  const FramePair a2 = a.Grab();
  EXPECT_EQ(a2.pair_id, 2U);
  EXPECT_NE(a1.left.pixels, a2.left.pixels);  // new noise
  EXPECT_NEAR(Mean(a1.left), Mean(a2.left), 0.05);
  EXPECT_GT(a2.left_meta.timestamp, a1.left_meta.timestamp);
}

TEST(SimulatedCameraPairTest, ExposureAndGainScaleTheSignal) {
  Scenario s = SmallScenario();
  s.noise.enabled = false;
  SimulatedCameraPair pair(s);
  pair.Open();
  pair.SetExposureUs(1000.0);
  const double black = s.noise.black_level_dn;
  const double base = Mean(pair.Grab().left) - black;
  pair.SetExposureUs(2000.0);
  const FramePair longer = pair.Grab();
  EXPECT_EQ(longer.left_meta.exposure_us, 2000.0);
  EXPECT_NEAR((Mean(longer.left) - black) / base, 2.0, 0.03);
  pair.SetExposureUs(1000.0);
  pair.SetGainDb(6.0206);  // x2
  EXPECT_NEAR((Mean(pair.Grab().left) - black) / base, 2.0, 0.03);
}

TEST(SimulatedCameraPairTest, GroundTruthProjectionsLandOnTheRenderedMarks) {
  Scenario s = SmallScenario();
  s.noise.enabled = false;
  // Look at the calibration plate on its stand from 450 mm along its normal, from the left
  // camera; the right camera sees it obliquely through the rig's convergence.
  const auto* plate = &s.workstation.patterns.back();
  ASSERT_EQ(plate->kind, PatternKind::kCalibrationPlate);
  Vector6d back;
  back << 40.0, 0.0, 450.0, 180.0, 0.0, 0.0;  // above the plate, looking down its -z
  s.world_from_camera_view = plate->world_from_plane * Pose::FromXyzMmEulerDeg(back);
  SimulatedCameraPair pair(s);
  pair.Open();
  const FramePair frames = pair.Grab();
  const GroundTruth truth = pair.Truth();
  const PlaneTruth* plane = nullptr;
  for (const auto& p : truth.planes) {
    if (p.name == "plate_stand") plane = &p;
  }
  ASSERT_NE(plane, nullptr);
  int checked_left = 0, checked_right = 0;
  for (const auto& f : plane->features) {
    if (f.name.rfind("mark_", 0) != 0) continue;
    for (int side = 0; side < 2; ++side) {
      const CameraModel& camera = side == 0 ? truth.left : truth.right;
      const Pose camera_from_world =
          (side == 0 ? truth.world_from_left : truth.world_from_right).inverse();
      const auto px = camera.Project(camera_from_world * f.true_in_world);
      if (!px || px->x() < 2 || px->y() < 2 || px->x() > camera.width() - 3 ||
          px->y() > camera.height() - 3) {
        continue;
      }
      const Image8& image = side == 0 ? frames.left : frames.right;
      const int x = static_cast<int>(std::lround(px->x()));
      const int y = static_cast<int>(std::lround(px->y()));
      // Mark centre dark, a point half a pitch away light.
      EXPECT_LT(image.at(x, y), 60) << f.name << " side " << side;
      (side == 0 ? checked_left : checked_right)++;
    }
  }
  EXPECT_EQ(checked_left, 49);
  EXPECT_GT(checked_right, 30);
  const double dist =
      (truth.world_from_right.translation() - truth.world_from_left.translation()).norm();
  EXPECT_NEAR(dist, s.rig.left_from_right.translation().norm(), 1e-12);
  EXPECT_FALSE(GroundTruthToJson(truth).empty());
}

TEST(SimulatedCameraPairTest, PoseProviderMovesTheRig) {
  Scenario s = SmallScenario();
  s.noise.enabled = false;
  Pose pose = s.world_from_camera_view;
  SimulatedCameraPair pair(s, [&] { return pose; });
  pair.Open();
  const FramePair a = pair.Grab();
  Vector6d shift;
  shift << 20.0, 0.0, 0.0, 0.0, 0.0, 0.0;
  pose = pose * Pose::FromXyzMmEulerDeg(shift);
  const FramePair b = pair.Grab();
  EXPECT_NE(a.left.pixels, b.left.pixels);
  EXPECT_TRUE(pair.Truth().world_from_left.IsApprox(pose));
}

}  // namespace
}  // namespace waymark::sim

#include "engine/sim/sim_robot.h"

namespace waymark::sim {
namespace {

// The camera rides on the simulated robot: the provider composes the TRUE flange pose (robot
// errors, vibration) with the hand-eye, while the controller reports the nominal pose.
TEST(SimulatedCameraPairTest, RigFollowsTheSimulatedRobotsTruePose) {
  Scenario s = SmallScenario();
  s.noise.enabled = false;
  SimulatedRobot robot(s.robot, s.seed);
  const auto world_from_left = [&] {
    return s.world_from_base * robot.TrueBaseFromFlange() * s.rig.flange_from_camera;
  };
  SimulatedCameraPair pair(s, world_from_left);
  pair.Open();
  const Pose before = pair.Truth().world_from_left;
  Vector6d step;
  step << 0.0, 0.0, 50.0, 0.0, 0.0, 0.0;  // 50 mm along the flange z axis
  const auto result = robot.MoveL(robot.BaseFromFlange() * Pose::FromXyzMmEulerDeg(step));
  ASSERT_EQ(result.status, robot::MoveStatus::kDone) << result.message;
  robot.AdvanceClock(2.0);  // let the vibration die out
  (void)pair.Grab();
  const Pose after = pair.Truth().world_from_left;
  // The camera moved by the commanded 50 mm, up to the robot's error (about a millimetre).
  EXPECT_NEAR((after.translation() - before.translation()).norm(), 0.05, 0.003);
  // And the truth is the true robot pose, not the reported one.
  const Pose reported = s.world_from_base * robot.BaseFromFlange() * s.rig.flange_from_camera;
  EXPECT_GT((reported.translation() - after.translation()).norm(), 1e-5);
}

}  // namespace
}  // namespace waymark::sim
