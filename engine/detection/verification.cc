// SPDX-License-Identifier: GPL-3.0-or-later
// Verification of search candidates (verification.h): the contour support at full resolution.
#include "engine/detection/verification.h"

#include <cmath>
#include <numbers>

#include "engine/core/validation.h"

namespace waymark::detection {

std::vector<std::string> VerifyOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(candidates >= 1 && candidates <= 50, "candidates", candidates, "must be in [1, 50]");
  check(std::isfinite(support_distance_px) && support_distance_px > 0.0, "support_distance_px",
        support_distance_px, "must be > 0");
  check(std::isfinite(support_angle_deg) && support_angle_deg > 0.0 && support_angle_deg <= 90.0,
        "support_angle_deg", support_angle_deg, "must be in (0, 90]");
  check(std::isfinite(sample_step_px) && sample_step_px >= 0.5, "sample_step_px", sample_step_px,
        "must be >= 0.5");
  check(min_support >= 0.0 && min_support <= 1.0, "min_support", min_support, "must be in [0, 1]");
  check(min_right_support >= 0.0 && min_right_support <= 1.0, "min_right_support",
        min_right_support, "must be in [0, 1]");
  check(std::isfinite(right_position_range_m) && right_position_range_m > 0.0,
        "right_position_range_m", right_position_range_m, "must be > 0");
  check(std::isfinite(right_angle_range_deg) && right_angle_range_deg > 0.0 &&
            right_angle_range_deg <= 180.0,
        "right_angle_range_deg", right_angle_range_deg, "must be in (0, 180]");
  check(std::isfinite(right_min_score) && right_min_score > 0.0 && right_min_score <= 1.0,
        "right_min_score", right_min_score, "must be in (0, 1]");
  check(std::isfinite(max_left_right_px) && max_left_right_px > 0.0, "max_left_right_px",
        max_left_right_px, "must be > 0");
  check(std::isfinite(max_left_right_deg) && max_left_right_deg > 0.0, "max_left_right_deg",
        max_left_right_deg, "must be > 0");
  check(std::isfinite(max_depth_ratio) && max_depth_ratio > 0.0, "max_depth_ratio", max_depth_ratio,
        "must be > 0");
  return problems;
}

ContourSupport MeasureContourSupport(const ContourProjector& projector, const CameraModel& camera,
                                     const EdgeImage& edges, const Pose& camera_from_object,
                                     const VerifyOptions& options) {
  ContourSupport support;
  const double angle = options.support_angle_deg * std::numbers::pi / 180.0;
  for (const ContourSample& s :
       projector.Samples(camera, camera_from_object, options.sample_step_px)) {
    if (s.pixel.x() < 0.0 || s.pixel.y() < 0.0 || s.pixel.x() > camera.width() - 1.0 ||
        s.pixel.y() > camera.height() - 1.0) {
      continue;
    }
    ++support.samples;
    if (edges.SearchAlong(s.pixel, s.normal, options.support_distance_px, angle)) {
      ++support.supported;
    }
  }
  return support;
}

}  // namespace waymark::detection
