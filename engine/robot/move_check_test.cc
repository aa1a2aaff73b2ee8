// SPDX-License-Identifier: GPL-3.0-or-later
// Safety check of robot commands: workspace box, maximum step, refusing and stopping.

#include "engine/robot/move_check.h"

#include <gtest/gtest.h>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::robot {
namespace {

// A robot that does what it is told, exactly, on the nominal model; counts its commands.
class ObedientRobot : public Robot {
 public:
  ObedientRobot() : joints_{0.0, -1.6, 1.6, -1.57, -1.57, 0.0} {}
  Pose BaseFromFlange() const override { return kin_.BaseFromFlange(joints_); }
  JointVector Joints() const override { return joints_; }
  RobotState State() const override { return state_; }
  MoveResult MoveL(const Pose& target) override {
    MoveResult r;
    if (state_ != RobotState::kIdle) {
      r.status = MoveStatus::kRefusedNotReady;
      return r;
    }
    const NearestIkResult ik = kin_.NearestSolution(target, joints_);
    if (ik.status != IkStatus::kSolved) {
      r.status = MoveStatus::kUnreachable;
      return r;
    }
    joints_ = ik.solution.joints;
    ++moves;
    r.joints = joints_;
    r.base_from_flange = BaseFromFlange();
    return r;
  }
  MoveResult MoveJ(const JointVector& joints) override {
    MoveResult r;
    if (state_ != RobotState::kIdle) {
      r.status = MoveStatus::kRefusedNotReady;
      return r;
    }
    joints_ = joints;
    ++moves;
    return r;
  }
  void Stop() override {
    state_ = RobotState::kStopped;
    ++stops;
  }
  void Resume() override { state_ = RobotState::kIdle; }

  int moves = 0;
  int stops = 0;

 private:
  Ur10Kinematics kin_;
  JointVector joints_;
  RobotState state_ = RobotState::kIdle;
};

Pose Shifted(const Pose& p, const Eigen::Vector3d& delta_m, double rotation_deg = 0.0) {
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(RadFromDeg(rotation_deg), Eigen::Vector3d::UnitX()).toRotationMatrix();
  return Pose(p.rotation() * r, p.translation() + delta_m, p.target(), p.source());
}

TEST(MoveCheck, SmallMoveInsideBoxIsAllowed) {
  const MoveCheck check(MoveCheckOptions{});
  ObedientRobot robot;
  const Pose current = robot.BaseFromFlange();
  const MoveCheckResult r = check.CheckLinear(current, Shifted(current, {0.01, 0.0, 0.0}, 1.0));
  EXPECT_TRUE(r.allowed) << r.message;
  EXPECT_NEAR(r.step_mm, 10.0, 1e-9);
  EXPECT_NEAR(r.step_deg, 1.0, 1e-9);
  EXPECT_TRUE(r.violations.empty());
}

TEST(MoveCheck, TargetOutsideBoxIsRefusedNamingTheAxis) {
  MoveCheckOptions options;
  options.workspace_min_m = {-1.0, -1.0, 0.05};
  options.max_step_mm = 1000.0;
  const MoveCheck check(options);
  const Pose current(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.3, -0.5, 0.3));
  const MoveCheckResult r = check.CheckLinear(current, Shifted(current, {0.0, 0.0, -0.3}));
  EXPECT_FALSE(r.allowed);
  ASSERT_EQ(r.violations.size(), 1u);
  EXPECT_NE(r.violations[0].find("z = 0 mm"), std::string::npos) << r.violations[0];
  EXPECT_NE(r.message.find("workspace box"), std::string::npos);
}

TEST(MoveCheck, TooLargeStepsAreRefused) {
  MoveCheckOptions options;
  options.max_step_mm = 20.0;
  options.max_step_deg = 2.0;
  const MoveCheck check(options);
  const Pose current(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.3, -0.5, 0.3));
  EXPECT_TRUE(check.CheckLinear(current, Shifted(current, {0.0199, 0, 0}, 1.99)).allowed);
  const MoveCheckResult r = check.CheckLinear(current, Shifted(current, {0.0201, 0, 0}, 2.01));
  EXPECT_FALSE(r.allowed);
  ASSERT_EQ(r.violations.size(), 2u);
  EXPECT_NE(r.violations[0].find("max_step_mm"), std::string::npos);
  EXPECT_NE(r.violations[1].find("max_step_deg"), std::string::npos);
}

TEST(SafeRobot, RefusesAndStopsOnViolationThenNeedsResume) {
  ObedientRobot inner;
  MoveCheckOptions options;
  options.max_step_mm = 50.0;
  SafeRobot robot(inner, options);
  const Pose start = robot.BaseFromFlange();

  const MoveResult ok = robot.MoveL(Shifted(start, {0.0, 0.0, 0.03}));
  EXPECT_EQ(ok.status, MoveStatus::kDone) << ok.message;
  EXPECT_EQ(inner.moves, 1);

  const Pose before = robot.BaseFromFlange();
  const MoveResult refused = robot.MoveL(Shifted(before, {0.0, 0.08, 0.0}));
  EXPECT_EQ(refused.status, MoveStatus::kRefusedUnsafe);
  EXPECT_NE(refused.message.find("stopped"), std::string::npos);
  EXPECT_NEAR(refused.step_mm, 80.0, 1e-6);
  EXPECT_EQ(inner.moves, 1);  // nothing reached the robot
  EXPECT_EQ(inner.stops, 1);
  EXPECT_EQ(robot.State(), RobotState::kStopped);
  EXPECT_TRUE(robot.BaseFromFlange().IsApprox(before));
  EXPECT_FALSE(robot.LastRefusal().violations.empty());

  // A safe command is still not executed while stopped.
  const MoveResult while_stopped = robot.MoveL(Shifted(before, {0.0, 0.01, 0.0}));
  EXPECT_EQ(while_stopped.status, MoveStatus::kRefusedNotReady);
  robot.Resume();
  EXPECT_EQ(robot.MoveL(Shifted(before, {0.0, 0.01, 0.0})).status, MoveStatus::kDone);
  EXPECT_EQ(inner.moves, 2);
}

TEST(SafeRobot, JointMovesAreCheckedForStepAndBox) {
  ObedientRobot inner;
  MoveCheckOptions options;
  options.max_joint_step_deg = 30.0;
  options.workspace_min_m = {-1.3, -1.3, 0.0};
  SafeRobot robot(inner, options);
  JointVector q = robot.Joints();
  q[0] += RadFromDeg(20.0);
  EXPECT_EQ(robot.MoveJ(q).status, MoveStatus::kDone);
  q[0] += RadFromDeg(40.0);
  const MoveResult big = robot.MoveJ(q);
  EXPECT_EQ(big.status, MoveStatus::kRefusedUnsafe);
  EXPECT_NE(big.message.find("max_joint_step_deg"), std::string::npos);
  EXPECT_EQ(inner.stops, 1);

  robot.Resume();
  // Stretched arm pointing down: flange below the floor of the box.
  const MoveResult low = robot.MoveJ({robot.Joints()[0], 0.3, 0.0, 0.0, 0.0, 0.0});
  EXPECT_EQ(low.status, MoveStatus::kRefusedUnsafe) << low.message;
  EXPECT_NE(low.message.find("workspace box"), std::string::npos);
}

TEST(MoveCheckBadInput, EveryBadFieldIsNamed) {
  MoveCheckOptions options;
  options.workspace_min_m[1] = 2.0;  // above max
  options.workspace_max_m[2] = std::nan("");
  options.max_step_mm = 0.0;
  options.max_step_deg = -1.0;
  options.max_joint_step_deg = INFINITY;
  const auto problems = options.Validate();
  ASSERT_EQ(problems.size(), 5u);
  EXPECT_NE(problems[0].find("workspace_min_m[1]"), std::string::npos);
  EXPECT_NE(problems[1].find("workspace_max_m[2]"), std::string::npos);
  EXPECT_NE(problems[2].find("max_step_mm"), std::string::npos);
  EXPECT_NE(problems[3].find("max_step_deg"), std::string::npos);
  EXPECT_NE(problems[4].find("max_joint_step_deg"), std::string::npos);
  // The constructor's message carries every problem, in order (ThrowIfProblems).
  try {
    MoveCheck check{options};
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    std::string expected = "MoveCheckOptions: " + problems[0];
    for (std::size_t i = 1; i < problems.size(); ++i) expected += "; " + problems[i];
    EXPECT_EQ(std::string(e.what()), expected);
  }
}

TEST(SafeRobotBadInput, TargetInAnotherFrameThrows) {
  ObedientRobot inner;
  SafeRobot robot(inner, MoveCheckOptions{});
  const Pose wrong = robot.BaseFromFlange().WithFrames(Frame::Camera(), Frame::Marker(5));
  try {
    robot.MoveL(wrong);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("camera_from_marker_5"), std::string::npos) << e.what();
  }
  EXPECT_EQ(inner.moves, 0);
  EXPECT_NO_THROW(
      robot.MoveL(robot.BaseFromFlange().WithFrames(Frame::Unspecified(), Frame::Unspecified())));
}

TEST(Robot, StatusNamesArePlain) {
  EXPECT_EQ(ToString(RobotState::kStopped), "stopped");
  EXPECT_EQ(ToString(MoveStatus::kIgnoredTooSmall), "ignored (below minimum increment)");
}

}  // namespace
}  // namespace waymark::robot
