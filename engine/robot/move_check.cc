// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/robot/move_check.h"

#include <cmath>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/log.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::robot {
namespace {

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void RequirePositive(double value, const char* name, std::vector<std::string>& problems) {
  if (!(std::isfinite(value) && value > 0.0))
    problems.push_back(std::string(name) + " = " + Num(value) + " must be a finite value > 0");
}

constexpr std::array<const char*, 3> kAxis{"x", "y", "z"};

}  // namespace

std::string ToString(RobotState state) {
  switch (state) {
    case RobotState::kIdle:
      return "idle";
    case RobotState::kMoving:
      return "moving";
    case RobotState::kStopped:
      return "stopped";
    case RobotState::kError:
      return "error";
  }
  return "unknown";
}

std::string ToString(MoveStatus status) {
  switch (status) {
    case MoveStatus::kDone:
      return "done";
    case MoveStatus::kIgnoredTooSmall:
      return "ignored (below minimum increment)";
    case MoveStatus::kUnreachable:
      return "unreachable";
    case MoveStatus::kRefusedUnsafe:
      return "refused (unsafe)";
    case MoveStatus::kRefusedNotReady:
      return "refused (robot not ready)";
  }
  return "unknown";
}

void RequireBaseFromFlange(const Pose& pose) {
  const bool target_ok = !pose.target().IsSpecified() || pose.target() == Frame::Base();
  const bool source_ok = !pose.source().IsSpecified() || pose.source() == Frame::Flange();
  Require(target_ok && source_ok, "move target must be base_from_flange, got " +
                                      waymark::ToString(pose.target()) + "_from_" +
                                      waymark::ToString(pose.source()));
}

std::vector<std::string> MoveCheckOptions::Validate() const {
  std::vector<std::string> problems;
  for (int i = 0; i < 3; ++i) {
    const std::string lo = std::string("workspace_min_m[") + std::to_string(i) + "]";
    const std::string hi = std::string("workspace_max_m[") + std::to_string(i) + "]";
    if (!std::isfinite(workspace_min_m[i])) problems.push_back(lo + " is not finite");
    if (!std::isfinite(workspace_max_m[i])) problems.push_back(hi + " is not finite");
    if (std::isfinite(workspace_min_m[i]) && std::isfinite(workspace_max_m[i]) &&
        !(workspace_min_m[i] < workspace_max_m[i])) {
      problems.push_back(lo + " = " + Num(workspace_min_m[i]) + " must be below " + hi + " = " +
                         Num(workspace_max_m[i]) + " (" + kAxis[i] + " of the workspace box)");
    }
  }
  RequirePositive(max_step_mm, "max_step_mm", problems);
  RequirePositive(max_step_deg, "max_step_deg", problems);
  RequirePositive(max_joint_step_deg, "max_joint_step_deg", problems);
  return problems;
}

MoveCheck::MoveCheck(MoveCheckOptions options) : options_(std::move(options)) {
  ThrowIfProblems("MoveCheckOptions", options_.Validate());
}

void MoveCheck::CheckBox(const Pose& target, MoveCheckResult& result) const {
  const Eigen::Vector3d p = target.translation();
  for (int i = 0; i < 3; ++i) {
    if (p[i] < options_.workspace_min_m[i] || p[i] > options_.workspace_max_m[i]) {
      std::ostringstream v;
      v << "target " << kAxis[i] << " = " << MmFromM(p[i]) << " mm is outside the workspace box ["
        << MmFromM(options_.workspace_min_m[i]) << ", " << MmFromM(options_.workspace_max_m[i])
        << "] mm";
      result.violations.push_back(v.str());
    }
  }
}

MoveCheckResult MoveCheck::CheckLinear(const Pose& current, const Pose& target) const {
  MoveCheckResult result;
  const PoseDifference diff = Difference(current, target);
  result.step_mm = MmFromM(diff.translation_m);
  result.step_deg = DegFromRad(diff.rotation_rad);
  CheckBox(target, result);
  if (result.step_mm > options_.max_step_mm) {
    result.violations.push_back("step of " + Num(result.step_mm) +
                                " mm exceeds max_step_mm = " + Num(options_.max_step_mm));
  }
  if (result.step_deg > options_.max_step_deg) {
    result.violations.push_back("rotation of " + Num(result.step_deg) +
                                " deg exceeds max_step_deg = " + Num(options_.max_step_deg));
  }
  result.allowed = result.violations.empty();
  if (!result.allowed) {
    result.message = "move refused and robot stopped: " + Join(result.violations, "; ") +
                     ". Check the detection that produced this target before resuming.";
  }
  return result;
}

MoveCheckResult MoveCheck::CheckJoint(const JointVector& current, const JointVector& target,
                                      const Pose& target_pose) const {
  MoveCheckResult result;
  result.joint_step_deg = DegFromRad(MaxJointDistance(current, target));
  CheckBox(target_pose, result);
  if (result.joint_step_deg > options_.max_joint_step_deg) {
    result.violations.push_back(
        "joint step of " + Num(result.joint_step_deg) +
        " deg exceeds max_joint_step_deg = " + Num(options_.max_joint_step_deg));
  }
  result.allowed = result.violations.empty();
  if (!result.allowed) {
    result.message = "joint move refused and robot stopped: " + Join(result.violations, "; ") + ".";
  }
  return result;
}

SafeRobot::SafeRobot(Robot& robot, MoveCheckOptions options, Ur10Kinematics kinematics)
    : robot_(robot), check_(std::move(options)), kinematics_(std::move(kinematics)) {}

MoveResult SafeRobot::Refuse(const MoveCheckResult& check) {
  robot_.Stop();
  last_refusal_ = check;
  LogWarning("robot", check.message);
  MoveResult result;
  result.status = MoveStatus::kRefusedUnsafe;
  result.message = check.message;
  result.joints = robot_.Joints();
  result.base_from_flange = robot_.BaseFromFlange();
  result.step_mm = check.step_mm;
  result.step_deg = check.step_deg;
  return result;
}

MoveResult SafeRobot::MoveL(const Pose& base_from_flange) {
  RequireBaseFromFlange(base_from_flange);
  const MoveCheckResult check = check_.CheckLinear(robot_.BaseFromFlange(), base_from_flange);
  if (!check.allowed) return Refuse(check);
  return robot_.MoveL(base_from_flange);
}

MoveResult SafeRobot::MoveJ(const JointVector& joints) {
  for (int i = 0; i < kJointCount; ++i) Require(std::isfinite(joints[i]), "joint is not finite");
  const MoveCheckResult check =
      check_.CheckJoint(robot_.Joints(), joints, kinematics_.BaseFromFlange(joints));
  if (!check.allowed) return Refuse(check);
  return robot_.MoveJ(joints);
}

}  // namespace waymark::robot
