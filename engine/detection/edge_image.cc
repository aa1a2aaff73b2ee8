// SPDX-License-Identifier: GPL-3.0-or-later
// Subpixel image edges for SBM and its refinement (thesis 4.3.1: the image edge points the
// projected model edges are fitted to). Sobel gradients of the (optionally Gaussian-smoothed)
// image; a pixel is an edge pixel when its gradient magnitude is a maximum across the edge
// (Devernay's non-maximum suppression along the dominant gradient axis), and the peak of the
// magnitude profile is interpolated with a parabola through the logarithm of the three
// magnitudes (exact for a Gaussian profile, which a blurred step edge nearly is). The subpixel
// point found along the axis lies on the edge line itself, so no projection onto the gradient is
// needed.
#include "engine/detection/edge_image.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/core/errors.h"
#include "engine/core/validation.h"

namespace waymark::detection {

std::vector<std::string> EdgeOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(std::isfinite(min_amplitude) && min_amplitude > 0.0, "min_amplitude", min_amplitude,
        "must be > 0");
  check(
      std::isfinite(smoothing_sigma_px) && smoothing_sigma_px >= 0.0 && smoothing_sigma_px <= 10.0,
      "smoothing_sigma_px", smoothing_sigma_px, "must be in [0, 10]");
  return problems;
}

namespace {

// Offset of the peak of the parabola through (-1, a), (0, b), (1, c), in [-0.5, 0.5].
double PeakOffset(double a, double b, double c) {
  // Logarithms: a Gaussian magnitude profile becomes an exact parabola.
  const double la = std::log(std::max(a, 1e-6));
  const double lb = std::log(std::max(b, 1e-6));
  const double lc = std::log(std::max(c, 1e-6));
  const double denominator = la - 2.0 * lb + lc;
  if (!(denominator < 0.0)) return 0.0;
  return std::clamp(0.5 * (la - lc) / denominator, -0.5, 0.5);
}

}  // namespace

EdgeImage::EdgeImage(const Image8& image, const EdgeOptions& options)
    : width_(image.width), height_(image.height) {
  ThrowIfProblems("edge options", options.Validate());
  Require(width_ >= 0 && height_ >= 0 &&
              image.pixels.size() == static_cast<std::size_t>(width_) * height_,
          "EdgeImage: image pixels do not match width x height");
  const std::size_t count = static_cast<std::size_t>(width_) * height_;
  gx_.assign(count, 0.0f);
  gy_.assign(count, 0.0f);
  point_index_.assign(count, -1);
  if (width_ < 3 || height_ < 3) return;

  const cv::Mat src(height_, width_, CV_8U, const_cast<std::uint8_t*>(image.pixels.data()));
  cv::Mat smooth;
  src.convertTo(smooth, CV_32F);
  if (options.smoothing_sigma_px > 0.0) {
    cv::GaussianBlur(smooth, smooth, cv::Size(0, 0), options.smoothing_sigma_px,
                     options.smoothing_sigma_px, cv::BORDER_REPLICATE);
  }
  cv::Mat gx(height_, width_, CV_32F, gx_.data());
  cv::Mat gy(height_, width_, CV_32F, gy_.data());
  // Sobel / 8: grey levels per pixel for a ramp.
  cv::Sobel(smooth, gx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  cv::Sobel(smooth, gy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  cv::Mat magnitude;
  cv::magnitude(gx, gy, magnitude);

  const float threshold = static_cast<float>(options.min_amplitude);
  for (int y = 1; y < height_ - 1; ++y) {
    const float* m0 = magnitude.ptr<float>(y);
    const float* mu = magnitude.ptr<float>(y - 1);
    const float* md = magnitude.ptr<float>(y + 1);
    const float* rx = gx.ptr<float>(y);
    const float* ry = gy.ptr<float>(y);
    for (int x = 1; x < width_ - 1; ++x) {
      const float m = m0[x];
      if (m < threshold) continue;
      const float ax = std::abs(rx[x]);
      const float ay = std::abs(ry[x]);
      Eigen::Vector2d pixel(x, y);
      if (ax >= ay) {  // edge more vertical: the maximum is along x
        const float l = m0[x - 1];
        const float r = m0[x + 1];
        if (!(m > l && m >= r)) continue;
        pixel.x() += PeakOffset(l, m, r);
      } else {
        const float u = mu[x];
        const float d = md[x];
        if (!(m > u && m >= d)) continue;
        pixel.y() += PeakOffset(u, m, d);
      }
      EdgePoint point;
      point.pixel = pixel;
      point.direction = Eigen::Vector2d(rx[x], ry[x]) / m;
      point.amplitude = m;
      point_index_[static_cast<std::size_t>(y) * width_ + x] = static_cast<int>(points_.size());
      points_.push_back(point);
    }
  }
}

Eigen::Vector2d EdgeImage::Gradient(int x, int y) const {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return Eigen::Vector2d::Zero();
  const std::size_t i = static_cast<std::size_t>(y) * width_ + x;
  return {gx_[i], gy_[i]};
}

std::optional<EdgePoint> EdgeImage::SearchAlong(const Eigen::Vector2d& from,
                                                const Eigen::Vector2d& normal,
                                                double max_distance_px,
                                                double max_angle_rad) const {
  if (points_.empty() || !(max_distance_px >= 0.0)) return std::nullopt;
  const double n_norm = normal.norm();
  if (!(n_norm > 0.0)) return std::nullopt;
  const Eigen::Vector2d n = normal / n_norm;
  const double min_cos = std::cos(std::clamp(max_angle_rad, 0.0, M_PI / 2.0));
  // An edge point counts for the search line when it lies within this distance of the line (its
  // pixel may be a neighbour of the pixels the line crosses).
  constexpr double kLateralPx = 1.0;
  const EdgePoint* best = nullptr;
  double best_distance = max_distance_px;
  int last_x = -1, last_y = -1;
  const double step = 0.5;
  const int steps = static_cast<int>(std::ceil(max_distance_px / step));
  for (int k = -steps; k <= steps; ++k) {
    const Eigen::Vector2d p = from + (k * step) * n;
    const int cx = static_cast<int>(std::lround(p.x()));
    const int cy = static_cast<int>(std::lround(p.y()));
    if (cx == last_x && cy == last_y) continue;
    last_x = cx;
    last_y = cy;
    for (int dy = -1; dy <= 1; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= height_) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = cx + dx;
        if (x < 0 || x >= width_) continue;
        const int index = point_index_[static_cast<std::size_t>(y) * width_ + x];
        if (index < 0) continue;
        const EdgePoint& q = points_[index];
        const Eigen::Vector2d d = q.pixel - from;
        const double along = d.dot(n);
        const double lateral = std::abs(d.x() * n.y() - d.y() * n.x());
        if (lateral > kLateralPx || std::abs(along) > best_distance) continue;
        if (std::abs(q.direction.dot(n)) < min_cos) continue;  // polarity-free angle check
        if (best != nullptr && std::abs(along) == best_distance) continue;
        best = &q;
        best_distance = std::abs(along);
      }
    }
  }
  if (best == nullptr) return std::nullopt;
  return *best;
}

}  // namespace waymark::detection
