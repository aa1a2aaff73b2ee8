// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/statistics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <random>

namespace waymark {
namespace {

TEST(Describe, MeanStdDevRange) {
  const SampleStats s = Describe({2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0});
  EXPECT_EQ(s.count, 8);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_NEAR(s.std_dev, std::sqrt(32.0 / 7.0), 1e-15);  // Eq. 48 with n - 1
  EXPECT_DOUBLE_EQ(s.range, 7.0);
  EXPECT_DOUBLE_EQ(Describe({3.0}).std_dev, 0.0);
  EXPECT_THROW(Describe({}), std::invalid_argument);
  EXPECT_THROW(Describe({1.0, NAN}), std::invalid_argument);
}

TEST(Capability, CmAndCmkByHand) {
  // T = 0.6, sigma = 0.05: Cm = 0.6 / 0.3 = 2.
  EXPECT_DOUBLE_EQ(MachineCapability(0.6, 0.05), 2.0);
  // LSL -0.3, USL 0.3, mean 0.1: Cmk = min(0.2, 0.4) / 0.15 = 4/3.
  EXPECT_NEAR(MachineCapabilityK(-0.3, 0.3, 0.1, 0.05), 4.0 / 3.0, 1e-15);
  // Centred process: Cmk == Cm.
  EXPECT_NEAR(MachineCapabilityK(-0.3, 0.3, 0.0, 0.05), MachineCapability(0.6, 0.05), 1e-15);
  // Mean outside the limits: negative Cmk.
  EXPECT_LT(MachineCapabilityK(-0.3, 0.3, 0.4, 0.05), 0.0);
  EXPECT_THROW(MachineCapability(0.6, 0.0), std::invalid_argument);
  EXPECT_THROW(MachineCapabilityK(0.3, -0.3, 0.0, 0.1), std::invalid_argument);
}

TEST(Capability, TolIsTheBandThatJustMeetsRequiredCm) {
  const double sigma = 0.031;
  const double tol = ThesisTol(sigma);
  EXPECT_NEAR(MachineCapability(2.0 * tol, sigma), kRequiredCapability, 1e-12);
  EXPECT_NEAR(tol, 5.01 * sigma, 1e-12);
}

// Quantiles of range / sigma for n normal samples, by seeded simulation.
std::pair<double, double> RangeOverSigmaInterval(int n, double tail) {
  std::mt19937_64 rng(1234 + n);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> ranges;
  const int kTrials = 20000;
  ranges.reserve(kTrials);
  std::vector<double> sample(n);
  for (int t = 0; t < kTrials; ++t) {
    for (double& v : sample) v = normal(rng);
    const auto [lo, hi] = std::minmax_element(sample.begin(), sample.end());
    ranges.push_back(*hi - *lo);
  }
  std::sort(ranges.begin(), ranges.end());
  return {ranges[static_cast<int>(tail * kTrials)],
          ranges[static_cast<int>((1.0 - tail) * kTrials) - 1]};
}

struct ThesisRow {
  const char* where;
  double range;
  double tol;
};

// Rows with n = 70 measurements (Tables 10 and 17, Figure 99), tol printed as ±tol.
constexpr ThesisRow kRows70[] = {
    {"Table 10 X", 0.004, 0.005},  {"Table 10 Y", 0.004, 0.004}, {"Table 17 X", 0.04, 0.04},
    {"Table 17 Y", 0.06, 0.06},    {"Table 17 Z", 0.37, 0.36},   {"Table 17 alpha", 0.34, 0.32},
    {"Table 17 beta", 0.31, 0.30}, {"Figure 99 Z", 2.4, 2.3},    {"Figure 99 alpha", 1.7, 1.8},
    {"Figure 99 beta", 1.4, 1.5},
};

TEST(Capability, ThesisTablesAreConsistentWithTolOf5Sigma) {
  // If tol = 5.01 sigma, the sigma implied by each row makes its printed range a typical range
  // of 70 normal samples. Rounding of the printed values (two digits) widens the band a little.
  const auto [low, high] = RangeOverSigmaInterval(70, 0.005);
  for (const ThesisRow& row : kRows70) {
    const double implied_sigma = row.tol / kTolSigmaFactor;
    const double ratio = row.range / implied_sigma;
    EXPECT_GT(ratio, 0.85 * low) << row.where;
    EXPECT_LT(ratio, 1.15 * high) << row.where;
  }
}

TEST(Capability, OtherReadingsOfTolContradictTheTables) {
  // tol = 3 sigma (a plain 3-sigma band) would make every printed range ~3 sigma: too small
  // for 70 samples. This test is what makes the derivation falsifiable.
  const auto [low, high] = RangeOverSigmaInterval(70, 0.005);
  int contradicted = 0;
  for (const ThesisRow& row : kRows70) {
    const double ratio = row.range / (row.tol / 3.0);
    if (ratio < low || ratio > high) ++contradicted;
  }
  EXPECT_GE(contradicted, 8);
  (void)high;
}

TEST(AbsoluteError, ThesisEquations98To101) {
  // Eq. 98: (|112.5 - 112.528| + 0.06/2 + 0.1/2) / 2 = 0.054 mm.
  EXPECT_NEAR(WorstCaseError(std::abs(112.5 - 112.528), 0.06, 0.1), 0.054, 1e-12);
  // Eq. 99: (0.1 / 2) / 2 = 0.025 mm.
  EXPECT_NEAR(BestCaseError(0.1), 0.025, 1e-15);
  // Eq. 100–101: sqrt(0.054^2 + 0.155^2) ≈ 0.164 (printed ≈ 0.17), sqrt(0.025^2 + 0.155^2) ≈ 0.157.
  EXPECT_NEAR(CombinedTolerance(0.054, 0.155), 0.1641, 1e-4);
  EXPECT_NEAR(CombinedTolerance(0.025, 0.155), 0.1570, 1e-4);
  // Eq. 108 (ARTM-M): (|170 - 169.4| + 0.2/2 + 3.6/2) / 2 ≈ 1.25, printed ≈ 1.3.
  EXPECT_NEAR(WorstCaseError(0.6, 0.2, 3.6), 1.25, 1e-12);
  EXPECT_THROW(WorstCaseError(-1.0, 0.0, 0.0), std::invalid_argument);
}

TEST(PlaneFit, RecoversTiltedPlaneAndDeviations) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  std::normal_distribution<double> noise(0.0, 1e-4);
  const Eigen::Vector3d normal = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  const Eigen::Vector3d e1 = normal.unitOrthogonal();
  const Eigen::Vector3d e2 = normal.cross(e1);
  const Eigen::Vector3d origin(0.0, 0.0, 0.45);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 5000; ++i) {
    points.push_back(origin + u(rng) * e1 + u(rng) * e2 + noise(rng) * normal);
  }
  const PlaneFit fit = FitPlane(points);
  EXPECT_GT(fit.normal.dot(normal), 1.0 - 1e-8);
  EXPECT_NEAR(fit.deviation.std_dev, 1e-4, 5e-6);
  EXPECT_NEAR(fit.deviation.mean, 0.0, 1e-12);
  EXPECT_EQ(fit.signed_distances.size(), points.size());
}

TEST(PlaneFit, BadInput) {
  EXPECT_THROW(FitPlane({{0, 0, 0}, {1, 0, 0}}), std::invalid_argument);
  EXPECT_THROW(FitPlane({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}}), std::invalid_argument);
}

}  // namespace
}  // namespace waymark
