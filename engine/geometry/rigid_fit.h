// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Least-squares rigid fit of corresponding point sets (Kabsch / Umeyama without scale):
// the Pose target_from_source minimising sum_i w_i |target_i - T * source_i|^2, with the
// reflection case corrected. Used for marker frames from triangulated corners, map building and
// comparing estimates with ground truth.

#include <Eigen/Core>
#include <vector>

#include "engine/geometry/pose.h"

namespace waymark {

struct RigidFit {
  Pose target_from_source;
  std::vector<double> residuals_m;  // |target_i - T * source_i| per point
  double rms_m = 0.0;
  double max_m = 0.0;
};

// Needs >= 3 non-collinear points. Throws std::invalid_argument on size mismatch, too few
// points, non-finite input or a degenerate (collinear) configuration.
RigidFit FitRigid(const std::vector<Eigen::Vector3d>& points_in_source,
                  const std::vector<Eigen::Vector3d>& points_in_target);
RigidFit FitRigidWeighted(const std::vector<Eigen::Vector3d>& points_in_source,
                          const std::vector<Eigen::Vector3d>& points_in_target,
                          const std::vector<double>& weights);

}  // namespace waymark
