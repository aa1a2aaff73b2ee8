// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The simulated gripper (issue 15): a robot::Gripper whose every close and open is also a
// ground-truth record of where the TRUE tool was (the simulated robot's true flange pose times
// flange_from_tool, asked from a provider) against where it should have been (the true grasp
// pose of the object at a pick, of the target at a place). Those records are the jobs' true TCP
// error; the algorithms never see them. Closing holds the object when the true tool is within
// the jaws' capture tolerance of the true grasp pose; opening while holding releases it where
// the true tool is. The scene itself is static (the renderer keeps drawing the parts where the
// scenario put them): holding is bookkeeping, not rendering.
//
// Faults: InjectFault() makes the next Close()/Open() throw EnvironmentError(kRobot) and leaves
// the gripper in kError (a lost tool-I/O link).
//
// Frames: world (workstation), tool (TCS), grasp (the tool's target at offset 0). Metres,
// radians.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/geometry/pose.h"
#include "engine/robot/gripper.h"

namespace waymark::sim {

struct SimGripperOptions {
  double capture_mm = 2.0;   // the jaws close on the part when the true tool is this close, mm
  double capture_deg = 3.0;  // ... and turned by less than this, degrees

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// One close or open with its ground truth.
struct GripperEvent {
  enum class Kind { kClose, kOpen };
  Kind kind = Kind::kClose;
  std::string target;    // name of the grasp target at the time ("" when none was set)
  Pose world_from_tool;  // true tool pose at the event
  std::optional<Pose> world_from_grasp;  // true grasp pose of the target (nullopt: none set)
  // The true TCP error: grasp_from_tool (identity is perfect), its size in mm and degrees.
  std::optional<Pose> grasp_from_tool;
  double error_mm = 0.0, error_deg = 0.0;
  bool holding_after = false;  // the gripper holds the object after the event
};

class SimulatedGripper final : public robot::Gripper {
 public:
  using ToolPoseProvider = std::function<Pose()>;  // true world_from_tool now

  // Throws std::invalid_argument listing every problem of `options`, or without a provider.
  explicit SimulatedGripper(ToolPoseProvider true_world_from_tool, SimGripperOptions options = {});

  robot::GripperState State() const override { return state_; }
  bool Close() override;
  void Open() override;

  // Where the tool should close now (the object at a pick, the target at a place), true pose.
  void SetGraspTarget(const std::string& name, const Pose& true_world_from_grasp);
  void ClearGraspTarget();
  // The operator puts `part` into the closed jaws, as gripped at the grasp (a place job without
  // a pick before it). No event is recorded.
  void LoadPart(const std::string& part);

  // The next Close()/Open() throws EnvironmentError(kRobot) with `message`; state kError until
  // ClearFault().
  void InjectFault(const std::string& message) { injected_fault_ = message; }
  void ClearFault();

  // --- ground truth, for tests and experiments ---
  const std::vector<GripperEvent>& events() const { return events_; }
  // The held object's true pose relative to the tool (set when it closed on it).
  const std::optional<Pose>& tool_from_held() const { return tool_from_held_; }
  const std::string& held() const { return held_; }

 private:
  GripperEvent Record(GripperEvent::Kind kind) const;
  void ThrowIfFaulted();

  ToolPoseProvider provider_;
  SimGripperOptions options_;
  robot::GripperState state_ = robot::GripperState::kOpen;
  std::string target_name_;
  std::optional<Pose> world_from_grasp_;
  std::string held_;
  std::optional<Pose> tool_from_held_;
  std::string injected_fault_;
  std::vector<GripperEvent> events_;
};

}  // namespace waymark::sim
