// SPDX-License-Identifier: GPL-3.0-or-later
// Subpixel image edges for SBM and its refinement (thesis 4.3.1: the image edge points the
// projected model edges are fitted to). Sobel gradients of the (optionally Gaussian-smoothed)
// image; a pixel is an edge pixel when its gradient magnitude is a maximum across the edge
// (Devernay's non-maximum suppression along the dominant gradient axis), and the peak of the
// magnitude profile is interpolated with a parabola through the three magnitudes. The subpixel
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

// Offset of the peak of the parabola through (-1, a), (0, b), (1, c), in [-0.5, 0.5]. A parabola
// through the magnitudes themselves beats one through their logarithms (a Gaussian fit) here:
// the profile of an area-sampled step after Gaussian smoothing and Sobel's central difference is
// flatter-topped than a Gaussian (measured worst bias on straight edges 0.017 px vs 0.045 px).
double PeakOffset(double a, double b, double c) {
  const double denominator = a - 2.0 * b + c;
  if (!(denominator < 0.0)) return 0.0;
  return std::clamp(0.5 * (a - c) / denominator, -0.5, 0.5);
}

}  // namespace

EdgeImage::EdgeImage(const Image8& image, const EdgeOptions& options)
    : EdgeImage(image, PixelRegion{0, 0, image.width, image.height}, options) {}

EdgeImage::EdgeImage(const Image8& image, const PixelRegion& region, const EdgeOptions& options)
    : width_(image.width), height_(image.height) {
  ThrowIfProblems("edge options", options.Validate());
  Require(width_ >= 0 && height_ >= 0 &&
              image.pixels.size() == static_cast<std::size_t>(width_) * height_,
          "EdgeImage: image pixels do not match width x height");
  const int x0 = std::clamp(region.x, 0, width_);
  const int y0 = std::clamp(region.y, 0, height_);
  const int x1 = std::clamp(region.x + std::max(region.width, 0), x0, width_);
  const int y1 = std::clamp(region.y + std::max(region.height, 0), y0, height_);
  region_ = PixelRegion{x0, y0, x1 - x0, y1 - y0};
  const std::size_t count = static_cast<std::size_t>(region_.width) * region_.height;
  row_begin_.assign(static_cast<std::size_t>(region_.height) + 1, 0);
  if (region_.width < 1 || region_.height < 1 || width_ < 3 || height_ < 3) {
    gx_.assign(count, 0.0f);
    gy_.assign(count, 0.0f);
    return;
  }

  // Filter a padded window so that the region's gradients equal those of the whole image.
  const int border = static_cast<int>(std::ceil(3.0 * options.smoothing_sigma_px)) + 2;
  const int px0 = std::max(0, x0 - border);
  const int py0 = std::max(0, y0 - border);
  const int px1 = std::min(width_, x1 + border);
  const int py1 = std::min(height_, y1 + border);
  const cv::Mat whole(height_, width_, CV_8U, const_cast<std::uint8_t*>(image.pixels.data()));
  cv::Mat smooth;
  whole(cv::Rect(px0, py0, px1 - px0, py1 - py0)).convertTo(smooth, CV_32F);
  if (options.smoothing_sigma_px > 0.0) {
    cv::GaussianBlur(smooth, smooth, cv::Size(0, 0), options.smoothing_sigma_px,
                     options.smoothing_sigma_px, cv::BORDER_REPLICATE);
  }
  // Sobel / 8: grey levels per pixel for a ramp. When the window is the region (the whole
  // image), the gradients are written straight into the stored arrays.
  gx_.resize(count);
  gy_.resize(count);
  const bool direct = px0 == x0 && py0 == y0 && px1 == x1 && py1 == y1;
  cv::Mat gx, gy;
  if (direct) {
    gx = cv::Mat(region_.height, region_.width, CV_32F, gx_.data());
    gy = cv::Mat(region_.height, region_.width, CV_32F, gy_.data());
  }
  cv::Sobel(smooth, gx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  cv::Sobel(smooth, gy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  if (!direct) {
    const cv::Rect inner(x0 - px0, y0 - py0, region_.width, region_.height);
    gx(inner).copyTo(cv::Mat(region_.height, region_.width, CV_32F, gx_.data()));
    gy(inner).copyTo(cv::Mat(region_.height, region_.width, CV_32F, gy_.data()));
  }
  smooth.release();

  // Magnitudes of three window rows at a time (a full magnitude image would be another
  // 20 MB to fault in at 2560 x 2048).
  const int ww = px1 - px0;
  std::vector<float> rows(3 * static_cast<std::size_t>(ww));
  const auto magnitude_row = [&](int wy) {
    float* out = rows.data() + static_cast<std::size_t>(wy % 3) * ww;
    const float* rx = gx.ptr<float>(wy);
    const float* ry = gy.ptr<float>(wy);
    for (int i = 0; i < ww; ++i) out[i] = std::sqrt(rx[i] * rx[i] + ry[i] * ry[i]);
    return out;
  };
  const float threshold = static_cast<float>(options.min_amplitude);
  // The image's outermost pixels have no neighbour on one side: never edge points.
  const int ya = std::max(y0, 1);
  const int yb = std::min(y1, height_ - 1);
  if (ya < yb) {
    magnitude_row(ya - 1 - py0);
    magnitude_row(ya - py0);
  }
  for (int y = y0; y < y1; ++y) {
    row_begin_[y - y0] = static_cast<int>(points_.size());
    if (y < ya || y >= yb) continue;
    const int wy = y - py0;  // row in the padded window
    const float* md = magnitude_row(wy + 1);
    const float* m0 = rows.data() + static_cast<std::size_t>(wy % 3) * ww;
    const float* mu = rows.data() + static_cast<std::size_t>((wy + 2) % 3) * ww;
    const float* rx = gx.ptr<float>(wy);
    const float* ry = gy.ptr<float>(wy);
    for (int x = std::max(x0, 1); x < std::min(x1, width_ - 1); ++x) {
      const int wx = x - px0;
      const float m = m0[wx];
      if (m < threshold) continue;
      const float ax = std::abs(rx[wx]);
      const float ay = std::abs(ry[wx]);
      Eigen::Vector2d pixel(x, y);
      if (ax >= ay) {  // edge more vertical: the maximum is along x
        const float l = m0[wx - 1];
        const float r = m0[wx + 1];
        if (!(m > l && m >= r)) continue;
        pixel.x() += PeakOffset(l, m, r);
      } else {
        const float u = mu[wx];
        const float d = md[wx];
        if (!(m > u && m >= d)) continue;
        pixel.y() += PeakOffset(u, m, d);
      }
      EdgePoint point;
      point.pixel = pixel;
      point.direction = Eigen::Vector2d(rx[wx], ry[wx]) / m;
      point.amplitude = m;
      points_.push_back(point);
      point_x_.push_back(x);
    }
  }
  row_begin_[region_.height] = static_cast<int>(points_.size());
}

Eigen::Vector2d EdgeImage::Gradient(int x, int y) const {
  const int lx = x - region_.x;
  const int ly = y - region_.y;
  if (lx < 0 || ly < 0 || lx >= region_.width || ly >= region_.height) {
    return Eigen::Vector2d::Zero();
  }
  const std::size_t i = static_cast<std::size_t>(ly) * region_.width + lx;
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
      const int y = cy + dy - region_.y;
      if (y < 0 || y >= region_.height) continue;
      // The row's points are in increasing x: find those at cx - 1 .. cx + 1.
      const auto first = point_x_.begin() + row_begin_[y];
      const auto last = point_x_.begin() + row_begin_[y + 1];
      for (auto it = std::lower_bound(first, last, cx - 1); it != last && *it <= cx + 1; ++it) {
        const EdgePoint& q = points_[static_cast<std::size_t>(it - point_x_.begin())];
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
