// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Averages and spreads of poses (DESIGN.md: SE(3) means, never component-wise Euler means).
// Rotation mean: the principal eigenvector of sum_i w_i q_i q_i^T (Markley et al. 2007), which is
// the chordal L2 mean and is unaffected by the sign ambiguity q ~ -q. Translation mean: the
// weighted arithmetic mean.

#include <vector>

#include "engine/geometry/pose.h"

namespace waymark {

struct PoseMean {
  Pose mean;
  // Root-mean-square distance of the inputs from the mean.
  double rms_translation_m = 0.0;
  double rms_rotation_rad = 0.0;
  // Largest single distance from the mean (outlier indicator for map building).
  double max_translation_m = 0.0;
  double max_rotation_rad = 0.0;
};

// Unweighted mean. Throws std::invalid_argument on an empty set or mixed frames.
PoseMean MeanPose(const std::vector<Pose>& poses);
// Weighted mean; weights must be finite, non-negative and not all zero, one per pose.
PoseMean WeightedMeanPose(const std::vector<Pose>& poses, const std::vector<double>& weights);

// Unweighted quaternion eigenvector mean of rotations (w >= 0 returned).
Eigen::Quaterniond MeanRotation(const std::vector<Eigen::Quaterniond>& rotations,
                                const std::vector<double>& weights);

}  // namespace waymark
