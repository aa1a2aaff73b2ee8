// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Safety of robot commands (DESIGN.md): a detection is never trusted blindly. Every commanded
// move is checked against a workspace box (flange origin, base frame, metres) and a maximum
// step per command (translation mm, rotation degrees, largest joint step degrees). SafeRobot
// wraps any Robot: a violating command is refused and the robot is stopped, so a servoing loop
// that follows a bad detection ends with the robot standing still.

#include <array>
#include <string>
#include <vector>

#include "engine/geometry/pose.h"
#include "engine/robot/kinematics.h"
#include "engine/robot/robot.h"

namespace waymark::robot {

struct MoveCheckOptions {
  std::array<double, 3> workspace_min_m{-1.3, -1.3, -0.1};  // box corner in base frame, m
  std::array<double, 3> workspace_max_m{1.3, 1.3, 1.5};     // opposite corner, m
  double max_step_mm = 100.0;         // largest flange translation per MoveL, mm
  double max_step_deg = 15.0;         // largest flange rotation per MoveL, degrees
  double max_joint_step_deg = 180.0;  // largest single-joint change per MoveJ, degrees

  // Every problem at once, each naming the field, its value and the rule.
  std::vector<std::string> Validate() const;
};

struct MoveCheckResult {
  bool allowed = true;
  std::vector<std::string> violations;  // each says what was expected and what was found
  std::string message;                  // all violations in one plain sentence
  double step_mm = 0.0;                 // translation of the command, mm
  double step_deg = 0.0;                // rotation of the command, degrees
  double joint_step_deg = 0.0;          // largest joint change (MoveJ checks), degrees
};

class MoveCheck {
 public:
  // Throws std::invalid_argument listing every problem of `options`.
  explicit MoveCheck(MoveCheckOptions options);
  const MoveCheckOptions& options() const { return options_; }

  // A linear move from `current` to `target` (both base_from_flange).
  MoveCheckResult CheckLinear(const Pose& current, const Pose& target) const;
  // A joint move; `target_pose` is the nominal FK of `target` (checked against the box).
  MoveCheckResult CheckJoint(const JointVector& current, const JointVector& target,
                             const Pose& target_pose) const;

 private:
  void CheckBox(const Pose& target, MoveCheckResult& result) const;
  MoveCheckOptions options_;
};

// A Robot that checks every command before passing it on; on a violation it stops the wrapped
// robot and returns kRefusedUnsafe with the violations in the message.
class SafeRobot : public Robot {
 public:
  // `robot` must outlive this object. `kinematics` is the nominal model (for MoveJ targets).
  SafeRobot(Robot& robot, MoveCheckOptions options, Ur10Kinematics kinematics = Ur10Kinematics());

  Pose BaseFromFlange() const override { return robot_.BaseFromFlange(); }
  JointVector Joints() const override { return robot_.Joints(); }
  RobotState State() const override { return robot_.State(); }
  MoveResult MoveL(const Pose& base_from_flange) override;
  MoveResult MoveJ(const JointVector& joints) override;
  void Stop() override { robot_.Stop(); }
  void Resume() override { robot_.Resume(); }

  // The check of the last refused command (empty `violations` when none was refused).
  const MoveCheckResult& LastRefusal() const { return last_refusal_; }

 private:
  MoveResult Refuse(const MoveCheckResult& check);

  Robot& robot_;
  MoveCheck check_;
  Ur10Kinematics kinematics_;
  MoveCheckResult last_refusal_;
};

}  // namespace waymark::robot
