// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/rotation.h"

#include <cmath>

#include "engine/core/errors.h"

namespace waymark {
namespace {

// Below this cos(beta) the matrix cannot tell alpha from gamma (gimbal lock, Eq. 6–7).
constexpr double kGimbalLockCosBeta = 1e-12;

}  // namespace

Eigen::Matrix3d RotationFromEuler(const EulerAngles& a) {
  return (Eigen::AngleAxisd(a.alpha, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(a.beta, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(a.gamma, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

EulerAngles EulerFromRotation(const Eigen::Matrix3d& r) {
  Require(r.allFinite(), "EulerFromRotation: matrix has non-finite entries");
  // Thesis indices are 1-based: R13 = r(0, 2), R23 = r(1, 2), R33 = r(2, 2).
  const double cos_beta = std::hypot(r(1, 2), r(2, 2));
  EulerAngles e;
  e.beta = std::atan2(r(0, 2), cos_beta);                                         // Eq. 5
  e.alpha = cos_beta < kGimbalLockCosBeta ? 0.0 : std::atan2(-r(1, 2), r(2, 2));  // Eq. 5 / 6
  // Rx(alpha)^T R = Ry(beta) Rz(gamma); its second row is [sin(gamma), cos(gamma), 0].
  const double ca = std::cos(e.alpha);
  const double sa = std::sin(e.alpha);
  e.gamma = std::atan2(ca * r(1, 0) + sa * r(2, 0), ca * r(1, 1) + sa * r(2, 1));
  return e;
}

Eigen::Quaterniond CanonicalQuaternion(const Eigen::Matrix3d& r) {
  Eigen::Quaterniond q(r);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

double RotationAngle(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q = CanonicalQuaternion(r);
  return 2.0 * std::atan2(q.vec().norm(), q.w());
}

Eigen::Vector3d RotationVectorFromRotation(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q = CanonicalQuaternion(r);
  const double s = q.vec().norm();
  if (s < 1e-300) return Eigen::Vector3d::Zero();
  const double angle = 2.0 * std::atan2(s, q.w());
  Eigen::Vector3d axis = q.vec() / s;
  // At angle pi, axis and -axis are the same rotation: pick a deterministic sign.
  if (std::abs(q.w()) < 1e-15) {
    for (int i = 0; i < 3; ++i) {
      if (std::abs(axis[i]) > 1e-12) {
        if (axis[i] < 0.0) axis = -axis;
        break;
      }
    }
  }
  return axis * angle;
}

Eigen::Matrix3d RotationFromRotationVector(const Eigen::Vector3d& v) {
  Require(v.allFinite(), "rotation vector has non-finite entries");
  const double angle = v.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

double WrapDeg360(double degrees) {
  double wrapped = std::fmod(degrees, 360.0);
  if (wrapped < 0.0) wrapped += 360.0;
  if (wrapped >= 360.0) wrapped -= 360.0;
  return wrapped;
}

double WrapDeg180(double degrees) {
  double wrapped = WrapDeg360(degrees);
  if (wrapped > 180.0) wrapped -= 360.0;
  return wrapped;
}

}  // namespace waymark
