// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The simulated UR10 controller (DESIGN.md "Simulator"): a robot::Robot that reports only what a
// UR controller reports — the nominal flange pose of its joints and the joints — while the
// world (the renderer, the experiments' ground truth) sees where the flange really is:
//  * true geometry differing from the nominal model (robot_error_model.h): ≈ ±1 mm, ≈ ±1–1.5°;
//  * repeatability: a random error per move within ±repeatability_mm (thesis Table 4);
//  * minimum increment: commands below min_increment_mm AND min_increment_deg are ignored
//    (thesis Table 37), reported as MoveStatus::kIgnoredTooSmall;
//  * motion time: trapezoidal speed profiles plus a controller overhead per command;
//  * vibration after each move, decaying over ≈ 0.5 s (thesis 5.9 waits 0.5 s after a move);
//  * a simulated clock: moves advance it by their duration; the caller advances it for image
//    acquisition or waiting. The true pose depends on the time since the last motion ended.
// Deterministic for a given options + seed + command sequence. Frames base/flange, metres,
// radians, seconds.

#include <cstdint>

#include "engine/geometry/pose.h"
#include "engine/robot/kinematics.h"
#include "engine/robot/robot.h"
#include "engine/sim/robot_error_model.h"
#include "engine/sim/robot_options.h"

namespace waymark::sim {

class SimulatedRobot final : public robot::Robot {
 public:
  // Throws std::invalid_argument when `options` are invalid or `initial_joints` lie outside
  // `limits`.
  SimulatedRobot(const RobotErrorOptions& options, std::uint64_t seed,
                 const robot::JointVector& initial_joints = HomeJoints(),
                 const robot::JointLimits& limits = {});

  // --- what the controller reports (robot::Robot) ---
  Pose BaseFromFlange() const override;
  robot::JointVector Joints() const override { return joints_; }
  robot::RobotState State() const override { return state_; }
  robot::MoveResult MoveL(const Pose& base_from_flange) override;
  robot::MoveResult MoveJ(const robot::JointVector& joints) override;
  void Stop() override;
  void Resume() override;

  // --- simulated clock, seconds ---
  double Now() const { return now_s_; }
  void AdvanceClock(double seconds);
  double TimeSinceMotionEnd() const { return now_s_ - motion_end_s_; }

  // --- motion-time model ---
  // Linear move of `distance_m` and `angle_rad` (the slower of the two profiles + overhead).
  double LinearMotionTime(double distance_m, double angle_rad) const;
  // Joint move (slowest joint's profile + overhead).
  double JointMotionTime(const robot::JointVector& from, const robot::JointVector& to) const;

  // --- ground truth: for tests, the renderer and experiments only ---
  // True flange pose now (includes the vibration at TimeSinceMotionEnd()).
  Pose TrueBaseFromFlange() const;
  // True flange pose `time_since_motion_end_s` (>= 0) after the last move ended.
  Pose TrueBaseFromFlangeAt(double time_since_motion_end_s) const;
  // True flange pose once the vibration has died out.
  Pose TrueBaseFromFlangeSettled() const;
  const RobotErrorModel& error_model() const { return model_; }
  int moves_executed() const { return moves_executed_; }
  int moves_ignored() const { return moves_ignored_; }

 private:
  robot::MoveResult NotReady() const;
  robot::MoveResult Ignored(const PoseDifference& step) const;
  // Checks the straight-line path: reachable everywhere and without joint flips.
  bool LinearPathFeasible(const Pose& from, const Pose& to, const robot::JointVector& start,
                          std::string& why) const;
  void FinishMotion(double duration_s, const Eigen::Vector3d& move_direction);

  RobotErrorModel model_;
  robot::Ur10Kinematics controller_kinematics_;  // nominal model with the joint limits
  std::uint64_t seed_;
  std::uint64_t motion_count_ = 0;  // numbers the random draws of each move

  robot::JointVector joints_;
  robot::RobotState state_ = robot::RobotState::kIdle;
  double now_s_ = 0.0;
  double motion_end_s_ = -1e9;  // long ago: no vibration before the first move

  // Per-move random state.
  Eigen::Vector3d repeat_translation_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d repeat_rotation_ = Eigen::Vector3d::Zero();  // rotation vector, base frame
  Eigen::Vector3d vibration_direction_ = Eigen::Vector3d::UnitX();
  Eigen::Vector3d vibration_axis_ = Eigen::Vector3d::UnitY();

  int moves_executed_ = 0;
  int moves_ignored_ = 0;
};

}  // namespace waymark::sim
