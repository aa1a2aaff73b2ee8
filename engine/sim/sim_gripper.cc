// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/sim_gripper.h"

#include <cmath>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::sim {

std::vector<std::string> SimGripperOptions::Validate() const {
  std::vector<std::string> problems;
  if (!(std::isfinite(capture_mm) && capture_mm > 0.0)) {
    problems.push_back("capture_mm: must be > 0, got " + Fixed(capture_mm, 3));
  }
  if (!(std::isfinite(capture_deg) && capture_deg > 0.0)) {
    problems.push_back("capture_deg: must be > 0, got " + Fixed(capture_deg, 3));
  }
  return problems;
}

SimulatedGripper::SimulatedGripper(ToolPoseProvider true_world_from_tool, SimGripperOptions options)
    : provider_(std::move(true_world_from_tool)), options_(options) {
  Require(static_cast<bool>(provider_), "SimulatedGripper needs a true tool pose provider");
  const std::vector<std::string> problems = options_.Validate();
  Require(problems.empty(), "SimulatedGripper options: " + Join(problems, "; "));
}

void SimulatedGripper::SetGraspTarget(const std::string& name, const Pose& true_world_from_grasp) {
  target_name_ = name;
  world_from_grasp_ = true_world_from_grasp.WithFrames({}, {});
}

void SimulatedGripper::ClearGraspTarget() {
  target_name_.clear();
  world_from_grasp_.reset();
}

void SimulatedGripper::LoadPart(const std::string& part) {
  state_ = robot::GripperState::kHolding;
  held_ = part;
  tool_from_held_ = Pose::Identity();
}

void SimulatedGripper::ClearFault() {
  injected_fault_.clear();
  if (state_ == robot::GripperState::kError) state_ = robot::GripperState::kOpen;
}

void SimulatedGripper::ThrowIfFaulted() {
  if (injected_fault_.empty()) return;
  state_ = robot::GripperState::kError;
  throw EnvironmentError(EnvironmentKind::kRobot, injected_fault_);
}

GripperEvent SimulatedGripper::Record(GripperEvent::Kind kind) const {
  GripperEvent e;
  e.kind = kind;
  e.target = target_name_;
  e.world_from_tool = provider_().WithFrames({}, {});
  if (world_from_grasp_) {
    e.world_from_grasp = *world_from_grasp_;
    e.grasp_from_tool = world_from_grasp_->inverse() * e.world_from_tool;
    const PoseDifference d = Difference(*world_from_grasp_, e.world_from_tool);
    e.error_mm = MmFromM(d.translation_m);
    e.error_deg = DegFromRad(d.rotation_rad);
  }
  return e;
}

bool SimulatedGripper::Close() {
  ThrowIfFaulted();
  GripperEvent e = Record(GripperEvent::Kind::kClose);
  if (state_ == robot::GripperState::kHolding) {
    e.holding_after = true;  // already closed on the part: nothing changes
    events_.push_back(e);
    return true;
  }
  const bool within =
      e.grasp_from_tool && e.error_mm <= options_.capture_mm && e.error_deg <= options_.capture_deg;
  if (within) {
    state_ = robot::GripperState::kHolding;
    held_ = target_name_;
    // The part sits in the jaws where it was: its grasp frame seen from the tool.
    tool_from_held_ = e.grasp_from_tool->inverse();
  } else {
    state_ = robot::GripperState::kClosed;
  }
  e.holding_after = within;
  events_.push_back(e);
  return within;
}

void SimulatedGripper::Open() {
  ThrowIfFaulted();
  GripperEvent e = Record(GripperEvent::Kind::kOpen);
  state_ = robot::GripperState::kOpen;
  held_.clear();
  tool_from_held_.reset();
  e.holding_after = false;
  events_.push_back(e);
}

}  // namespace waymark::sim
