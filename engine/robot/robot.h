// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The robot as the rest of Waymark sees it: what a Universal Robots controller offers over its
// interfaces (thesis 5.1.1). It reports the flange pose computed by its own nominal kinematic
// model from its encoders (base_from_flange, frames Base/Flange, metres), and its joints
// (radians). It does not know its own absolute error: that is what visual servoing compensates
// (thesis 4.5.3). Implementations: sim::SimulatedRobot now, the UR driver later; SafeRobot wraps
// any of them with the safety checks of DESIGN.md "Safety of robot commands".

#include <string>

#include "engine/geometry/pose.h"
#include "engine/robot/kinematics.h"

namespace waymark::robot {

enum class RobotState {
  kIdle,     // ready for commands
  kMoving,   // executing a command (asynchronous implementations)
  kStopped,  // stopped by Stop() or a refused command; Resume() before the next move
  kError,    // protective stop / fault; Resume() clears it when the cause is gone
};
std::string ToString(RobotState state);

enum class MoveStatus {
  kDone,             // moved; the robot reports the commanded pose
  kIgnoredTooSmall,  // below the controller's minimum increment: nothing moved (Table 37)
  kUnreachable,      // no inverse-kinematics solution (or outside joint limits)
  kRefusedUnsafe,    // refused by the safety check; the robot was stopped
  kRefusedNotReady,  // robot stopped or in error: call Resume() first
};
std::string ToString(MoveStatus status);

// Throws std::invalid_argument unless `pose` is tagged base_from_flange or untagged: a move
// target in any other frame is a programming error, not a robot failure.
void RequireBaseFromFlange(const Pose& pose);

// What a move command did, with the numbers behind it.
struct MoveResult {
  MoveStatus status = MoveStatus::kDone;
  std::string message;      // plain words, says what to do next when it failed
  JointVector joints{};     // joints after the command (unchanged if nothing moved)
  Pose base_from_flange;    // reported pose after the command
  double step_mm = 0.0;     // commanded translation from the previous reported pose, mm
  double step_deg = 0.0;    // commanded rotation from the previous reported pose, degrees
  double duration_s = 0.0;  // motion time (0 if nothing moved)

  bool Moved() const { return status == MoveStatus::kDone; }
};

class Robot {
 public:
  virtual ~Robot() = default;

  // Reported flange pose (the controller's nominal forward kinematics of its joints).
  virtual Pose BaseFromFlange() const = 0;
  // Reported joints, radians.
  virtual JointVector Joints() const = 0;
  virtual RobotState State() const = 0;

  // Linear move of the flange to `base_from_flange` (frames Base/Flange or untagged).
  virtual MoveResult MoveL(const Pose& base_from_flange) = 0;
  // Joint move.
  virtual MoveResult MoveJ(const JointVector& joints) = 0;
  // Stops now; every later command is refused until Resume().
  virtual void Stop() = 0;
  // Clears a stop (an operator action on a real robot).
  virtual void Resume() = 0;
};

}  // namespace waymark::robot
