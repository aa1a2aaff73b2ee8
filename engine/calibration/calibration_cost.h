// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Ceres cost functors of the camera calibrations (templated, autodiff). Private to
// engine/calibration: only its .cc files include this header.
//
// Pose blocks are 6 doubles [angle-axis (3), translation in metres (3)] mapping plate points
// into the camera frame; intrinsic blocks are CameraModel::Parameters() (10 doubles).

#include <ceres/rotation.h>

#include "engine/camera/camera_model.h"

namespace waymark::calibration::detail {

// out = pose * p for a 6-block pose [angle-axis, translation].
template <typename T>
void TransformPoint(const T* pose, const T* p, T* out) {
  ceres::AngleAxisRotatePoint(pose, p, out);
  out[0] += pose[3];
  out[1] += pose[4];
  out[2] += pose[5];
}

// residual = projection of p_cam through the camera parameters - measured pixel; false when the
// point is behind the camera.
template <typename T>
bool ReprojectionResidual(const T* intrinsics, const T* p_cam, const Eigen::Vector2d& pixel,
                          T* residual) {
  T projected[2];
  if (!CameraModel::ProjectWithParameters(intrinsics, p_cam, projected)) return false;
  residual[0] = projected[0] - T(pixel.x());
  residual[1] = projected[1] - T(pixel.y());
  return true;
}

// Reprojection of one plate point seen by one camera: camera_from_plate * P.
struct PlatePointCost {
  PlatePointCost(const Eigen::Vector3d& p_in_plate, const Eigen::Vector2d& pixel)
      : p_(p_in_plate), pixel_(pixel) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* camera_from_plate, T* residual) const {
    const T point[3] = {T(p_.x()), T(p_.y()), T(p_.z())};
    T p_cam[3];
    TransformPoint(camera_from_plate, point, p_cam);
    return ReprojectionResidual(intrinsics, p_cam, pixel_, residual);
  }

  Eigen::Vector3d p_;
  Eigen::Vector2d pixel_;
};

// A plate point seen by the right camera of a stereo pair: right_from_left * left_from_plate * P.
struct StereoRightPointCost {
  StereoRightPointCost(const Eigen::Vector3d& p_in_plate, const Eigen::Vector2d& pixel)
      : p_(p_in_plate), pixel_(pixel) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* right_from_left, const T* left_from_plate,
                  T* residual) const {
    const T point[3] = {T(p_.x()), T(p_.y()), T(p_.z())};
    T p_left[3];
    TransformPoint(left_from_plate, point, p_left);
    T p_right[3];
    TransformPoint(right_from_left, p_left, p_right);
    return ReprojectionResidual(intrinsics, p_right, pixel_, residual);
  }

  Eigen::Vector3d p_;
  Eigen::Vector2d pixel_;
};

}  // namespace waymark::calibration::detail

namespace waymark::calibration::detail {

// Hand-eye closed loop in image space: the plate point P seen from robot pose i,
//   camera_from_plate = X^-1 * base_from_flange_i^-1 * Z,
// projected into the left camera (or, with right_from_left, the right one).
// X = flange_from_camera and Z = base_from_plate as 6-blocks [angle-axis, translation].
struct HandEyePointCost {
  HandEyePointCost(const Eigen::Vector3d& p_in_plate, const Eigen::Vector2d& pixel,
                   const Eigen::Matrix3d& flange_from_base_r,
                   const Eigen::Vector3d& flange_from_base_t, bool right,
                   const Eigen::Matrix3d& right_from_left_r,
                   const Eigen::Vector3d& right_from_left_t)
      : p_(p_in_plate),
        pixel_(pixel),
        fb_r_(flange_from_base_r),
        fb_t_(flange_from_base_t),
        right_(right),
        rl_r_(right_from_left_r),
        rl_t_(right_from_left_t) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* x, const T* z, T* residual) const {
    const T point[3] = {T(p_.x()), T(p_.y()), T(p_.z())};
    T p_base[3];
    TransformPoint(z, point, p_base);
    T p_flange[3];
    for (int r = 0; r < 3; ++r) {
      p_flange[r] = T(fb_t_[r]);
      for (int c = 0; c < 3; ++c) p_flange[r] += T(fb_r_(r, c)) * p_base[c];
    }
    // camera_from_flange = X^-1: rotate (p - t) by -angle-axis.
    const T minus_aa[3] = {-x[0], -x[1], -x[2]};
    const T shifted[3] = {p_flange[0] - x[3], p_flange[1] - x[4], p_flange[2] - x[5]};
    T p_cam[3];
    ceres::AngleAxisRotatePoint(minus_aa, shifted, p_cam);
    if (right_) {
      T p_right[3];
      for (int r = 0; r < 3; ++r) {
        p_right[r] = T(rl_t_[r]);
        for (int c = 0; c < 3; ++c) p_right[r] += T(rl_r_(r, c)) * p_cam[c];
      }
      for (int i = 0; i < 3; ++i) p_cam[i] = p_right[i];
    }
    return ReprojectionResidual(intrinsics, p_cam, pixel_, residual);
  }

  Eigen::Vector3d p_;
  Eigen::Vector2d pixel_;
  Eigen::Matrix3d fb_r_;
  Eigen::Vector3d fb_t_;
  bool right_;
  Eigen::Matrix3d rl_r_;
  Eigen::Vector3d rl_t_;
};

}  // namespace waymark::calibration::detail
