// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/pose.h"

#include <Eigen/SVD>
#include <cmath>
#include <cstdio>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"

namespace waymark {
namespace {

// An isometry's linear part must be a proper rotation; anything else is a caller bug.
void RequireRotation(const Eigen::Matrix3d& r) {
  const double orthogonality = (r.transpose() * r - Eigen::Matrix3d::Identity()).norm();
  Require(r.allFinite(), "pose rotation has non-finite entries");
  Require(orthogonality < 1e-6, "pose rotation is not orthonormal (|R^T R - I| = " +
                                    std::to_string(orthogonality) + ", need < 1e-6)");
  Require(r.determinant() > 0.0, "pose rotation has determinant -1 (a reflection)");
}

}  // namespace

Pose::Pose(const Eigen::Isometry3d& target_from_source, Frame target, Frame source)
    : transform_(target_from_source), target_(target), source_(source) {
  RequireRotation(transform_.linear());
  Require(transform_.translation().allFinite(), "pose translation has non-finite entries");
}

Pose::Pose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation_m, Frame target,
           Frame source)
    : target_(target), source_(source) {
  RequireRotation(rotation);
  Require(translation_m.allFinite(), "pose translation has non-finite entries");
  transform_.linear() = rotation;
  transform_.translation() = translation_m;
}

Pose Pose::Identity(Frame target, Frame source) {
  return Pose(Eigen::Isometry3d::Identity(), target, source);
}

Pose Pose::FromXyzMmEulerDeg(const Vector6d& v, Frame target, Frame source) {
  const Eigen::Matrix3d r =
      RotationFromEuler({RadFromDeg(v[3]), RadFromDeg(v[4]), RadFromDeg(v[5])});
  return Pose(r, v.head<3>() / kMmPerM, target, source);
}

Pose Pose::FromTranslationRotationVector(const Eigen::Vector3d& translation_m,
                                         const Eigen::Vector3d& rotation_vector, Frame target,
                                         Frame source) {
  return Pose(RotationFromRotationVector(rotation_vector), translation_m, target, source);
}

Pose Pose::inverse() const {
  Pose result;
  result.transform_ = transform_.inverse(Eigen::Isometry);
  result.target_ = source_;
  result.source_ = target_;
  return result;
}

Pose Pose::WithFrames(Frame target, Frame source) const {
  Pose result = *this;
  result.target_ = target;
  result.source_ = source;
  return result;
}

Pose Pose::operator*(const Pose& middle_from_other) const {
  if (source_.IsSpecified() && middle_from_other.target_.IsSpecified() &&
      source_ != middle_from_other.target_) {
    ThrowInvalidArgument("pose composition " + waymark::ToString(target_) + "_from_" +
                         waymark::ToString(source_) + " * " +
                         waymark::ToString(middle_from_other.target_) + "_from_" +
                         waymark::ToString(middle_from_other.source_) + ": inner frames differ");
  }
  Pose result;
  result.transform_ = transform_ * middle_from_other.transform_;
  result.target_ = target_;
  result.source_ = middle_from_other.source_;
  return result;
}

Eigen::Vector3d Pose::operator*(const Eigen::Vector3d& point_in_source) const {
  return transform_ * point_in_source;
}

Vector6d Pose::ToXyzMmEulerDeg() const {
  const EulerAngles e = EulerFromRotation(transform_.linear());
  Vector6d v;
  v << transform_.translation() * kMmPerM, DegFromRad(e.alpha), DegFromRad(e.beta),
      DegFromRad(e.gamma);
  return v;
}

Eigen::Vector3d Pose::RotationVector() const {
  return RotationVectorFromRotation(transform_.linear());
}

bool Pose::IsApprox(const Pose& other, double translation_tol_m, double rotation_tol_rad) const {
  const PoseDifference d = Difference(*this, other);
  return d.translation_m <= translation_tol_m && d.rotation_rad <= rotation_tol_rad;
}

std::string Pose::ToString() const {
  const Vector6d v = ToXyzMmEulerDeg();
  char buffer[160];
  std::snprintf(buffer, sizeof(buffer), "[%.3f, %.3f, %.3f mm, %.4f, %.4f, %.4f deg]", v[0], v[1],
                v[2], v[3], v[4], v[5]);
  return waymark::ToString(target_) + "_from_" + waymark::ToString(source_) + " " + buffer;
}

PoseDifference Difference(const Pose& a, const Pose& b) {
  const Eigen::Isometry3d a_from_b = a.isometry().inverse(Eigen::Isometry) * b.isometry();
  return {a_from_b.translation().norm(), RotationAngle(a_from_b.linear())};
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

}  // namespace waymark
