// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/detection: image edges for matching and refinement: gradients (Sobel) and subpixel edge
// points (non-maximum suppression along the gradient, parabolic peak fit) of a raw grey image,
// with a lookup of the nearest edge point along a search line.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "engine/camera/frame_pair.h"

namespace waymark::detection {

struct EdgeOptions {
  double min_amplitude = 12.0;      // gradient magnitude (grey levels per px, Sobel / 8) of an edge
  double smoothing_sigma_px = 1.0;  // Gaussian pre-smoothing; 0: none

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

struct EdgePoint {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();       // subpixel position, raw pixels
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();  // unit gradient direction (dark->bright)
  double amplitude = 0.0;                                // gradient magnitude
};

// Gradients and subpixel edge points of an image (or of a region of interest of it).
class EdgeImage {
 public:
  EdgeImage(const Image8& image, const EdgeOptions& options = {});

  int width() const { return width_; }
  int height() const { return height_; }
  // Gradient at integer pixel (x, y) (zero outside the image).
  Eigen::Vector2d Gradient(int x, int y) const;
  // All subpixel edge points.
  const std::vector<EdgePoint>& points() const { return points_; }
  // The edge point nearest to `from` along +-`normal` within max_distance_px whose gradient
  // direction is within max_angle_rad of +-normal (polarity-free); nullopt when none.
  std::optional<EdgePoint> SearchAlong(const Eigen::Vector2d& from, const Eigen::Vector2d& normal,
                                       double max_distance_px, double max_angle_rad) const;

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<float> gx_, gy_;    // row-major gradients
  std::vector<int> point_index_;  // per pixel: index into points_ or -1
  std::vector<EdgePoint> points_;
};

}  // namespace waymark::detection
