// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A robot::Robot wrapper that injects the robot faults a job must survive (issue 15): a
// protective stop (the controller goes to kError and refuses moves until Resume()) and a lost
// link (every call throws EnvironmentError(kRobot); the controller, losing its client, stops the
// arm itself, as a UR controller does). A fault fires in place of the n-th command from now, so a
// test can put it at any support point. Forwards everything else to the wrapped robot.

#include <optional>
#include <string>

#include "engine/robot/robot.h"

namespace waymark::sim {

enum class RobotFault {
  kProtectiveStop,  // state kError, moves refused (kRefusedNotReady) until Resume()
  kLinkLost,        // every call throws EnvironmentError(kRobot)
};
std::string ToString(RobotFault fault);

class FaultyRobot final : public robot::Robot {
 public:
  // `robot` must outlive this object.
  explicit FaultyRobot(robot::Robot& robot) : robot_(robot) {}

  // The fault replaces the command `after_commands` MoveL/MoveJ calls from now (0: the next).
  void InjectFault(RobotFault fault, int after_commands, std::string message);
  // The fault has fired.
  bool fault_active() const { return active_.has_value(); }
  int commands() const { return commands_; }

  Pose BaseFromFlange() const override;
  robot::JointVector Joints() const override;
  robot::RobotState State() const override;
  robot::MoveResult MoveL(const Pose& base_from_flange) override;
  robot::MoveResult MoveJ(const robot::JointVector& joints) override;
  void Stop() override;
  void Resume() override;

 private:
  // True when the fault fires on this command (and fires it).
  bool Fires();
  void ThrowIfLinkLost() const;
  robot::MoveResult Refused() const;

  robot::Robot& robot_;
  std::optional<RobotFault> pending_;
  int remaining_ = 0;
  std::optional<RobotFault> active_;
  std::string message_;
  int commands_ = 0;
};

}  // namespace waymark::sim
