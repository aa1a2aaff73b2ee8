// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Rotation parametrisations: the thesis's Euler convention (Eq. 3–7), UR rotation vectors
// (axis * angle) and unit quaternions. All angles in radians.

#include <Eigen/Geometry>

namespace waymark {

// Thesis Euler angles: R = Rx(alpha) · Ry(beta) · Rz(gamma) (Eq. 4, "yaw-pitch-roll").
struct EulerAngles {
  double alpha = 0.0;  // about X, (-pi, pi]
  double beta = 0.0;   // about Y, [-pi/2, pi/2]
  double gamma = 0.0;  // about Z, (-pi, pi]
};

Eigen::Matrix3d RotationFromEuler(const EulerAngles& angles);

// Decomposition of Eq. 5–7. Away from gimbal lock alpha follows Eq. 5; gamma is then taken from
// Rx(alpha)^T · R, so that R is rebuilt to rounding error even within 1e-6 rad of
// beta = ±pi/2, where Eq. 5's gamma alone would lose ~1e-10 relative accuracy per 1e-6 of
// cos(beta). At gimbal lock (cos(beta) below 1e-12) the thesis's convention alpha = 0 is used and
// gamma carries alpha ± gamma (Eq. 6–7). Note: for beta = -pi/2 the combination that is
// observable is gamma - alpha = atan2(R21, R22) (Eq. 7 prints alpha - gamma, which is the same
// once alpha = 0 up to the sign of the printed relation; our tests check the rebuilt matrix).
EulerAngles EulerFromRotation(const Eigen::Matrix3d& r);

// UR rotation vector: unit axis times angle in [0, pi]. Exact at 0 (zero vector) and stable at
// pi (axis from the quaternion, sign chosen with the first non-zero component positive).
Eigen::Vector3d RotationVectorFromRotation(const Eigen::Matrix3d& r);
Eigen::Matrix3d RotationFromRotationVector(const Eigen::Vector3d& rotation_vector);

// Unit quaternion with w >= 0 (the hemisphere used for storage and averaging).
Eigen::Quaterniond CanonicalQuaternion(const Eigen::Matrix3d& r);

// Angle of a rotation in [0, pi], accurate for small angles (uses the quaternion, not acos).
double RotationAngle(const Eigen::Matrix3d& r);

// Degrees wrapped to [0, 360), as the thesis's tables print angles (e.g. 359.63 in Table 9).
double WrapDeg360(double degrees);
// Degrees wrapped to (-180, 180].
double WrapDeg180(double degrees);

}  // namespace waymark
