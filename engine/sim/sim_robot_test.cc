// SPDX-License-Identifier: GPL-3.0-or-later
// The simulated UR10 controller: reports nominal poses while the world sees the true ones;
// repeatability, minimum increment, motion time, vibration, determinism, stops, bad input.

#include "engine/sim/sim_robot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "engine/core/units.h"
#include "engine/geometry/statistics.h"
#include "engine/robot/move_check.h"

namespace waymark::sim {
namespace {

using robot::MoveStatus;

Pose Offset(const Pose& p, const Eigen::Vector3d& delta_m, double rotation_deg = 0.0,
            const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ()) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(RadFromDeg(rotation_deg), axis).toRotationMatrix();
  return Pose(p.rotation() * r, p.translation() + delta_m, p.target(), p.source());
}

TEST(SimulatedRobot, ReportsTheCommandedPoseWhileTheWorldSeesTheTrueOne) {
  SimulatedRobot robot(RobotErrorOptions{}, 7);
  const Pose target = Offset(robot.BaseFromFlange(), {0.05, -0.03, -0.1}, 3.0);
  const robot::MoveResult r = robot.MoveL(target);
  ASSERT_EQ(r.status, MoveStatus::kDone) << r.message;
  EXPECT_TRUE(robot.BaseFromFlange().IsApprox(target, 1e-9, 1e-9));
  EXPECT_TRUE(r.base_from_flange.IsApprox(target, 1e-9, 1e-9));
  EXPECT_EQ(robot.BaseFromFlange().target(), Frame::Base());
  EXPECT_EQ(robot.BaseFromFlange().source(), Frame::Flange());
  const PoseDifference error =
      Difference(robot.BaseFromFlange(), robot.TrueBaseFromFlangeSettled());
  EXPECT_GT(MmFromM(error.translation_m), 0.02);
  EXPECT_LT(MmFromM(error.translation_m), 2.5);
  EXPECT_GT(DegFromRad(error.rotation_rad), 0.05);
  EXPECT_LT(DegFromRad(error.rotation_rad), 3.5);
}

TEST(SimulatedRobot, RepeatabilityStaysWithinPlusMinusPointOneMillimetre) {
  SimulatedRobot robot(RobotErrorOptions{}, 11);
  const Pose a = robot.BaseFromFlange();
  const Pose b = Offset(a, {0.04, 0.02, -0.05}, 2.0);
  std::vector<Eigen::Vector3d> at_a;
  for (int i = 0; i < 300; ++i) {
    ASSERT_EQ(robot.MoveL(b).status, MoveStatus::kDone);
    ASSERT_EQ(robot.MoveL(a).status, MoveStatus::kDone);
    at_a.push_back(robot.TrueBaseFromFlangeSettled().translation());
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : at_a) mean += p / at_a.size();
  std::vector<double> dist, x;
  for (const auto& p : at_a) {
    dist.push_back(MmFromM((p - mean).norm()));
    x.push_back(MmFromM(p.x() - mean.x()));
  }
  const SampleStats d = Describe(dist);
  const SampleStats sx = Describe(x);
  std::printf("repeatability: max %.3f mm from the mean, sigma_x %.4f mm\n", d.max, sx.std_dev);
  EXPECT_LE(d.max, 0.1 + 0.01);  // ±0.1 mm, the mean itself wanders by ~0.003 mm
  EXPECT_GT(d.max, 0.05);        // and the spread is really there
  // Per-axis sigma of a 3D normal with sigma 0.1/3 truncated at radius 0.1: about 0.031 mm.
  EXPECT_NEAR(sx.std_dev, 0.031, 0.005);
}

TEST(SimulatedRobot, CommandsBelowTheMinimumIncrementAreIgnored) {
  SimulatedRobot robot(RobotErrorOptions{}, 3);
  const Pose start = robot.BaseFromFlange();
  const robot::JointVector joints = robot.Joints();
  const double t0 = robot.Now();

  const robot::MoveResult tiny = robot.MoveL(Offset(start, {0.00014, 0.0, 0.0}));
  EXPECT_EQ(tiny.status, MoveStatus::kIgnoredTooSmall);
  EXPECT_NE(tiny.message.find("minimum increment"), std::string::npos);
  EXPECT_EQ(robot.Joints(), joints);
  EXPECT_EQ(robot.Now(), t0);
  EXPECT_EQ(robot.MoveL(Offset(start, {0.0, 0.0, 0.0}, 0.16)).status, MoveStatus::kIgnoredTooSmall);
  EXPECT_EQ(robot.MoveL(Offset(start, {0.0001, 0.0, 0.0}, 0.1)).status,
            MoveStatus::kIgnoredTooSmall);
  EXPECT_EQ(robot.moves_ignored(), 3);

  EXPECT_EQ(robot.MoveL(Offset(start, {0.00016, 0.0, 0.0})).status, MoveStatus::kDone);
  EXPECT_EQ(robot.MoveL(Offset(robot.BaseFromFlange(), {0.0, 0.0, 0.0}, 0.18)).status,
            MoveStatus::kDone);
  EXPECT_EQ(robot.moves_executed(), 2);

  // Joint moves obey the same controller rule.
  robot::JointVector q = robot.Joints();
  q[5] += RadFromDeg(0.1);
  EXPECT_EQ(robot.MoveJ(q).status, MoveStatus::kIgnoredTooSmall);
  q[5] += RadFromDeg(0.1);
  EXPECT_EQ(robot.MoveJ(q).status, MoveStatus::kDone);
}

TEST(SimulatedRobot, MotionTimeFollowsTheTrapezoidalProfile) {
  SimulatedRobot robot(RobotErrorOptions{}, 5);
  const RobotErrorOptions o;
  // Short move: triangular profile 2 sqrt(d / a) plus overhead.
  const double t50 = robot.LinearMotionTime(0.05, 0.0);
  EXPECT_NEAR(t50, o.settle_overhead_s + 2.0 * std::sqrt(0.05 / o.max_accel_m_s2), 1e-12);
  // Long move: cruise at full speed.
  EXPECT_NEAR(robot.LinearMotionTime(0.5, 0.0),
              o.settle_overhead_s + 0.5 / o.max_speed_m_s + o.max_speed_m_s / o.max_accel_m_s2,
              1e-12);
  // Pure rotation uses the angular profile.
  EXPECT_GT(robot.LinearMotionTime(0.0, RadFromDeg(30.0)), o.settle_overhead_s + 0.5);
  // The thesis's support points: 15 between 350 and 200 mm object offset, 10.7 mm apart; the
  // robot then waits 0.5 s for vibrations: ~1.3 s per support point move (5.9).
  const double t_support = robot.LinearMotionTime(0.15 / 14, 0.0);
  std::printf("move time: 10.7 mm %.3f s (+0.5 s wait = %.3f s), 50 mm %.3f s (+0.5 s = %.3f s)\n",
              t_support, t_support + 0.5, t50, t50 + 0.5);
  EXPECT_NEAR(t_support + 0.5, 1.3, 0.1);

  const double before = robot.Now();
  const robot::MoveResult r = robot.MoveL(Offset(robot.BaseFromFlange(), {0.0, 0.05, 0.0}));
  ASSERT_EQ(r.status, MoveStatus::kDone);
  EXPECT_NEAR(r.duration_s, t50, 1e-9);
  EXPECT_NEAR(robot.Now() - before, t50, 1e-12);
  EXPECT_EQ(robot.TimeSinceMotionEnd(), 0.0);
}

TEST(SimulatedRobot, VibrationDecaysWithinHalfASecond) {
  SimulatedRobot robot(RobotErrorOptions{}, 9);
  ASSERT_EQ(robot.MoveL(Offset(robot.BaseFromFlange(), {0.0, 0.05, 0.0})).status,
            MoveStatus::kDone);
  const Pose settled = robot.TrueBaseFromFlangeSettled();
  const RobotErrorOptions o;
  const PoseDifference at0 = Difference(settled, robot.TrueBaseFromFlangeAt(0.0));
  EXPECT_NEAR(MmFromM(at0.translation_m), o.vibration_amplitude_mm, 1e-9);
  EXPECT_NEAR(DegFromRad(at0.rotation_rad), o.vibration_amplitude_deg, 1e-9);
  // Largest deviation in each 0.1 s window shrinks; after 0.5 s below 5 % of the amplitude.
  double previous_window_max = 1e9;
  for (int window = 0; window < 6; ++window) {
    double window_max = 0.0;
    for (int k = 0; k < 100; ++k) {
      const double t = 0.1 * window + 0.001 * k;
      window_max =
          std::max(window_max, Difference(settled, robot.TrueBaseFromFlangeAt(t)).translation_m);
    }
    EXPECT_LT(window_max, previous_window_max);
    previous_window_max = window_max;
  }
  EXPECT_LT(MmFromM(Difference(settled, robot.TrueBaseFromFlangeAt(0.5)).translation_m),
            0.05 * o.vibration_amplitude_mm);
  // The clock decides what the world sees now.
  EXPECT_FALSE(robot.TrueBaseFromFlange().IsApprox(settled, 1e-6, 1e-6));
  robot.AdvanceClock(0.6);
  EXPECT_TRUE(robot.TrueBaseFromFlange().IsApprox(settled, 1e-6, 1e-5));
}

TEST(SimulatedRobot, DeterministicForASeed) {
  auto run = [](std::uint64_t seed) {
    SimulatedRobot robot(RobotErrorOptions{}, seed);
    std::vector<Pose> truth;
    Pose p = robot.BaseFromFlange();
    for (int i = 0; i < 10; ++i) {
      p = Offset(p, {0.01 * (i % 3), -0.01, 0.005}, 0.5);
      robot.MoveL(p);
      robot.AdvanceClock(0.1);
      truth.push_back(robot.TrueBaseFromFlange());
    }
    return truth;
  };
  const auto a = run(21);
  const auto b = run(21);
  const auto c = run(22);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].matrix() == b[i].matrix());
    EXPECT_FALSE(a[i].IsApprox(c[i], 1e-7, 1e-7));
  }
}

TEST(SimulatedRobot, PerfectRobotIsExactAndStill) {
  RobotErrorOptions o;
  o.perfect = true;
  SimulatedRobot robot(o, 1);
  const Pose target = Offset(robot.BaseFromFlange(), {0.02, 0.0, -0.03}, 4.0);
  ASSERT_EQ(robot.MoveL(target).status, MoveStatus::kDone);
  EXPECT_TRUE(robot.TrueBaseFromFlange().IsApprox(target, 1e-9, 1e-9));
}

TEST(SimulatedRobot, StopRefusesCommandsUntilResumed) {
  SimulatedRobot robot(RobotErrorOptions{}, 2);
  robot.Stop();
  EXPECT_EQ(robot.State(), robot::RobotState::kStopped);
  const robot::MoveResult r = robot.MoveL(Offset(robot.BaseFromFlange(), {0.01, 0, 0}));
  EXPECT_EQ(r.status, MoveStatus::kRefusedNotReady);
  EXPECT_NE(r.message.find("Resume"), std::string::npos);
  EXPECT_EQ(robot.MoveJ(robot.Joints()).status, MoveStatus::kRefusedNotReady);
  robot.Resume();
  EXPECT_EQ(robot.MoveL(Offset(robot.BaseFromFlange(), {0.01, 0, 0})).status, MoveStatus::kDone);
}

TEST(SimulatedRobot, UnreachableAndSingularPathsAreRefused) {
  SimulatedRobot robot(RobotErrorOptions{}, 2);
  const robot::JointVector joints = robot.Joints();
  const robot::MoveResult far = robot.MoveL(Offset(robot.BaseFromFlange(), {0.0, 1.5, 0.0}));
  EXPECT_EQ(far.status, MoveStatus::kUnreachable);
  EXPECT_EQ(robot.Joints(), joints);
  // Straight through the column above the base: the wrist centre would cross the d4 cylinder.
  const Pose here = robot.BaseFromFlange();
  const Pose across(here.rotation(), Eigen::Vector3d(0.1, -here.translation().y(), 0.6),
                    Frame::Base(), Frame::Flange());
  const robot::MoveResult through = robot.MoveL(across);
  EXPECT_EQ(through.status, MoveStatus::kUnreachable) << through.message;
  EXPECT_NE(through.message.find("path"), std::string::npos) << through.message;
  EXPECT_EQ(robot.Joints(), joints);
}

TEST(SimulatedRobot, SafeRobotStopsTheSimulatorOnAnUnsafeCommand) {
  SimulatedRobot sim(RobotErrorOptions{}, 2);
  robot::MoveCheckOptions check;
  check.max_step_mm = 30.0;
  robot::SafeRobot robot(sim, check);
  EXPECT_EQ(robot.MoveL(Offset(robot.BaseFromFlange(), {0.02, 0, 0})).status, MoveStatus::kDone);
  EXPECT_EQ(robot.MoveL(Offset(robot.BaseFromFlange(), {0.04, 0, 0})).status,
            MoveStatus::kRefusedUnsafe);
  EXPECT_EQ(sim.State(), robot::RobotState::kStopped);
  EXPECT_EQ(sim.moves_executed(), 1);
}

TEST(SimulatedRobotBadInput, BadOptionsAndJointsAreRejected) {
  RobotErrorOptions o;
  o.max_accel_m_s2 = -1.0;
  try {
    SimulatedRobot robot(o, 1);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_accel_m_s2"), std::string::npos);
  }
  robot::JointLimits limits;
  limits.upper[2] = 1.0;
  EXPECT_THROW(SimulatedRobot(RobotErrorOptions{}, 1, HomeJoints(), limits), std::invalid_argument);
  SimulatedRobot robot(RobotErrorOptions{}, 1);
  EXPECT_THROW(robot.AdvanceClock(-0.1), std::invalid_argument);
  EXPECT_THROW(robot.TrueBaseFromFlangeAt(-1.0), std::invalid_argument);
  EXPECT_THROW(robot.MoveJ({0, 0, std::nan(""), 0, 0, 0}), std::invalid_argument);
  EXPECT_THROW(robot.MoveL(robot.BaseFromFlange().WithFrames(Frame::Base(), Frame::Camera())),
               std::invalid_argument);
  robot::JointVector outside = robot.Joints();
  outside[0] = 7.0;
  EXPECT_EQ(robot.MoveJ(outside).status, MoveStatus::kUnreachable);
}

}  // namespace
}  // namespace waymark::sim
