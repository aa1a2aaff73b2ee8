// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The gripper as the jobs see it (issue 15): open, close, and whether it holds something. The
// simulated gripper (engine/sim) records where the true tool was when it closed; the real one
// drives the robot's tool outputs (robot/ur/, issue 16). Failures of the device throw
// waymark::EnvironmentError (kRobot).

#include <string>

namespace waymark::robot {

enum class GripperState { kOpen, kClosed, kHolding, kError };
std::string ToString(GripperState state);

class Gripper {
 public:
  virtual ~Gripper() = default;
  virtual GripperState State() const = 0;
  // Closes; true when it holds an object afterwards.
  virtual bool Close() = 0;
  virtual void Open() = 0;
};

}  // namespace waymark::robot
