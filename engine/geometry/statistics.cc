// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/statistics.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "engine/core/errors.h"

namespace waymark {

SampleStats Describe(const std::vector<double>& values) {
  Require(!values.empty(), "statistics of an empty sample");
  SampleStats s;
  s.count = static_cast<int>(values.size());
  s.min = values.front();
  s.max = values.front();
  double sum = 0.0;
  for (const double v : values) {
    Require(std::isfinite(v), "statistics: sample contains a non-finite value");
    sum += v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  s.mean = sum / s.count;
  if (s.count > 1) {
    double sum2 = 0.0;
    for (const double v : values) sum2 += (v - s.mean) * (v - s.mean);
    s.std_dev = std::sqrt(sum2 / (s.count - 1));
  }
  s.range = s.max - s.min;
  return s;
}

double MachineCapability(double tolerance_width, double std_dev) {
  Require(tolerance_width > 0.0, "Cm: tolerance width must be positive");
  Require(std_dev > 0.0, "Cm: standard deviation must be positive");
  return tolerance_width / (6.0 * std_dev);
}

double MachineCapabilityK(double lower_limit, double upper_limit, double mean, double std_dev) {
  Require(upper_limit > lower_limit, "Cmk: upper limit must exceed lower limit");
  Require(std_dev > 0.0, "Cmk: standard deviation must be positive");
  return std::min(upper_limit - mean, mean - lower_limit) / (3.0 * std_dev);
}

double ThesisTol(double std_dev) {
  Require(std_dev >= 0.0, "tol: standard deviation must not be negative");
  return kTolSigmaFactor * std_dev;
}

double WorstCaseError(double max_abs_mean_deviation, double manufacturer_tol_width,
                      double tol_width) {
  Require(max_abs_mean_deviation >= 0.0 && manufacturer_tol_width >= 0.0 && tol_width >= 0.0,
          "worst-case error: inputs must not be negative");
  return (max_abs_mean_deviation + manufacturer_tol_width / 2.0 + tol_width / 2.0) / 2.0;
}

double BestCaseError(double tol_width) {
  Require(tol_width >= 0.0, "best-case error: tolerance must not be negative");
  return (tol_width / 2.0) / 2.0;
}

double CombinedTolerance(double tol_xy, double tol_z) { return std::hypot(tol_xy, tol_z); }

PlaneFit FitPlane(const std::vector<Eigen::Vector3d>& points) {
  Require(points.size() >= 3, "plane fit needs at least 3 points");
  PlaneFit fit;
  for (const auto& p : points) {
    Require(p.allFinite(), "plane fit: non-finite point");
    fit.centroid += p;
  }
  fit.centroid /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) scatter += (p - fit.centroid) * (p - fit.centroid).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  const Eigen::Vector3d eigenvalues = solver.eigenvalues();  // ascending
  Require(eigenvalues[1] > 1e-12 * std::max(eigenvalues[2], 1e-300),
          "plane fit: points are collinear or coincident");
  fit.normal = solver.eigenvectors().col(0).normalized();
  // Deterministic orientation: the normal's largest component positive.
  int largest = 0;
  fit.normal.cwiseAbs().maxCoeff(&largest);
  if (fit.normal[largest] < 0.0) fit.normal = -fit.normal;
  fit.signed_distances.reserve(points.size());
  for (const auto& p : points) fit.signed_distances.push_back(fit.normal.dot(p - fit.centroid));
  fit.deviation = Describe(fit.signed_distances);
  return fit;
}

}  // namespace waymark
