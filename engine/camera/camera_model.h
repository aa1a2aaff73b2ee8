// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// CameraModel: pinhole (fx, fy, cx, cy, skew) with Brown–Conrady distortion (k1, k2, k3, p1, p2),
// the model of OpenCV's calib3d and of the thesis's section 3.2.2 (HALCON's polynomial model).
//
// Frames and units: points in the camera frame (CCS) in metres, z along the optical axis, x to
// the right, y down. Pixel coordinates (u, v) in pixels with the centre of the top-left pixel at
// (0, 0) (OpenCV's convention): the pixel (i, j) covers [i - 0.5, i + 0.5] x [j - 0.5, j + 0.5].
// "Normalized" coordinates are (x/z, y/z) before distortion ("undistorted") or after it
// ("distorted"):
//   r^2 = x^2 + y^2
//   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
//   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y
//   u = fx x_d + skew y_d + cx,   v = fy y_d + cy
// Detection works on raw (distorted) images; only feature coordinates are undistorted.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace waymark {

struct Intrinsics {
  double fx = 0.0;    // focal length in pixels along u
  double fy = 0.0;    // focal length in pixels along v
  double cx = 0.0;    // principal point, pixels
  double cy = 0.0;    // principal point, pixels
  double skew = 0.0;  // pixels; 0 for all modern sensors
};

struct Distortion {
  double k1 = 0.0;  // radial, dimensionless (normalized coordinates)
  double k2 = 0.0;
  double k3 = 0.0;
  double p1 = 0.0;  // tangential
  double p2 = 0.0;
};

// Result of inverting the distortion: the point, and whether the iteration converged to the
// requested accuracy inside the region where the distortion polynomial is invertible.
struct UndistortResult {
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();  // undistorted normalized coordinates
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;  // |distort(result) - input| in normalized units
};

class CameraModel {
 public:
  // Number of parameters in the flat array used by the templated functions below:
  // [fx, fy, cx, cy, skew, k1, k2, k3, p1, p2].
  static constexpr int kParameterCount = 10;

  CameraModel() = default;
  // Throws std::invalid_argument naming the field when width/height or focal lengths are not
  // positive or a value is not finite.
  CameraModel(int width, int height, const Intrinsics& intrinsics,
              const Distortion& distortion = {});

  int width() const { return width_; }
  int height() const { return height_; }
  const Intrinsics& intrinsics() const { return intrinsics_; }
  const Distortion& distortion() const { return distortion_; }
  Eigen::Matrix3d K() const;               // [[fx, skew, cx], [0, fy, cy], [0, 0, 1]]
  std::vector<double> Parameters() const;  // kParameterCount values in the order above
  static CameraModel FromParameters(int width, int height, const std::vector<double>& p);

  // Distorted pixel of a point in the camera frame; nullopt when z <= 0 or the point lies outside
  // the region where the distortion model is monotonic (it would fold back into the image).
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& p_in_camera) const;
  // Unit-length viewing ray (camera frame) through a distorted pixel; nullopt when the
  // undistortion does not converge.
  std::optional<Eigen::Vector3d> Unproject(const Eigen::Vector2d& pixel) const;

  Eigen::Vector2d Distort(const Eigen::Vector2d& undistorted_normalized) const;
  UndistortResult Undistort(const Eigen::Vector2d& distorted_normalized) const;
  Eigen::Vector2d PixelFromNormalized(const Eigen::Vector2d& distorted_normalized) const;
  Eigen::Vector2d NormalizedFromPixel(const Eigen::Vector2d& pixel) const;
  // Undistorted normalized coordinates of a raw pixel; nullopt when not invertible there.
  std::optional<Eigen::Vector2d> UndistortPixel(const Eigen::Vector2d& pixel) const;

  // Jacobian of the pixel w.r.t. the camera-frame point (2x3), at a point in front.
  Eigen::Matrix<double, 2, 3> ProjectionJacobian(const Eigen::Vector3d& p_in_camera) const;

  // Whether a pixel lies in the image (including the half-pixel border).
  bool Contains(const Eigen::Vector2d& pixel) const;

  // Templated projection for Ceres autodiff: params has kParameterCount entries, p is the point in
  // the camera frame (3), pixel receives (u, v). Returns false when p is behind the camera.
  template <typename T>
  static bool ProjectWithParameters(const T* params, const T* p, T* pixel);

 private:
  int width_ = 0;
  int height_ = 0;
  Intrinsics intrinsics_;
  Distortion distortion_;
  double max_radius2_ = 0.0;  // r^2 up to which the radial polynomial is monotonic
};

template <typename T>
bool CameraModel::ProjectWithParameters(const T* params, const T* p, T* pixel) {
  if (!(p[2] > T(0))) return false;
  const T x = p[0] / p[2];
  const T y = p[1] / p[2];
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (params[5] + r2 * (params[6] + r2 * params[7]));
  const T xd = x * radial + T(2) * params[8] * x * y + params[9] * (r2 + T(2) * x * x);
  const T yd = y * radial + params[8] * (r2 + T(2) * y * y) + T(2) * params[9] * x * y;
  pixel[0] = params[0] * xd + params[4] * yd + params[2];
  pixel[1] = params[1] * yd + params[3];
  return true;
}

}  // namespace waymark
