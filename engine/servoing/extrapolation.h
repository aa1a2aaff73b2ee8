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
#include <array>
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
  int max_order = 2;            // kRobust / kLearned: highest polynomial order tried
  double outlier_sigmas = 3.0;  // kRobust: a sample beyond this many sigmas is down-weighted
  int min_samples = 3;          // fewer: kNone's answer (the last sample) with a message

  std::vector<std::string> Validate() const;
};

struct ExtrapolationResult {
  bool ok = false;
  std::string message;
  ExtrapolationMethod method = ExtrapolationMethod::kNone;
  Pose base_from_object;  // at offset 0
  int order = 1;          // polynomial order used (the highest over the coordinates)
  std::array<int, 6> orders{1, 1, 1, 1, 1, 1};  // per coordinate [X Y Z rx ry rz]
  // Per coordinate [X Y Z rx ry rz]: translation in the base frame, rotation as the rotation
  // vector of R R_mean^T (base-frame axes, tangent space at the samples' mean rotation).
  Eigen::Matrix<double, 6, 1> residual_rms = Eigen::Matrix<double, 6, 1>::Zero();  // m, rad
  std::vector<int> outliers;  // sample indices down-weighted as outliers
};

// What earlier jobs at a workstation taught, as far as a job can know it without ground truth.
// A job never sees the truth at offset 0 (that is why it extrapolates), but it does see the
// SHAPE of its own curve: the slope and curvature of base_from_object over the offset. At one
// workstation these come from the robot's error field along nearly the same approach path, so
// they repeat from job to job (a redocking moves the path a little: the spread between jobs
// says how much). kLearned uses them as a Gaussian prior on the slope and curvature of a
// quadratic fit (the intercept stays free): with many support points the data dominate; with
// few, the prior keeps the extrapolation's lever from amplifying the noise, so 7 support points
// reach what 15–30 reach alone. Learn() adds one finished job's curve (Welford's running mean
// and variance). Coordinates [X Y Z rx ry rz] as in ExtrapolationResult::residual_rms; slopes
// per metre of offset, curvatures per m². Serialised as JSON for the store.
struct LearnedCorrection {
  int jobs = 0;  // jobs it was learned from
  Eigen::Matrix<double, 6, 1> slope = Eigen::Matrix<double, 6, 1>::Zero();         // mean dy/dx
  Eigen::Matrix<double, 6, 1> slope_m2 = Eigen::Matrix<double, 6, 1>::Zero();      // Welford M2
  Eigen::Matrix<double, 6, 1> curvature = Eigen::Matrix<double, 6, 1>::Zero();     // mean d2y/2dx2
  Eigen::Matrix<double, 6, 1> curvature_m2 = Eigen::Matrix<double, 6, 1>::Zero();  // Welford M2

  // Between-job standard deviation of the slope / curvature (0 with fewer than 2 jobs).
  Eigen::Matrix<double, 6, 1> SlopeSigma() const;
  Eigen::Matrix<double, 6, 1> CurvatureSigma() const;
  std::string ToJson() const;
  static LearnedCorrection FromJson(const std::string& json);  // throws BadInput
};

// `previous` with one more job: the robust quadratic fit of that job's support points (at least
// 4 samples; otherwise `previous` unchanged). Throws BadInput on invalid options.
LearnedCorrection Learn(const LearnedCorrection& previous,
                        const std::vector<ExtrapolationSample>& samples,
                        const ExtrapolationOptions& options = {});

// kLearned without a correction, or one learned from fewer than 2 jobs, falls back to kRobust
// (said in the message; `method` is the one used). Throws BadInput on invalid options.
ExtrapolationResult Extrapolate(const std::vector<ExtrapolationSample>& samples,
                                const ExtrapolationOptions& options = {},
                                const LearnedCorrection* correction = nullptr);

}  // namespace waymark::servoing
