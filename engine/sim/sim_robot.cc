// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/sim_robot.h"

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"

namespace waymark::sim {
namespace {

using robot::JointVector;
using robot::MoveResult;
using robot::MoveStatus;

// Duration of a trapezoidal (or triangular, for short moves) speed profile over `distance`.
double TrapezoidTime(double distance, double speed, double accel) {
  if (distance <= 0.0) return 0.0;
  if (distance <= speed * speed / accel) return 2.0 * std::sqrt(distance / accel);
  return distance / speed + speed / accel;
}

// A random vector in the ball of radius `bound`: normal with sigma = bound / 3 per axis, redrawn
// when outside, so that "±bound" is a hard limit as in a repeatability specification.
Eigen::Vector3d BoundedNormal(std::mt19937_64& rng, double bound) {
  if (bound <= 0.0) return Eigen::Vector3d::Zero();
  std::normal_distribution<double> n(0.0, bound / 3.0);
  for (;;) {
    const Eigen::Vector3d v(n(rng), n(rng), n(rng));
    if (v.norm() <= bound) return v;
  }
}

Eigen::Vector3d RandomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (;;) {
    const Eigen::Vector3d v(n(rng), n(rng), n(rng));
    if (v.norm() > 1e-6) return v.normalized();
  }
}

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

Pose Interpolate(const Pose& from, const Pose& to, double s) {
  const Eigen::Quaterniond qa(from.rotation());
  const Eigen::Quaterniond qb(to.rotation());
  const Eigen::Vector3d p = (1.0 - s) * from.translation() + s * to.translation();
  return Pose(qa.slerp(s, qb).toRotationMatrix(), p, from.target(), from.source());
}

}  // namespace

SimulatedRobot::SimulatedRobot(const RobotErrorOptions& options, std::uint64_t seed,
                               const JointVector& initial_joints, const robot::JointLimits& limits)
    : model_(options, seed),
      controller_kinematics_(robot::DhParameters::NominalUr10(),
                             [&] {
                               robot::IkOptions ik;
                               ik.limits = limits;
                               return ik;
                             }()),
      seed_(seed),
      joints_(initial_joints) {
  Require(limits.Contains(initial_joints), "SimulatedRobot: initial_joints outside the limits");
}

Pose SimulatedRobot::BaseFromFlange() const { return model_.ReportedBaseFromFlange(joints_); }

void SimulatedRobot::Stop() { state_ = robot::RobotState::kStopped; }
void SimulatedRobot::Resume() { state_ = robot::RobotState::kIdle; }

void SimulatedRobot::AdvanceClock(double seconds) {
  Require(std::isfinite(seconds) && seconds >= 0.0, "AdvanceClock: seconds must be >= 0");
  now_s_ += seconds;
}

double SimulatedRobot::LinearMotionTime(double distance_m, double angle_rad) const {
  const RobotErrorOptions& o = model_.options();
  const double t_linear = TrapezoidTime(distance_m, o.max_speed_m_s, o.max_accel_m_s2);
  const double t_angular = TrapezoidTime(angle_rad, RadFromDeg(o.max_angular_speed_deg_s),
                                         RadFromDeg(o.max_angular_accel_deg_s2));
  return o.settle_overhead_s + std::max(t_linear, t_angular);
}

double SimulatedRobot::JointMotionTime(const JointVector& from, const JointVector& to) const {
  const RobotErrorOptions& o = model_.options();
  return o.settle_overhead_s + TrapezoidTime(robot::MaxJointDistance(from, to),
                                             RadFromDeg(o.max_joint_speed_deg_s),
                                             RadFromDeg(o.max_joint_accel_deg_s2));
}

MoveResult SimulatedRobot::NotReady() const {
  MoveResult r;
  r.status = MoveStatus::kRefusedNotReady;
  r.message = "robot is " + robot::ToString(state_) +
              "; command refused. Clear the stop (Resume) before sending moves.";
  r.joints = joints_;
  r.base_from_flange = BaseFromFlange();
  return r;
}

MoveResult SimulatedRobot::Ignored(const PoseDifference& step) const {
  const RobotErrorOptions& o = model_.options();
  MoveResult r;
  r.status = MoveStatus::kIgnoredTooSmall;
  r.step_mm = MmFromM(step.translation_m);
  r.step_deg = DegFromRad(step.rotation_rad);
  r.message = "command of " + Num(r.step_mm) + " mm / " + Num(r.step_deg) +
              " deg is below the controller's minimum increment (" + Num(o.min_increment_mm) +
              " mm / " + Num(o.min_increment_deg) + " deg); the robot did not move";
  r.joints = joints_;
  r.base_from_flange = BaseFromFlange();
  return r;
}

bool SimulatedRobot::LinearPathFeasible(const Pose& from, const Pose& to, const JointVector& start,
                                        std::string& why) const {
  constexpr int kSamples = 10;
  constexpr double kMaxJointJumpRad = 0.35;  // ~20° between samples: a singularity crossing
  JointVector previous = start;
  for (int i = 1; i <= kSamples; ++i) {
    const Pose p = Interpolate(from, to, static_cast<double>(i) / kSamples);
    const robot::NearestIkResult ik = controller_kinematics_.NearestSolution(p, previous);
    if (ik.status != robot::IkStatus::kSolved) {
      why = "the straight-line path leaves the workspace at " + Num(100.0 * i / kSamples) +
            "% of the way: " + ik.message;
      return false;
    }
    if (ik.joint_distance_rad > kMaxJointJumpRad) {
      why = "the straight-line path passes a singularity (a joint would turn " +
            Num(DegFromRad(ik.joint_distance_rad)) + " deg within " + Num(100.0 / kSamples) +
            "% of the path); use a joint move";
      return false;
    }
    previous = ik.solution.joints;
  }
  return true;
}

void SimulatedRobot::FinishMotion(double duration_s, const Eigen::Vector3d& move_direction) {
  now_s_ += duration_s;
  motion_end_s_ = now_s_;
  ++moves_executed_;
  const RobotErrorOptions& o = model_.options();
  // One independent random stream per move: the result depends only on seed and move number.
  std::seed_seq seq{static_cast<std::uint32_t>(seed_), static_cast<std::uint32_t>(seed_ >> 32),
                    static_cast<std::uint32_t>(motion_count_), 0x2b0bu};
  ++motion_count_;
  std::mt19937_64 rng(seq);
  if (o.perfect) {
    repeat_translation_m_.setZero();
    repeat_rotation_.setZero();
  } else {
    repeat_translation_m_ = BoundedNormal(rng, MFromMm(o.repeatability_mm));
    repeat_rotation_ = BoundedNormal(rng, RadFromDeg(o.repeatability_deg));
  }
  // The flange swings mostly along the direction it was moving.
  vibration_direction_ =
      move_direction.norm() > 1e-9 ? Eigen::Vector3d(move_direction.normalized()) : RandomUnit(rng);
  vibration_axis_ = RandomUnit(rng);
}

MoveResult SimulatedRobot::MoveL(const Pose& base_from_flange) {
  robot::RequireBaseFromFlange(base_from_flange);
  if (state_ != robot::RobotState::kIdle) return NotReady();
  const RobotErrorOptions& o = model_.options();
  const Pose current = BaseFromFlange();
  const PoseDifference step = Difference(current, base_from_flange);
  if (MmFromM(step.translation_m) < o.min_increment_mm &&
      DegFromRad(step.rotation_rad) < o.min_increment_deg) {
    ++moves_ignored_;
    return Ignored(step);
  }
  MoveResult r;
  r.step_mm = MmFromM(step.translation_m);
  r.step_deg = DegFromRad(step.rotation_rad);
  const robot::NearestIkResult ik =
      controller_kinematics_.NearestSolution(base_from_flange, joints_);
  std::string why;
  if (ik.status != robot::IkStatus::kSolved) {
    why = ik.message;
  } else {
    LinearPathFeasible(current, base_from_flange, joints_, why);
  }
  if (!why.empty()) {
    r.status = MoveStatus::kUnreachable;
    r.message = "linear move refused: " + why;
    r.joints = joints_;
    r.base_from_flange = current;
    return r;
  }
  joints_ = ik.solution.joints;
  r.duration_s = LinearMotionTime(step.translation_m, step.rotation_rad);
  FinishMotion(r.duration_s, base_from_flange.translation() - current.translation());
  r.status = MoveStatus::kDone;
  r.joints = joints_;
  r.base_from_flange = BaseFromFlange();
  r.message = "moved " + Num(r.step_mm) + " mm / " + Num(r.step_deg) + " deg in " +
              Num(r.duration_s) + " s";
  return r;
}

MoveResult SimulatedRobot::MoveJ(const JointVector& joints) {
  for (int i = 0; i < robot::kJointCount; ++i)
    Require(std::isfinite(joints[i]), "joint is not finite");
  if (state_ != robot::RobotState::kIdle) return NotReady();
  const Pose current = BaseFromFlange();
  MoveResult r;
  if (!controller_kinematics_.options().limits.Contains(joints)) {
    r.status = MoveStatus::kUnreachable;
    r.message = "joint move refused: target joints outside the joint limits";
    r.joints = joints_;
    r.base_from_flange = current;
    return r;
  }
  const Pose target = model_.ReportedBaseFromFlange(joints);
  const PoseDifference step = Difference(current, target);
  const RobotErrorOptions& o = model_.options();
  if (MmFromM(step.translation_m) < o.min_increment_mm &&
      DegFromRad(step.rotation_rad) < o.min_increment_deg) {
    ++moves_ignored_;
    return Ignored(step);
  }
  r.step_mm = MmFromM(step.translation_m);
  r.step_deg = DegFromRad(step.rotation_rad);
  r.duration_s = JointMotionTime(joints_, joints);
  joints_ = joints;
  FinishMotion(r.duration_s, target.translation() - current.translation());
  r.status = MoveStatus::kDone;
  r.joints = joints_;
  r.base_from_flange = BaseFromFlange();
  r.message = "joint move of " + Num(r.step_mm) + " mm / " + Num(r.step_deg) + " deg in " +
              Num(r.duration_s) + " s";
  return r;
}

Pose SimulatedRobot::TrueBaseFromFlangeSettled() const {
  const Pose settled = model_.TrueBaseFromFlange(joints_);
  return Pose(RotationFromRotationVector(repeat_rotation_) * settled.rotation(),
              settled.translation() + repeat_translation_m_, Frame::Base(), Frame::Flange());
}

Pose SimulatedRobot::TrueBaseFromFlangeAt(double time_since_motion_end_s) const {
  Require(std::isfinite(time_since_motion_end_s) && time_since_motion_end_s >= 0.0,
          "TrueBaseFromFlangeAt: time_since_motion_end_s must be >= 0");
  const Pose settled = TrueBaseFromFlangeSettled();
  const RobotErrorOptions& o = model_.options();
  if (o.perfect) return settled;
  const double t = time_since_motion_end_s;
  const double envelope =
      std::exp(-t / o.vibration_decay_s) * std::cos(2.0 * kPi * o.vibration_frequency_hz * t);
  const Eigen::Vector3d dp = MFromMm(o.vibration_amplitude_mm) * envelope * vibration_direction_;
  const Eigen::Vector3d dr = RadFromDeg(o.vibration_amplitude_deg) * envelope * vibration_axis_;
  return Pose(RotationFromRotationVector(dr) * settled.rotation(), settled.translation() + dp,
              Frame::Base(), Frame::Flange());
}

Pose SimulatedRobot::TrueBaseFromFlange() const {
  return TrueBaseFromFlangeAt(std::max(0.0, TimeSinceMotionEnd()));
}

}  // namespace waymark::sim
