// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/robot_error_model.h"

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <cmath>
#include <random>
#include <sstream>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/geometry/rotation.h"

namespace waymark::sim {
namespace {

constexpr double kGravity = 9.81;  // m/s^2

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void NonNegative(double value, const char* name, std::vector<std::string>& problems) {
  if (!(std::isfinite(value) && value >= 0.0))
    problems.push_back(std::string(name) + " = " + Num(value) + " must be finite and >= 0");
}

void Positive(double value, const char* name, std::vector<std::string>& problems) {
  if (!(std::isfinite(value) && value > 0.0))
    problems.push_back(std::string(name) + " = " + Num(value) + " must be finite and > 0");
}

// Independent random streams per purpose, all from one seed.
std::mt19937_64 Stream(std::uint64_t seed, std::uint64_t purpose) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(purpose), 0x57a7u};
  return std::mt19937_64(seq);
}

robot::DhParameters DrawTrueDh(const RobotErrorOptions& o, std::mt19937_64& rng) {
  robot::DhParameters dh = robot::DhParameters::NominalUr10();
  if (o.perfect) return dh;
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < robot::kJointCount; ++i) {
    const double offset_sigma =
        i < 3 ? o.joint_zero_offset_sigma_deg : o.wrist_zero_offset_sigma_deg;
    dh.theta_offset[i] += RadFromDeg(offset_sigma) * n(rng);
    dh.a[i] += MFromMm(o.link_length_sigma_mm) * n(rng);
    dh.d[i] += MFromMm(o.link_length_sigma_mm) * n(rng);
    dh.alpha[i] += RadFromDeg(o.link_twist_sigma_deg) * n(rng);
  }
  return dh;
}

}  // namespace

std::vector<std::string> RobotErrorOptions::Validate() const {
  std::vector<std::string> p;
  NonNegative(joint_zero_offset_sigma_deg, "joint_zero_offset_sigma_deg", p);
  NonNegative(wrist_zero_offset_sigma_deg, "wrist_zero_offset_sigma_deg", p);
  NonNegative(link_length_sigma_mm, "link_length_sigma_mm", p);
  NonNegative(link_twist_sigma_deg, "link_twist_sigma_deg", p);
  NonNegative(wrist_axis_tilt_sigma_deg, "wrist_axis_tilt_sigma_deg", p);
  NonNegative(joint_elasticity_deg_per_nm, "joint_elasticity_deg_per_nm", p);
  NonNegative(payload_kg, "payload_kg", p);
  if (std::isfinite(payload_kg) && payload_kg > 10.0)
    p.push_back("payload_kg = " + Num(payload_kg) + " exceeds the UR10's 10 kg payload");
  NonNegative(payload_com_mm, "payload_com_mm", p);
  NonNegative(repeatability_mm, "repeatability_mm", p);
  NonNegative(repeatability_deg, "repeatability_deg", p);
  NonNegative(min_increment_mm, "min_increment_mm", p);
  NonNegative(min_increment_deg, "min_increment_deg", p);
  Positive(max_speed_m_s, "max_speed_m_s", p);
  Positive(max_accel_m_s2, "max_accel_m_s2", p);
  Positive(max_angular_speed_deg_s, "max_angular_speed_deg_s", p);
  Positive(max_angular_accel_deg_s2, "max_angular_accel_deg_s2", p);
  Positive(max_joint_speed_deg_s, "max_joint_speed_deg_s", p);
  Positive(max_joint_accel_deg_s2, "max_joint_accel_deg_s2", p);
  NonNegative(settle_overhead_s, "settle_overhead_s", p);
  NonNegative(vibration_amplitude_mm, "vibration_amplitude_mm", p);
  NonNegative(vibration_amplitude_deg, "vibration_amplitude_deg", p);
  Positive(vibration_decay_s, "vibration_decay_s", p);
  Positive(vibration_frequency_hz, "vibration_frequency_hz", p);
  return p;
}

RobotErrorModel::RobotErrorModel(const RobotErrorOptions& options, std::uint64_t seed)
    : options_(options), nominal_(), true_kinematics_([&] {
        ThrowIfProblems("RobotErrorOptions", options.Validate());
        std::mt19937_64 rng = Stream(seed, 1);
        return robot::Ur10Kinematics(DrawTrueDh(options, rng));
      }()) {
  if (!options_.perfect) {
    std::mt19937_64 rng = Stream(seed, 2);
    std::normal_distribution<double> n(0.0, RadFromDeg(options_.wrist_axis_tilt_sigma_deg));
    // Tilt about x and y of link 5 (the axis itself is z: a rotation about it is a zero offset).
    wrist_axis_tilt_ = Eigen::Vector3d(n(rng), n(rng), 0.0);
  }
}

robot::JointVector RobotErrorModel::GravityTorqueNm(const robot::JointVector& joints) const {
  // Link frames of the nominal arm are accurate enough for torques (errors ~1e-3 relative).
  const auto frames = nominal_.LinkFrames(joints);
  // Centre of mass of link i (1..6) approximated as the midpoint of its frame origins; the
  // payload sits payload_com_mm along the flange z axis.
  std::array<Eigen::Vector3d, 7> com;
  for (int i = 1; i <= 6; ++i) {
    com[i] = 0.5 * (frames[i - 1].translation() + frames[i].translation());
  }
  const Eigen::Vector3d payload_com =
      frames[6] * Eigen::Vector3d(0.0, 0.0, MFromMm(options_.payload_com_mm));
  const Eigen::Vector3d g(0.0, 0.0, -kGravity);
  robot::JointVector torque{};
  for (int joint = 0; joint < robot::kJointCount; ++joint) {
    // Joint `joint` turns about z of frame `joint` and carries links joint+1..6 and the payload.
    const Eigen::Vector3d axis = frames[joint].rotation().col(2);
    const Eigen::Vector3d origin = frames[joint].translation();
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    for (int link = joint + 1; link <= 6; ++link) {
      moment += (com[link] - origin).cross(kUr10LinkMassKg[link - 1] * g);
    }
    moment += (payload_com - origin).cross(options_.payload_kg * g);
    torque[joint] = axis.dot(moment);
  }
  return torque;
}

robot::JointVector RobotErrorModel::ElasticDeflectionRad(const robot::JointVector& joints) const {
  robot::JointVector deflection{};
  if (options_.perfect) return deflection;
  const robot::JointVector torque = GravityTorqueNm(joints);
  const double compliance = RadFromDeg(options_.joint_elasticity_deg_per_nm);
  // The joint yields in the direction gravity pulls it.
  for (int joint = 1; joint <= 3; ++joint) deflection[joint] = compliance * torque[joint];
  return deflection;
}

Pose RobotErrorModel::TrueBaseFromFlange(const robot::JointVector& commanded) const {
  robot::JointVector q = commanded;
  const robot::JointVector deflection = ElasticDeflectionRad(commanded);
  for (int i = 0; i < robot::kJointCount; ++i) q[i] += deflection[i];
  const auto frames = true_kinematics_.LinkFrames(q);
  if (wrist_axis_tilt_.isZero()) return frames[6];
  // Tilt of the wrist-3 axis about the point where it meets the flange face: expressed in the
  // link-5 frame, applied at the flange origin, so the flange origin does not move.
  const Eigen::Isometry3d& base_from_link5 = frames[5].isometry();
  const Eigen::Vector3d pivot_in_link5 = base_from_link5.inverse() * frames[6].translation();
  Eigen::Isometry3d tilt = Eigen::Isometry3d::Identity();
  tilt.linear() = RotationFromRotationVector(wrist_axis_tilt_);
  tilt.translation() = pivot_in_link5 - tilt.linear() * pivot_in_link5;
  const Eigen::Isometry3d t =
      base_from_link5 * tilt * base_from_link5.inverse() * frames[6].isometry();
  Eigen::Isometry3d clean = t;
  clean.linear() = Eigen::Quaterniond(t.linear()).normalized().toRotationMatrix();
  return Pose(clean, Frame::Base(), Frame::Flange());
}

Pose RobotErrorModel::ReportedBaseFromFlange(const robot::JointVector& commanded) const {
  return nominal_.BaseFromFlange(commanded);
}

robot::JointVector HomeJoints() { return {-kPi / 2, -kPi / 2, kPi / 2, -kPi / 2, -kPi / 2, 0.0}; }

std::vector<Pose> GridOfFlangePoses(int rows, int cols, const Eigen::Vector3d& centre_m,
                                    double spacing_m) {
  Require(rows >= 2 && cols >= 2, "GridOfFlangePoses: need at least 2 rows and 2 columns");
  Require(std::isfinite(spacing_m) && spacing_m > 0.0, "GridOfFlangePoses: spacing_m must be > 0");
  Eigen::Matrix3d tool_down;
  tool_down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  std::vector<Pose> grid;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector3d p = centre_m + Eigen::Vector3d((c - 0.5 * (cols - 1)) * spacing_m,
                                                           (r - 0.5 * (rows - 1)) * spacing_m, 0.0);
      grid.emplace_back(tool_down, p, Frame::Base(), Frame::Flange());
    }
  }
  return grid;
}

ErrorFieldStats MeasureErrorField(const RobotErrorModel& model, const std::vector<Pose>& grid,
                                  int rows, int cols) {
  Require(rows >= 2 && cols >= 2 && static_cast<int>(grid.size()) == rows * cols,
          "MeasureErrorField: grid must have rows * cols poses");
  ErrorFieldStats stats;
  stats.rows = rows;
  stats.cols = cols;
  std::vector<double> position_norm;
  std::vector<double> rotation_norm;
  std::array<std::vector<double>, 3> pc;
  std::array<std::vector<double>, 3> rc;
  robot::JointVector previous = HomeJoints();
  for (const Pose& target : grid) {
    const robot::NearestIkResult ik = model.nominal().NearestSolution(target, previous);
    Require(ik.status == robot::IkStatus::kSolved,
            "MeasureErrorField: grid pose unreachable: " + ik.message);
    previous = ik.solution.joints;
    ErrorFieldPoint point;
    point.reported_base_from_flange = model.ReportedBaseFromFlange(ik.solution.joints);
    point.true_base_from_flange = model.TrueBaseFromFlange(ik.solution.joints);
    point.position_error_mm = (point.true_base_from_flange.translation() -
                               point.reported_base_from_flange.translation()) *
                              kMmPerM;
    point.rotation_error_deg =
        RotationVectorFromRotation(point.true_base_from_flange.rotation() *
                                   point.reported_base_from_flange.rotation().transpose()) *
        (180.0 / kPi);
    position_norm.push_back(point.position_error_mm.norm());
    rotation_norm.push_back(point.rotation_error_deg.norm());
    for (int k = 0; k < 3; ++k) {
      pc[k].push_back(point.position_error_mm[k]);
      rc[k].push_back(point.rotation_error_deg[k]);
    }
    stats.points.push_back(point);
  }
  stats.position_error_mm = Describe(position_norm);
  stats.rotation_error_deg = Describe(rotation_norm);
  for (int k = 0; k < 3; ++k) {
    stats.position_component_mm[k] = Describe(pc[k]);
    stats.rotation_component_deg[k] = Describe(rc[k]);
    stats.position_range_mm =
        std::max(stats.position_range_mm, stats.position_component_mm[k].range);
    stats.rotation_range_deg =
        std::max(stats.rotation_range_deg, stats.rotation_component_deg[k].range);
  }
  // Smoothness: largest change between horizontal or vertical grid neighbours.
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const ErrorFieldPoint& a = stats.points[r * cols + c];
      for (const auto& [dr, dc] : {std::pair{0, 1}, std::pair{1, 0}}) {
        if (r + dr >= rows || c + dc >= cols) continue;
        const ErrorFieldPoint& b = stats.points[(r + dr) * cols + (c + dc)];
        stats.max_neighbour_position_step_mm =
            std::max(stats.max_neighbour_position_step_mm,
                     (a.position_error_mm - b.position_error_mm).norm());
        stats.max_neighbour_rotation_step_deg =
            std::max(stats.max_neighbour_rotation_step_deg,
                     (a.rotation_error_deg - b.rotation_error_deg).norm());
      }
    }
  }
  // Linearity: affine least squares per component over the reported positions.
  Eigen::MatrixXd design(grid.size(), 4);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    design.row(i) << grid[i].translation().transpose(), 1.0;
  }
  const auto qr = design.colPivHouseholderQr();
  auto nonlinearity = [&](const std::vector<double>& values, double range) {
    if (range <= 0.0) return 0.0;
    const Eigen::VectorXd y = Eigen::Map<const Eigen::VectorXd>(values.data(), values.size());
    const Eigen::VectorXd residual = y - design * qr.solve(y);
    return std::sqrt(residual.squaredNorm() / values.size()) / range;
  };
  for (int k = 0; k < 3; ++k) {
    stats.position_nonlinearity = std::max(
        stats.position_nonlinearity, nonlinearity(pc[k], stats.position_component_mm[k].range));
    stats.rotation_nonlinearity = std::max(
        stats.rotation_nonlinearity, nonlinearity(rc[k], stats.rotation_component_deg[k].range));
  }
  return stats;
}

}  // namespace waymark::sim
