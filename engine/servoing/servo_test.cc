// SPDX-License-Identifier: GPL-3.0-or-later
// PBVS and the approach on the simulated UR10 with projected markers (servo_test_util.h): the
// true flange pose of the simulator judges every result.
#include "engine/servoing/servo.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/robot/move_check.h"
#include "engine/servoing/servo_test_util.h"

namespace waymark::servoing {
namespace {

using testing::DemoCell;
using testing::MakeDemoCell;
using testing::MakeRobot;
using testing::ProjectedObserver;
using testing::SetupFor;
using testing::TrueTcpError;

sim::RobotErrorOptions Perfect() {
  sim::RobotErrorOptions o;
  o.perfect = true;
  return o;
}

// The detection noise of a sighting at ~450 mm, transferred to TCS_2 (0.35 m ahead of the
// tool): the POT plus three sigma of the marker noise is what PBVS can promise.
constexpr double kPbvsTolMm = 0.15 + 0.1;
constexpr double kPbvsTolDeg = 0.17 + 0.05;

TEST(ServoTest, PbvsConvergesBelowThePotWithThePerfectRobot) {
  const DemoCell cell = MakeDemoCell();
  auto robot = MakeRobot(cell, Perfect(), 1);
  ProjectedObserver observer(cell, *robot, cell.rig);
  const ServoResult r =
      ServoToOffset(*robot, observer, SetupFor(cell, *robot), cell.start_offset_m, true, {});
  ASSERT_TRUE(r.reached()) << r.message;
  EXPECT_LT(r.iterations.back().remaining_mm, 0.15);
  EXPECT_LT(r.iterations.back().remaining_deg, 0.17);
  EXPECT_TRUE(r.iterations.front().commanded.has_value());
  const auto e = TrueTcpError(cell, *robot, cell.start_offset_m);
  EXPECT_LT(e.mm, kPbvsTolMm);
  EXPECT_LT(e.deg, kPbvsTolDeg);
}

TEST(ServoTest, PbvsConvergesBelowThePotWithTheErroneousRobot) {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    const DemoCell cell = MakeDemoCell();
    auto robot = MakeRobot(cell, sim::RobotErrorOptions{}, seed);
    ProjectedObserver observer(cell, *robot, cell.rig, 0.026, seed);
    const ServoResult r =
        ServoToOffset(*robot, observer, SetupFor(cell, *robot), cell.start_offset_m, true, {});
    ASSERT_TRUE(r.reached()) << "seed " << seed << ": " << r.message;
    EXPECT_LE(static_cast<int>(r.iterations.size()), PbvsOptions{}.max_iterations + 2);
    const auto e = TrueTcpError(cell, *robot, cell.start_offset_m);
    // Eq. 91 excludes the chain: the robot's own error does not enter the evaluation.
    EXPECT_LT(e.mm, kPbvsTolMm) << "seed " << seed;
    EXPECT_LT(e.deg, kPbvsTolDeg) << "seed " << seed;
  }
}

TEST(ServoTest, PositionOnlyLeavesTheOrientationAndReachesThePosition) {
  const DemoCell cell = MakeDemoCell();
  auto robot = MakeRobot(cell, Perfect(), 4, 5.0, 1.5);
  ProjectedObserver observer(cell, *robot, cell.rig);
  PbvsOptions o;
  o.position_only = true;
  const Pose before = robot->BaseFromFlange();
  const ServoResult r =
      ServoToOffset(*robot, observer, SetupFor(cell, *robot), cell.start_offset_m, false, o);
  ASSERT_TRUE(r.reached()) << r.message;
  EXPECT_LT(Difference(before, robot->BaseFromFlange()).rotation_rad, 1e-9);
  EXPECT_LT(r.iterations.back().remaining_mm, 0.15);
}

struct ApproachRun {
  ApproachResult result;
  testing::TcpError error;
  double seconds = 0.0;
};

ApproachRun RunApproach(const DemoCell& cell, const sim::RobotErrorOptions& errors,
                        std::uint64_t seed, ExtrapolationMethod method, int support_points = 15) {
  auto robot = MakeRobot(cell, errors, seed);
  ProjectedObserver observer(cell, *robot, cell.rig, 0.026, seed);
  ApproachOptions o;
  o.support_points = support_points;
  o.extrapolation.method = method;
  ApproachRun run;
  const auto t0 = std::chrono::steady_clock::now();
  run.result = Approach(*robot, observer, SetupFor(cell, *robot), o);
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run.error = TrueTcpError(cell, *robot, 0.0);
  return run;
}

TEST(ServoTest, SupportPointsAndExtrapolationReduceTheTrueTcpError) {
  // Default robot errors, the true hand-eye: what is left is the robot's error along the final
  // 200 mm, which plain PBVS at the last support point carries into the grasp and the
  // extrapolation predicts.
  struct Placement {
    Eigen::Vector2d shift_mm;
    double yaw_deg;
  };
  const std::vector<Placement> placements = {{{0, 0}, 0}, {{60, -40}, 20}, {{-50, 30}, -15}};
  double sum_none = 0, sum_line = 0, sum_robust = 0;
  int runs = 0;
  for (const Placement& p : placements) {
    const DemoCell cell = MakeDemoCell(std::nullopt, 0.0, p.shift_mm, p.yaw_deg);
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      const ApproachRun none = RunApproach(cell, {}, seed, ExtrapolationMethod::kNone);
      const ApproachRun line = RunApproach(cell, {}, seed, ExtrapolationMethod::kThesisLinear);
      const ApproachRun robust = RunApproach(cell, {}, seed, ExtrapolationMethod::kRobust);
      ASSERT_EQ(none.result.status, ApproachStatus::kDone) << none.result.message;
      ASSERT_EQ(line.result.status, ApproachStatus::kDone) << line.result.message;
      ASSERT_EQ(robust.result.status, ApproachStatus::kDone) << robust.result.message;
      const int sp = static_cast<int>(robust.result.support_points.size());
      std::printf(
          "placement (%+.0f, %+.0f) mm %+.0f deg, seed %d: true TCP error none %.3f mm %.3f deg, "
          "thesis-linear %.3f mm %.3f deg, robust %.3f mm %.3f deg (order %d); markers at the "
          "last support point %d; %.1f ms compute per support point, %.1f s motion\n",
          p.shift_mm.x(), p.shift_mm.y(), p.yaw_deg, static_cast<int>(seed), none.error.mm,
          none.error.deg, line.error.mm, line.error.deg, robust.error.mm, robust.error.deg,
          robust.result.extrapolation.order, robust.result.support_points.back().markers_used,
          1e3 * robust.result.compute_s / sp, robust.result.motion_s);
      sum_none += none.error.mm;
      sum_line += line.error.mm;
      sum_robust += robust.error.mm;
      ++runs;
    }
  }
  std::printf("mean true TCP error: none %.3f mm, thesis-linear %.3f mm, robust %.3f mm\n",
              sum_none / runs, sum_line / runs, sum_robust / runs);
  EXPECT_LT(sum_line, sum_none);
  EXPECT_LT(sum_robust, sum_none);
}

TEST(ServoTest, PerfectRobotApproachEndsAtTheGrasp) {
  const DemoCell cell = MakeDemoCell();
  const ApproachRun run = RunApproach(cell, Perfect(), 1, ExtrapolationMethod::kRobust);
  ASSERT_EQ(run.result.status, ApproachStatus::kDone) << run.result.message;
  EXPECT_EQ(run.result.support_points.size(), 15u);
  EXPECT_NEAR(run.result.support_points.front().offset_m, 0.35, 1e-12);
  EXPECT_NEAR(run.result.support_points.back().offset_m, 0.20, 1e-12);
  ASSERT_TRUE(run.result.final_command.has_value());
  // Only the marker noise is left (no robot error to extrapolate).
  EXPECT_LT(run.error.mm, 0.1);
  EXPECT_LT(run.error.deg, 0.05);
}

// Records the robot's move count at every sighting.
struct MoveLog {
  std::vector<int> moves_at_call;
};

TEST(ServoTest, AWildDetectionIsNeverCommanded) {
  for (const int wild_call : {0, 1, 7, 20}) {
    const DemoCell cell = MakeDemoCell();
    auto robot = MakeRobot(cell, {}, 1);
    ProjectedObserver observer(cell, *robot, cell.rig);
    MoveLog log;
    observer.on_observe = [&](int) { log.moves_at_call.push_back(robot->moves_executed()); };
    observer.wild_at = wild_call;
    const ApproachResult r = Approach(*robot, observer, SetupFor(cell, *robot), {});
    ASSERT_EQ(r.status, ApproachStatus::kServoFailed) << wild_call << ": " << r.message;
    ASSERT_TRUE(r.servo_status.has_value());
    EXPECT_EQ(*r.servo_status, ServoStatus::kWildDetection) << r.message;
    EXPECT_EQ(robot->State(), robot::RobotState::kStopped);
    ASSERT_GT(static_cast<int>(log.moves_at_call.size()), wild_call);
    EXPECT_EQ(robot->moves_executed(), log.moves_at_call[static_cast<std::size_t>(wild_call)])
        << "a move was made after the wild sighting " << wild_call;
    EXPECT_FALSE(r.support_points.back().servo.iterations.back().commanded.has_value());
    EXPECT_NE(r.message.find("jumped"), std::string::npos) << r.message;
  }
}

TEST(ServoTest, ALostCameraStopsTheRobotWithinOneCycle) {
  const DemoCell cell = MakeDemoCell();
  auto robot = MakeRobot(cell, {}, 2);
  ProjectedObserver observer(cell, *robot, cell.rig);
  MoveLog log;
  observer.on_observe = [&](int) { log.moves_at_call.push_back(robot->moves_executed()); };
  observer.lose_camera_at = 9;
  const ApproachResult r = Approach(*robot, observer, SetupFor(cell, *robot), {});
  EXPECT_EQ(r.status, ApproachStatus::kServoFailed);
  ASSERT_TRUE(r.servo_status.has_value());
  EXPECT_EQ(*r.servo_status, ServoStatus::kCameraLost);
  EXPECT_EQ(robot->State(), robot::RobotState::kStopped);
  ASSERT_EQ(log.moves_at_call.size(), 10u);
  EXPECT_EQ(robot->moves_executed(), log.moves_at_call.back());
  EXPECT_NE(r.message.find("camera"), std::string::npos) << r.message;
  EXPECT_FALSE(r.final_command.has_value());
}

TEST(ServoTest, CancellationStopsTheRobot) {
  const DemoCell cell = MakeDemoCell();
  auto robot = MakeRobot(cell, {}, 3);
  ProjectedObserver observer(cell, *robot, cell.rig);
  CancellationToken cancel;
  int moves_at_cancel = -1;
  observer.on_observe = [&](int call) {
    if (call == 12) {
      cancel.Cancel();
      moves_at_cancel = robot->moves_executed();
    }
  };
  const ApproachResult r = Approach(*robot, observer, SetupFor(cell, *robot), {}, nullptr, cancel);
  EXPECT_EQ(r.status, ApproachStatus::kCancelled) << r.message;
  EXPECT_EQ(robot->State(), robot::RobotState::kStopped);
  EXPECT_EQ(robot->moves_executed(), moves_at_cancel);
}

TEST(ServoTest, ARefusedCommandStopsTheRobot) {
  const DemoCell cell = MakeDemoCell();
  auto robot = MakeRobot(cell, {}, 1);
  robot::MoveCheckOptions box;
  box.workspace_max_m = {1.3, 1.3, 0.3};  // the start pose is above this
  robot::SafeRobot safe(*robot, box);
  ProjectedObserver observer(cell, *robot, cell.rig);
  const ServoResult r =
      ServoToOffset(safe, observer, SetupFor(cell, *robot), cell.start_offset_m, true, {});
  EXPECT_EQ(r.status, ServoStatus::kRobotRefused) << r.message;
  EXPECT_EQ(robot->State(), robot::RobotState::kStopped);
  EXPECT_EQ(robot->moves_executed(), 0);
  EXPECT_NE(r.message.find("refused"), std::string::npos) << r.message;
}

TEST(ServoTest, TooFewMarkersStopBeforeAnyMove) {
  const DemoCell cell = MakeDemoCell();
  auto robot = MakeRobot(cell, {}, 1);
  ProjectedObserver observer(cell, *robot, cell.rig);
  PbvsOptions o;
  o.min_markers = 5;  // the cell has four
  const ServoResult r =
      ServoToOffset(*robot, observer, SetupFor(cell, *robot), cell.start_offset_m, true, o);
  EXPECT_EQ(r.status, ServoStatus::kNotLocated) << r.message;
  EXPECT_EQ(robot->moves_executed(), 0);
  EXPECT_EQ(robot->State(), robot::RobotState::kStopped);
}

TEST(ServoTest, MaxIterationsStopsTheRobot) {
  // A hand-eye 1° off: corrections do not follow the flange motion, and with one iteration
  // allowed the POT is not reached.
  const DemoCell cell = MakeDemoCell();
  auto robot = MakeRobot(cell, Perfect(), 1);
  ProjectedObserver observer(cell, *robot, cell.rig);
  ServoSetup setup = SetupFor(cell, *robot);
  setup.flange_from_camera = setup.flange_from_camera * testing::XyzDeg(0, 0, 0, 1.0, 0, 0);
  PbvsOptions o;
  o.max_iterations = 1;
  const ServoResult r = ServoToOffset(*robot, observer, setup, cell.start_offset_m, true, o);
  EXPECT_EQ(r.status, ServoStatus::kMaxIterations) << r.message;
  EXPECT_EQ(robot->State(), robot::RobotState::kStopped);
}

TEST(ServoTest, BadOptionsAreBadInput) {
  const DemoCell cell = MakeDemoCell();
  auto robot = MakeRobot(cell, Perfect(), 1);
  ProjectedObserver observer(cell, *robot, cell.rig);
  PbvsOptions p;
  p.pot_mm = 0.0;
  p.max_iterations = 0;
  p.min_markers = 0;
  p.max_jump_deg = 0.1;  // below pot_deg
  EXPECT_EQ(p.Validate().size(), 4u);
  EXPECT_THROW(ServoToOffset(*robot, observer, SetupFor(cell, *robot), 0.35, true, p), BadInput);
  ApproachOptions a;
  a.support_points = 0;
  a.start_offset_mm = 100.0;  // below end_offset_mm
  a.pbvs.settle_s = -1.0;
  a.extrapolation.max_order = 5;
  try {
    Approach(*robot, observer, SetupFor(cell, *robot), a);
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    const std::string m = e.what();
    for (const char* field :
         {"support_points", "start_offset_mm", "pbvs.settle_s", "extrapolation.max_order"}) {
      EXPECT_NE(m.find(field), std::string::npos) << field << " in " << m;
    }
  }
  EXPECT_EQ(robot->moves_executed(), 0);
  EXPECT_EQ(observer.calls(), 0);
}

TEST(ServoTest, CommandForPutsTheIdentifiedFlangeAtTheTarget) {
  const DemoCell cell = MakeDemoCell();
  auto robot = MakeRobot(cell, Perfect(), 1);
  const Pose target = cell.TargetFlange(0.3);
  // Nominal model: the target itself.
  EXPECT_TRUE(CommandFor(*robot, robot::Ur10Kinematics(), target).IsApprox(target, 1e-12, 1e-12));
  // An identified model with a zero offset and a longer forearm: the command is the nominal
  // pose of joints whose identified FK is the target.
  robot::DhParameters dh = robot::DhParameters::NominalUr10();
  dh.theta_offset[1] += RadFromDeg(0.05);
  dh.a[2] += MFromMm(0.5);
  const robot::Ur10Kinematics identified(dh);
  const Pose command = CommandFor(*robot, identified, target);
  EXPECT_GT(Difference(command, target).translation_m, MFromMm(0.3));
  const robot::Ur10Kinematics nominal;
  const auto ik = nominal.NearestSolution(command, robot->Joints());
  ASSERT_EQ(ik.status, robot::IkStatus::kSolved);
  EXPECT_TRUE(identified.BaseFromFlange(ik.solution.joints).IsApprox(target, 1e-8, 1e-8));
  const Pose far = testing::XyzDeg(5000, 0, 0, 0, 0, 0);
  EXPECT_THROW(CommandFor(*robot, identified, far), std::runtime_error);
}

}  // namespace
}  // namespace waymark::servoing
