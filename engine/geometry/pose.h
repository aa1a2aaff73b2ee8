// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Pose: a rigid transform target_from_source on Eigen::Isometry3d (metres), optionally tagged
// with the frames it maps between. The thesis writes ^b T_a for what we call b_from_a (Eq. 8–9).
//
//   Pose base_from_object = base_from_flange * flange_from_camera * camera_from_object;
//
// Composition checks itself: when both operands name their frames, the left operand's source
// must equal the right operand's target, or std::invalid_argument is thrown. Untagged poses
// compose with anything (their frames stay unspecified in the result where unknown).

#include <Eigen/Geometry>
#include <string>

#include "engine/geometry/frame.h"

namespace waymark {

// [X, Y, Z, alpha, beta, gamma]: translation and thesis Euler angles (Eq. 4), units as named.
using Vector6d = Eigen::Matrix<double, 6, 1>;

class Pose {
 public:
  // Identity between unspecified frames.
  Pose() = default;
  explicit Pose(const Eigen::Isometry3d& target_from_source, Frame target = Frame::Unspecified(),
                Frame source = Frame::Unspecified());
  Pose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation_m,
       Frame target = Frame::Unspecified(), Frame source = Frame::Unspecified());

  static Pose Identity(Frame target = Frame::Unspecified(), Frame source = Frame::Unspecified());
  // From translation in mm and thesis Euler angles R = Rx(a)·Ry(b)·Rz(g) in degrees.
  static Pose FromXyzMmEulerDeg(const Vector6d& xyz_mm_abg_deg, Frame target = Frame::Unspecified(),
                                Frame source = Frame::Unspecified());
  // From a UR-style pose: translation in metres and rotation vector (axis * angle, radians).
  static Pose FromTranslationRotationVector(const Eigen::Vector3d& translation_m,
                                            const Eigen::Vector3d& rotation_vector,
                                            Frame target = Frame::Unspecified(),
                                            Frame source = Frame::Unspecified());

  const Eigen::Isometry3d& isometry() const { return transform_; }
  Eigen::Matrix3d rotation() const { return transform_.linear(); }
  Eigen::Vector3d translation() const { return transform_.translation(); }
  Eigen::Matrix4d matrix() const { return transform_.matrix(); }
  Frame target() const { return target_; }
  Frame source() const { return source_; }

  // source_from_target.
  Pose inverse() const;
  // Same transform, new frame names.
  Pose WithFrames(Frame target, Frame source) const;

  // target_from_other = (*this: target_from_middle) * (middle_from_other). Checks frames.
  Pose operator*(const Pose& middle_from_other) const;
  // A point given in the source frame, expressed in the target frame.
  Eigen::Vector3d operator*(const Eigen::Vector3d& point_in_source) const;

  // [X, Y, Z] in mm and [alpha, beta, gamma] in degrees, signed in (-180, 180].
  Vector6d ToXyzMmEulerDeg() const;
  // UR-style: rotation vector in radians (angle in [0, pi]).
  Eigen::Vector3d RotationVector() const;

  // True when rotation and translation are within the given tolerances of `other`.
  bool IsApprox(const Pose& other, double translation_tol_m = 1e-12,
                double rotation_tol_rad = 1e-12) const;

  // "camera_from_marker_3 [12.3 mm, ... deg]" for logs and test failures.
  std::string ToString() const;

 private:
  Eigen::Isometry3d transform_ = Eigen::Isometry3d::Identity();
  Frame target_;
  Frame source_;
};

// Translation distance (m) and rotation angle (rad) between two poses: the size of
// a_from_b = a^-1 · b, i.e. how far b is from a. Frames are not checked.
struct PoseDifference {
  double translation_m = 0.0;
  double rotation_rad = 0.0;
};
PoseDifference Difference(const Pose& a, const Pose& b);

// Re-orthonormalises a nearly orthonormal matrix (SVD, determinant +1), e.g. after parsing.
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

}  // namespace waymark
