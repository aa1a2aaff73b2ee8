// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Ceres cost functors of the camera calibrations (templated, autodiff). Private to
// engine/calibration: only its .cc files include this header.
//
// Pose blocks are 6 doubles [angle-axis (3), translation in metres (3)] mapping plate points
// into the camera frame; intrinsic blocks are CameraModel::Parameters() (10 doubles).

#include <ceres/rotation.h>

#include "engine/camera/camera_model.h"

namespace waymark::calibration_detail {

// Reprojection of one plate point seen by one camera: camera_from_plate * P.
struct PlatePointCost {
  PlatePointCost(const Eigen::Vector3d& p_in_plate, const Eigen::Vector2d& pixel)
      : p_(p_in_plate), pixel_(pixel) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* camera_from_plate, T* residual) const {
    const T point[3] = {T(p_.x()), T(p_.y()), T(p_.z())};
    T p_cam[3];
    ceres::AngleAxisRotatePoint(camera_from_plate, point, p_cam);
    p_cam[0] += camera_from_plate[3];
    p_cam[1] += camera_from_plate[4];
    p_cam[2] += camera_from_plate[5];
    T projected[2];
    if (!CameraModel::ProjectWithParameters(intrinsics, p_cam, projected)) return false;
    residual[0] = projected[0] - T(pixel_.x());
    residual[1] = projected[1] - T(pixel_.y());
    return true;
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
    ceres::AngleAxisRotatePoint(left_from_plate, point, p_left);
    for (int i = 0; i < 3; ++i) p_left[i] += left_from_plate[3 + i];
    T p_right[3];
    ceres::AngleAxisRotatePoint(right_from_left, p_left, p_right);
    for (int i = 0; i < 3; ++i) p_right[i] += right_from_left[3 + i];
    T projected[2];
    if (!CameraModel::ProjectWithParameters(intrinsics, p_right, projected)) return false;
    residual[0] = projected[0] - T(pixel_.x());
    residual[1] = projected[1] - T(pixel_.y());
    return true;
  }

  Eigen::Vector3d p_;
  Eigen::Vector2d pixel_;
};

}  // namespace waymark::calibration_detail
