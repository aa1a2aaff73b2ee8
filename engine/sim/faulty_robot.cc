// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/faulty_robot.h"

#include "engine/core/errors.h"

namespace waymark::sim {

std::string ToString(RobotFault fault) {
  switch (fault) {
    case RobotFault::kProtectiveStop:
      return "protective stop";
    case RobotFault::kLinkLost:
      return "link lost";
  }
  return "unknown";
}

void FaultyRobot::InjectFault(RobotFault fault, int after_commands, std::string message) {
  Require(after_commands >= 0, "InjectFault: after_commands must be >= 0");
  pending_ = fault;
  remaining_ = after_commands;
  message_ = std::move(message);
}

bool FaultyRobot::Fires() {
  ++commands_;
  if (!pending_) return false;
  if (remaining_ > 0) {
    --remaining_;
    return false;
  }
  active_ = pending_;
  pending_.reset();
  // Either way the arm stands still: a protective stop halts it, and a controller that loses its
  // client stops the program.
  robot_.Stop();
  return true;
}

void FaultyRobot::ThrowIfLinkLost() const {
  if (active_ == RobotFault::kLinkLost) {
    throw EnvironmentError(EnvironmentKind::kRobot, "robot link lost: " + message_);
  }
}

robot::MoveResult FaultyRobot::Refused() const {
  robot::MoveResult r;
  r.status = robot::MoveStatus::kRefusedNotReady;
  r.message = "protective stop: " + message_ +
              "; the robot refuses commands until the stop is cleared on the teach pendant.";
  r.joints = robot_.Joints();
  r.base_from_flange = robot_.BaseFromFlange();
  return r;
}

Pose FaultyRobot::BaseFromFlange() const {
  ThrowIfLinkLost();
  return robot_.BaseFromFlange();
}

robot::JointVector FaultyRobot::Joints() const {
  ThrowIfLinkLost();
  return robot_.Joints();
}

robot::RobotState FaultyRobot::State() const {
  ThrowIfLinkLost();
  if (active_ == RobotFault::kProtectiveStop) return robot::RobotState::kError;
  return robot_.State();
}

robot::MoveResult FaultyRobot::MoveL(const Pose& base_from_flange) {
  ThrowIfLinkLost();
  if (active_ != RobotFault::kProtectiveStop && Fires()) ThrowIfLinkLost();
  if (active_ == RobotFault::kProtectiveStop) return Refused();
  return robot_.MoveL(base_from_flange);
}

robot::MoveResult FaultyRobot::MoveJ(const robot::JointVector& joints) {
  ThrowIfLinkLost();
  if (active_ != RobotFault::kProtectiveStop && Fires()) ThrowIfLinkLost();
  if (active_ == RobotFault::kProtectiveStop) return Refused();
  return robot_.MoveJ(joints);
}

void FaultyRobot::Stop() {
  ThrowIfLinkLost();
  robot_.Stop();
}

void FaultyRobot::Resume() {
  ThrowIfLinkLost();
  active_.reset();
  robot_.Resume();
}

}  // namespace waymark::sim
