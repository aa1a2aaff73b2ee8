// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/camera/stereo_rig.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/core/errors.h"

namespace waymark {
namespace {

constexpr int kMaxGaussNewtonIterations = 20;
constexpr double kMinRayAngleRad = 1e-6;

Eigen::Matrix3d RectifiedK(const Eigen::Matrix<double, 3, 4>& p) { return p.leftCols<3>(); }

}  // namespace

StereoRig::StereoRig(CameraModel left, CameraModel right, Pose right_from_left)
    : left_(std::move(left)), right_(std::move(right)), right_from_left_(right_from_left) {
  const Frame target = right_from_left.target();
  const Frame source = right_from_left.source();
  Require((!target.IsSpecified() || target == Frame::RightCamera()) &&
              (!source.IsSpecified() || source == Frame::Camera()),
          "stereo rig: the extrinsic pose must be right_camera_from_camera, got " +
              right_from_left.ToString());
  Require(right_from_left.translation().norm() > 1e-6,
          "stereo rig: baseline is zero; the cameras must be apart");
  right_from_left_ = right_from_left.WithFrames(Frame::RightCamera(), Frame::Camera());
  rectification_ = BuildRectification();
}

double StereoRig::BaselineM() const { return right_from_left_.translation().norm(); }

Rectification StereoRig::BuildRectification() const {
  const Eigen::Matrix3d r = right_from_left_.rotation();
  const Eigen::Vector3d t = right_from_left_.translation();
  // The right camera's centre in the left frame; the rectified x axis points to it.
  const Eigen::Vector3d right_centre = -r.transpose() * t;
  const Eigen::Vector3d e1 = right_centre.normalized();
  // Mean optical axis of both cameras (in the left frame), made orthogonal to the baseline.
  const Eigen::Vector3d mean_z = (Eigen::Vector3d::UnitZ() + r.transpose().col(2)).normalized();
  const Eigen::Vector3d e2 = mean_z.cross(e1).normalized();
  const Eigen::Vector3d e3 = e1.cross(e2);

  Rectification rect;
  rect.rect_from_left.row(0) = e1.transpose();
  rect.rect_from_left.row(1) = e2.transpose();
  rect.rect_from_left.row(2) = e3.transpose();
  rect.rect_from_right = rect.rect_from_left * r.transpose();
  rect.baseline_m = right_centre.norm();
  rect.width = left_.width();
  rect.height = left_.height();

  // One focal length for both (the smaller one keeps the field of view), principal point chosen
  // so that the centres of both raw images land on average at the rectified image centre.
  const double f = std::min({left_.intrinsics().fx, left_.intrinsics().fy, right_.intrinsics().fx,
                             right_.intrinsics().fy});
  Eigen::Vector2d centre_sum = Eigen::Vector2d::Zero();
  int used = 0;
  for (const bool is_left : {true, false}) {
    const CameraModel& cam = is_left ? left_ : right_;
    const Eigen::Matrix3d& rot = is_left ? rect.rect_from_left : rect.rect_from_right;
    const auto ray = cam.Unproject({0.5 * (cam.width() - 1), 0.5 * (cam.height() - 1)});
    if (!ray) continue;
    const Eigen::Vector3d in_rect = rot * *ray;
    if (in_rect.z() <= 0.0) continue;
    centre_sum += f * in_rect.head<2>() / in_rect.z();
    ++used;
  }
  const Eigen::Vector2d mean_offset =
      used > 0 ? Eigen::Vector2d(centre_sum / used) : Eigen::Vector2d::Zero();
  const double cx = 0.5 * (rect.width - 1) - mean_offset.x();
  const double cy = 0.5 * (rect.height - 1) - mean_offset.y();
  Eigen::Matrix3d k;
  k << f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0;
  rect.projection_left.leftCols<3>() = k;
  rect.projection_left.col(3).setZero();
  rect.projection_right.leftCols<3>() = k;
  rect.projection_right.col(3) = k * Eigen::Vector3d(-rect.baseline_m, 0.0, 0.0);
  return rect;
}

RectificationMap StereoRig::ComputeRectificationMap(const Rectification& rect,
                                                    bool for_left) const {
  const CameraModel& cam = for_left ? left_ : right_;
  const Eigen::Matrix3d raw_from_rect =
      (for_left ? rect.rect_from_left : rect.rect_from_right).transpose();
  const Eigen::Matrix3d k_inv =
      RectifiedK(for_left ? rect.projection_left : rect.projection_right).inverse();
  RectificationMap map;
  map.width = rect.width;
  map.height = rect.height;
  const std::size_t n = static_cast<std::size_t>(rect.width) * rect.height;
  map.map_x.assign(n, std::numeric_limits<float>::quiet_NaN());
  map.map_y.assign(n, std::numeric_limits<float>::quiet_NaN());
  for (int v = 0; v < rect.height; ++v) {
    for (int u = 0; u < rect.width; ++u) {
      const Eigen::Vector3d ray = raw_from_rect * (k_inv * Eigen::Vector3d(u, v, 1.0));
      const auto pixel = cam.Project(ray);
      if (!pixel) continue;
      const std::size_t i = static_cast<std::size_t>(v) * rect.width + u;
      map.map_x[i] = static_cast<float>(pixel->x());
      map.map_y[i] = static_cast<float>(pixel->y());
    }
  }
  return map;
}

double StereoRig::EpipolarDistancePx(const Eigen::Vector2d& left_pixel,
                                     const Eigen::Vector2d& right_pixel) const {
  const Rectification& rect = rectification_;
  const auto nl = left_.UndistortPixel(left_pixel);
  const auto nr = right_.UndistortPixel(right_pixel);
  Require(nl.has_value() && nr.has_value(),
          "epipolar distance: a pixel lies outside the invertible region of its lens model");
  const Eigen::Vector3d l = rect.rect_from_left * Eigen::Vector3d(nl->x(), nl->y(), 1.0);
  const Eigen::Vector3d r = rect.rect_from_right * Eigen::Vector3d(nr->x(), nr->y(), 1.0);
  const double f = rect.projection_left(1, 1);
  return std::abs(f * (l.y() / l.z() - r.y() / r.z()));
}

std::optional<Triangulation> StereoRig::Triangulate(const Eigen::Vector2d& left_pixel,
                                                    const Eigen::Vector2d& right_pixel) const {
  const auto nl = left_.UndistortPixel(left_pixel);
  const auto nr = right_.UndistortPixel(right_pixel);
  if (!nl || !nr) return std::nullopt;
  const Eigen::Matrix3d r = right_from_left_.rotation();
  const Eigen::Vector3d t = right_from_left_.translation();

  // Nearly parallel rays: depth is undetermined.
  const Eigen::Vector3d ray_l = Eigen::Vector3d(nl->x(), nl->y(), 1.0).normalized();
  const Eigen::Vector3d ray_r_in_l =
      (r.transpose() * Eigen::Vector3d(nr->x(), nr->y(), 1.0)).normalized();
  if (std::acos(std::clamp(ray_l.dot(ray_r_in_l), -1.0, 1.0)) < kMinRayAngleRad) {
    return std::nullopt;
  }

  // Linear initialisation (DLT on normalized coordinates): P_l = [I | 0], P_r = [R | t].
  Eigen::Matrix<double, 3, 4> p_l;
  p_l << Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 4> p_r;
  p_r << r, t;
  Eigen::Matrix4d a;
  a.row(0) = nl->x() * p_l.row(2) - p_l.row(0);
  a.row(1) = nl->y() * p_l.row(2) - p_l.row(1);
  a.row(2) = nr->x() * p_r.row(2) - p_r.row(0);
  a.row(3) = nr->y() * p_r.row(2) - p_r.row(1);
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (std::abs(h[3]) < 1e-300) return std::nullopt;
  Eigen::Vector3d p = h.head<3>() / h[3];
  if (p.z() <= 0.0 || (r * p + t).z() <= 0.0) return std::nullopt;

  // Gauss–Newton on the reprojection error in both raw images (pixels).
  Triangulation result;
  auto residuals = [&](const Eigen::Vector3d& point, Eigen::Vector4d& res) {
    const auto pl = left_.Project(point);
    const auto pr = right_.Project(r * point + t);
    if (!pl || !pr) return false;
    res.head<2>() = left_pixel - *pl;
    res.tail<2>() = right_pixel - *pr;
    return true;
  };
  Eigen::Vector4d res;
  if (!residuals(p, res)) return std::nullopt;
  for (int it = 1; it <= kMaxGaussNewtonIterations; ++it) {
    result.iterations = it;
    Eigen::Matrix<double, 4, 3> j;
    j.topRows<2>() = left_.ProjectionJacobian(p);
    j.bottomRows<2>() = right_.ProjectionJacobian(r * p + t) * r;
    const Eigen::Vector3d step = (j.transpose() * j).ldlt().solve(j.transpose() * res);
    Eigen::Vector3d candidate = p + step;
    Eigen::Vector4d candidate_res;
    if (!step.allFinite() || !residuals(candidate, candidate_res)) break;
    if (candidate_res.squaredNorm() > res.squaredNorm()) {
      result.converged = true;  // at the minimum within rounding
      break;
    }
    p = candidate;
    res = candidate_res;
    if (step.norm() < 1e-13) {
      result.converged = true;
      break;
    }
  }
  result.p_in_left = p;
  result.residual_left = res.head<2>();
  result.residual_right = res.tail<2>();
  result.rms_px = std::sqrt(res.squaredNorm() / 4.0);
  return result;
}

double StereoRig::DepthResolutionM(double z_m, double disparity_uncertainty_px) const {
  Require(z_m > 0.0, "depth resolution: depth must be positive");
  Require(disparity_uncertainty_px >= 0.0, "depth resolution: uncertainty must not be negative");
  // Eq. 42: dz ≈ z^2 / (B f) * dd, with f and dd in pixels.
  return z_m * z_m / (BaselineM() * left_.intrinsics().fx) * disparity_uncertainty_px;
}

}  // namespace waymark
