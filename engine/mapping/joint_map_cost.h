// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Cost functors of the joint map estimate (joint_map.cc only). Poses are parametrised as right
// perturbations (pose_uncertainty.h) of fixed base poses: T = T0 * (Exp(w), v), so the
// relation blocks' covariance is directly the map's covariance convention.

#include <ceres/rotation.h>

#include <Eigen/Core>
#include <array>

#include "engine/camera/camera_model.h"

namespace waymark::mapping::internal {

// A rigid transform as plain arrays (row-major rotation), shared by the functors by pointer.
struct BasePose {
  std::array<double, 9> r{};  // row-major
  std::array<double, 3> t{};
};

// One marker layout point seen in one raw image:
//   p_object = T_mo^-1 p_marker, p_camera = T_co p_object, [p_right = R_rl p_camera + t_rl],
//   residual = (project(p) - observed) / sigma.
struct MarkerPointCost {
  MarkerPointCost(const Eigen::Vector3d& point_in_marker, const Eigen::Vector2d& observed_px,
                  const double* camera_parameters, const BasePose* right_from_left,
                  const BasePose* camera_from_object, const BasePose* marker_from_object,
                  double sigma_px)
      : p_(point_in_marker),
        observed_(observed_px),
        camera_(camera_parameters),
        right_from_left_(right_from_left),
        co_(camera_from_object),
        mo_(marker_from_object),
        inv_sigma_(1.0 / sigma_px) {}

  template <typename T>
  bool operator()(const T* co_delta, const T* mo_delta, T* residual) const {
    // q = R0_mo^T (p - t0_mo) - v_mo; p_object = Exp(-w_mo) q.
    T d[3];
    for (int i = 0; i < 3; ++i) d[i] = T(p_[i] - mo_->t[i]);
    T q[3];
    for (int i = 0; i < 3; ++i) {
      q[i] = T(mo_->r[0 * 3 + i]) * d[0] + T(mo_->r[1 * 3 + i]) * d[1] +
             T(mo_->r[2 * 3 + i]) * d[2] - mo_delta[3 + i];
    }
    const T minus_w[3] = {-mo_delta[0], -mo_delta[1], -mo_delta[2]};
    T p_object[3];
    ceres::AngleAxisRotatePoint(minus_w, q, p_object);
    // p_camera = R0_co (Exp(w_co) p_object + v_co) + t0_co.
    T rotated[3];
    ceres::AngleAxisRotatePoint(co_delta, p_object, rotated);
    for (int i = 0; i < 3; ++i) rotated[i] += co_delta[3 + i];
    T p_camera[3];
    for (int i = 0; i < 3; ++i) {
      p_camera[i] = T(co_->r[i * 3 + 0]) * rotated[0] + T(co_->r[i * 3 + 1]) * rotated[1] +
                    T(co_->r[i * 3 + 2]) * rotated[2] + T(co_->t[i]);
    }
    T p[3] = {p_camera[0], p_camera[1], p_camera[2]};
    if (right_from_left_ != nullptr) {
      for (int i = 0; i < 3; ++i) {
        p[i] = T(right_from_left_->r[i * 3 + 0]) * p_camera[0] +
               T(right_from_left_->r[i * 3 + 1]) * p_camera[1] +
               T(right_from_left_->r[i * 3 + 2]) * p_camera[2] + T(right_from_left_->t[i]);
      }
    }
    T params[CameraModel::kParameterCount];
    for (int i = 0; i < CameraModel::kParameterCount; ++i) params[i] = T(camera_[i]);
    T pixel[2];
    if (!CameraModel::ProjectWithParameters(params, p, pixel)) return false;
    residual[0] = (pixel[0] - T(observed_.x())) * T(inv_sigma_);
    residual[1] = (pixel[1] - T(observed_.y())) * T(inv_sigma_);
    return true;
  }

 private:
  Eigen::Vector3d p_;
  Eigen::Vector2d observed_;
  const double* camera_;
  const BasePose* right_from_left_;
  const BasePose* co_;
  const BasePose* mo_;
  double inv_sigma_;
};

// The view's object pose as a prior: its base is the prior itself, so the right perturbation
// from the prior is the block's delta; residual = S delta with S^T S = covariance^-1.
struct ObjectPriorCost {
  explicit ObjectPriorCost(const Eigen::Matrix<double, 6, 6>& sqrt_information)
      : s_(sqrt_information) {}

  template <typename T>
  bool operator()(const T* co_delta, T* residual) const {
    for (int i = 0; i < 6; ++i) {
      residual[i] = T(0);
      for (int k = 0; k < 6; ++k) residual[i] += T(s_(i, k)) * co_delta[k];
    }
    return true;
  }

 private:
  Eigen::Matrix<double, 6, 6> s_;
};

}  // namespace waymark::mapping::internal
