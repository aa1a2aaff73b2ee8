// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Target extrapolation (thesis 4.5.3, Eq. 93–95; issue 15): the object pose in the robot base
// frame, base_from_object, seen at N support points along the approach, drifts because the
// robot's kinematic errors grow along the path; extrapolated to offset 0 it predicts where the
// robot must go once the markers leave the view.
//  * kThesisLinear: per-coordinate least squares line y = k x + d (Eq. 93–95) over X, Y, Z and
//    the orientation, evaluated at x = 0.
//  * kRobust: beyond the thesis: an outlier-resistant fit (iteratively reweighted, Huber/Tukey)
//    weighted by marker count and detection uncertainty, the model order (0, 1, 2) chosen by
//    leave-one-out cross-validation.
//  * kLearned: kRobust plus a per-workstation correction learned from the residuals of earlier
//    jobs (kept in the store), which lets fewer support points reach the same accuracy.
// Orientation is fitted in the tangent space at the samples' SE(3) mean (never Euler angles
// averaged component-wise). Metres and radians.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "engine/geometry/pose.h"

namespace waymark::servoing {

enum class ExtrapolationMethod { kNone, kThesisLinear, kRobust, kLearned };
const char* ToString(ExtrapolationMethod method);  // "none", "thesis-linear", "robust", "learned"

struct ExtrapolationSample {
  double offset_m = 0.0;  // tool offset along its z axis at the support point
  Pose base_from_object;  // Eq. 88 there
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  // right, OCS
  int markers_used = 0;
};

struct ExtrapolationOptions {
  ExtrapolationMethod method = ExtrapolationMethod::kRobust;
  int max_order = 2;               // kRobust / kLearned: highest polynomial order tried
  double outlier_sigmas = 3.0;     // kRobust: a sample beyond this many sigmas is down-weighted
  int min_samples = 3;             // fewer: kNone's answer (the last sample) with a message

  std::vector<std::string> Validate() const;
};

struct ExtrapolationResult {
  bool ok = false;
  std::string message;
  ExtrapolationMethod method = ExtrapolationMethod::kNone;
  Pose base_from_object;  // at offset 0
  int order = 1;          // polynomial order used
  Eigen::Matrix<double, 6, 1> residual_rms = Eigen::Matrix<double, 6, 1>::Zero();  // m, rad
  std::vector<int> outliers;  // sample indices down-weighted as outliers
};

// What earlier jobs at a workstation taught: per coordinate, the mean difference between the
// truth of offset 0 (as far as a job can know it) and the extrapolation, as a function of the
// support-point layout. Serialised as JSON for the store.
struct LearnedCorrection {
  int jobs = 0;  // jobs it was learned from
  Eigen::Matrix<double, 6, 1> offset = Eigen::Matrix<double, 6, 1>::Zero();  // m, rad
  std::string ToJson() const;
  static LearnedCorrection FromJson(const std::string& json);  // throws BadInput
};

ExtrapolationResult Extrapolate(const std::vector<ExtrapolationSample>& samples,
                                const ExtrapolationOptions& options = {},
                                const LearnedCorrection* correction = nullptr);

}  // namespace waymark::servoing
