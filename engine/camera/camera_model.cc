// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/camera/camera_model.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "engine/core/errors.h"

namespace waymark {
namespace {

constexpr int kMaxUndistortIterations = 30;
constexpr double kUndistortTolerance = 1e-13;  // normalized units (~3e-10 px at f = 2500 px)

// First r^2 > 0 at which d/dr [r (1 + k1 r^2 + k2 r^4 + k3 r^6)] = 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3
// (s = r^2) stops being positive: beyond it the radial distortion folds back and cannot be
// inverted. Searched up to r = 3 (72° off-axis), far beyond any lens this product supports.
double MonotonicRadius2(const Distortion& d) {
  constexpr double kSearchLimit = 9.0;
  auto derivative = [&](double s) {
    return 1.0 + s * (3.0 * d.k1 + s * (5.0 * d.k2 + 7.0 * s * d.k3));
  };
  constexpr int kSteps = 9000;
  double previous = 0.0;
  for (int i = 1; i <= kSteps; ++i) {
    const double s = kSearchLimit * i / kSteps;
    if (derivative(s) <= 0.0) {
      // Bisect between previous and s for the root.
      double lo = previous;
      double hi = s;
      for (int k = 0; k < 60; ++k) {
        const double mid = 0.5 * (lo + hi);
        (derivative(mid) > 0.0 ? lo : hi) = mid;
      }
      return lo;
    }
    previous = s;
  }
  return kSearchLimit;
}

void RequireFinitePositive(double value, const char* field) {
  if (!std::isfinite(value) || value <= 0.0) {
    ThrowInvalidArgument(std::string("camera model: ") + field +
                         " must be a positive number, got " + std::to_string(value));
  }
}

void RequireFinite(double value, const char* field) {
  if (!std::isfinite(value)) {
    ThrowInvalidArgument(std::string("camera model: ") + field + " must be finite");
  }
}

}  // namespace

CameraModel::CameraModel(int width, int height, const Intrinsics& intrinsics,
                         const Distortion& distortion)
    : width_(width), height_(height), intrinsics_(intrinsics), distortion_(distortion) {
  if (width <= 0 || height <= 0) {
    ThrowInvalidArgument("camera model: width and height must be positive, got " +
                         std::to_string(width) + "x" + std::to_string(height));
  }
  RequireFinitePositive(intrinsics.fx, "fx");
  RequireFinitePositive(intrinsics.fy, "fy");
  RequireFinite(intrinsics.cx, "cx");
  RequireFinite(intrinsics.cy, "cy");
  RequireFinite(intrinsics.skew, "skew");
  RequireFinite(distortion.k1, "k1");
  RequireFinite(distortion.k2, "k2");
  RequireFinite(distortion.k3, "k3");
  RequireFinite(distortion.p1, "p1");
  RequireFinite(distortion.p2, "p2");
  max_radius2_ = MonotonicRadius2(distortion);
}

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d k;
  k << intrinsics_.fx, intrinsics_.skew, intrinsics_.cx, 0.0, intrinsics_.fy, intrinsics_.cy, 0.0,
      0.0, 1.0;
  return k;
}

std::vector<double> CameraModel::Parameters() const {
  return {intrinsics_.fx, intrinsics_.fy, intrinsics_.cx, intrinsics_.cy, intrinsics_.skew,
          distortion_.k1, distortion_.k2, distortion_.k3, distortion_.p1, distortion_.p2};
}

CameraModel CameraModel::FromParameters(int width, int height, const std::vector<double>& p) {
  Require(p.size() == kParameterCount, "camera model: need " + std::to_string(kParameterCount) +
                                           " parameters, got " + std::to_string(p.size()));
  return CameraModel(width, height, Intrinsics{p[0], p[1], p[2], p[3], p[4]},
                     Distortion{p[5], p[6], p[7], p[8], p[9]});
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& n) const {
  const Distortion& d = distortion_;
  const double x = n.x();
  const double y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  return {x * radial + 2.0 * d.p1 * x * y + d.p2 * (r2 + 2.0 * x * x),
          y * radial + d.p1 * (r2 + 2.0 * y * y) + 2.0 * d.p2 * x * y};
}

UndistortResult CameraModel::Undistort(const Eigen::Vector2d& distorted) const {
  const Distortion& d = distortion_;
  UndistortResult result;
  Eigen::Vector2d n = distorted;  // initial guess: no distortion
  for (int it = 1; it <= kMaxUndistortIterations; ++it) {
    const Eigen::Vector2d error = Distort(n) - distorted;
    result.iterations = it;
    result.residual = error.norm();
    if (result.residual < kUndistortTolerance) break;
    // Newton step with the analytic 2x2 Jacobian of Distort().
    const double x = n.x();
    const double y = n.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
    const double dradial_dr2 = d.k1 + r2 * (2.0 * d.k2 + 3.0 * r2 * d.k3);
    Eigen::Matrix2d j;
    j(0, 0) = radial + 2.0 * x * x * dradial_dr2 + 2.0 * d.p1 * y + 6.0 * d.p2 * x;
    j(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
    j(1, 0) = 2.0 * x * y * dradial_dr2 + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
    j(1, 1) = radial + 2.0 * y * y * dradial_dr2 + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
    const double det = j.determinant();
    if (!(std::abs(det) > 1e-12)) break;  // fold of the distortion: not invertible here
    n -= j.inverse() * error;
    if (!n.allFinite()) break;
  }
  result.normalized = n;
  result.residual = (Distort(n) - distorted).norm();
  result.converged = n.allFinite() && result.residual < 1e-11 && n.squaredNorm() <= max_radius2_;
  return result;
}

Eigen::Vector2d CameraModel::PixelFromNormalized(const Eigen::Vector2d& d) const {
  return {intrinsics_.fx * d.x() + intrinsics_.skew * d.y() + intrinsics_.cx,
          intrinsics_.fy * d.y() + intrinsics_.cy};
}

Eigen::Vector2d CameraModel::NormalizedFromPixel(const Eigen::Vector2d& pixel) const {
  const double y = (pixel.y() - intrinsics_.cy) / intrinsics_.fy;
  const double x = (pixel.x() - intrinsics_.cx - intrinsics_.skew * y) / intrinsics_.fx;
  return {x, y};
}

std::optional<Eigen::Vector2d> CameraModel::UndistortPixel(const Eigen::Vector2d& pixel) const {
  const UndistortResult r = Undistort(NormalizedFromPixel(pixel));
  if (!r.converged) return std::nullopt;
  return r.normalized;
}

std::optional<Eigen::Vector2d> CameraModel::Project(const Eigen::Vector3d& p) const {
  if (!(p.z() > 0.0) || !p.allFinite()) return std::nullopt;
  const Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
  if (n.squaredNorm() > max_radius2_) return std::nullopt;
  return PixelFromNormalized(Distort(n));
}

std::optional<Eigen::Vector3d> CameraModel::Unproject(const Eigen::Vector2d& pixel) const {
  const auto n = UndistortPixel(pixel);
  if (!n) return std::nullopt;
  return Eigen::Vector3d(n->x(), n->y(), 1.0).normalized();
}

Eigen::Matrix<double, 2, 3> CameraModel::ProjectionJacobian(const Eigen::Vector3d& p) const {
  Require(p.z() > 0.0, "projection Jacobian of a point behind the camera");
  const Distortion& d = distortion_;
  const double iz = 1.0 / p.z();
  const double x = p.x() * iz;
  const double y = p.y() * iz;
  // d(normalized)/d(p)
  Eigen::Matrix<double, 2, 3> dn_dp;
  dn_dp << iz, 0.0, -x * iz, 0.0, iz, -y * iz;
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  const double dradial_dr2 = d.k1 + r2 * (2.0 * d.k2 + 3.0 * r2 * d.k3);
  Eigen::Matrix2d dd_dn;
  dd_dn(0, 0) = radial + 2.0 * x * x * dradial_dr2 + 2.0 * d.p1 * y + 6.0 * d.p2 * x;
  dd_dn(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
  dd_dn(1, 0) = dd_dn(0, 1);
  dd_dn(1, 1) = radial + 2.0 * y * y * dradial_dr2 + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
  Eigen::Matrix2d dpix_dd;
  dpix_dd << intrinsics_.fx, intrinsics_.skew, 0.0, intrinsics_.fy;
  return dpix_dd * dd_dn * dn_dp;
}

bool CameraModel::Contains(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() <= width_ - 0.5 &&
         pixel.y() <= height_ - 0.5;
}

}  // namespace waymark
