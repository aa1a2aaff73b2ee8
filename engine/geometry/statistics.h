// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The statistics the thesis's experiments report (sections 3.4, 5.2–5.10): mean and standard
// deviation (Eq. 48), range, machine capability Cm and Cmk (Eq. 49–50), the "tol" figures,
// deviation from a best-fit plane, and worst/best-case absolute errors (Eq. 98–101).
// Functions are unit-agnostic: values come out in the unit they went in.

#include <Eigen/Core>
#include <vector>

namespace waymark {

struct SampleStats {
  int count = 0;
  double mean = 0.0;
  double std_dev = 0.0;  // Eq. 48, with n - 1 in the denominator (0 for a single sample)
  double min = 0.0;
  double max = 0.0;
  double range = 0.0;  // max - min
};

// Throws std::invalid_argument on an empty or non-finite sample.
SampleStats Describe(const std::vector<double>& values);

// Required machine capability (section 3.4): Cm and Cmk >= 1.67.
inline constexpr double kRequiredCapability = 1.67;

// Eq. 49: Cm = T / (6 sigma), T the full tolerance width.
double MachineCapability(double tolerance_width, double std_dev);
// Eq. 50: Cmk = min(USL - mean, mean - LSL) / (3 sigma).
double MachineCapabilityK(double lower_limit, double upper_limit, double mean, double std_dev);

// The thesis's "tol" (tol, tol_rep, tol_Z, ... in Tables 10–36): the half-width of the
// tolerance band that a process with this spread would just meet at the required capability.
//
// Derivation. Section 3.4 and the text around Figure 77 say tol "represents the measurement
// variation about the mean based on the Cm value": the tolerance width T at which Eq. 49 gives
// Cm = 1.67 is T = 6 * 1.67 * sigma, and tol is written as ± T/2, so
//     tol = ± 3 * 1.67 * sigma = ± 5.01 sigma.
// Check against the tables: for n = 70 normal samples the expected range is about 4.9 sigma, so
// tol ≈ range is predicted, and indeed Table 17 lists range/tol = 0.37/0.36, 0.34/0.32,
// 0.04/0.04, Figure 99 2.4/2.3, Table 10 0.004/0.005; Figure 79 (all points of 70 plates,
// n in the thousands, expected range ≈ 7 sigma) gives range 0.203 with tol 0.155.
// statistics_test.cc checks these rows against the sampling distribution of the range.
inline constexpr double kTolSigmaFactor = 3.0 * kRequiredCapability;
double ThesisTol(double std_dev);

// Eq. 98: worst-case absolute error of a distance-based point measurement,
// ((max |nominal - mean|) + mtol/2 + tol/2) / 2, where mtol and tol are full widths
// (the thesis's 0.06 for ±0.03 and 0.1 for ±0.05); the final /2 turns a distance into a point
// tolerance.
double WorstCaseError(double max_abs_mean_deviation, double manufacturer_tol_width,
                      double tol_width);
// Eq. 99: best case, the mean assumed equal to the true value: (tol / 2) / 2.
double BestCaseError(double tol_width);
// Eq. 100–101: sqrt(tol_xy^2 + tol_z^2).
double CombinedTolerance(double tol_xy, double tol_z);

// Least-squares plane through points (total least squares: the normal is the direction of least
// variance), with each point's signed distance from it ("Z deviation from an optimally fitted
// plane", Figures 79, 99).
struct PlaneFit {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit length
  std::vector<double> signed_distances;
  SampleStats deviation;  // statistics of signed_distances
};
// Needs >= 3 non-collinear finite points.
PlaneFit FitPlane(const std::vector<Eigen::Vector3d>& points);

}  // namespace waymark
