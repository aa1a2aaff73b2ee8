// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/line_fit.h"

#include <gtest/gtest.h>

#include <random>

namespace waymark {
namespace {

TEST(LineFit, MatchesClosedForm) {
  // Closed form of Eq. 95: k = (n Σxy − Σx Σy) / (n Σx² − (Σx)²), d = (Σy − k Σx) / n.
  const std::vector<double> x = {50, 40, 30, 20, 10};  // support-point offsets, mm
  const std::vector<double> y = {0.91, 0.74, 0.62, 0.38, 0.22};
  double sx = 0, sy = 0, sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxy += x[i] * y[i];
    sxx += x[i] * x[i];
  }
  const double n = 5.0;
  const double k = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const double d = (sy - k * sx) / n;
  const LineFit fit = FitLine(x, y);
  EXPECT_NEAR(fit.slope, k, 1e-14);
  EXPECT_NEAR(fit.intercept, d, 1e-14);
  EXPECT_NEAR(fit.Evaluate(0.0), d, 1e-14);  // extrapolation to offset 0
  double residual_sum = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_NEAR(fit.residuals[i], y[i] - k * x[i] - d, 1e-14);  // Eq. 94
    residual_sum += fit.residuals[i];
  }
  EXPECT_NEAR(residual_sum, 0.0, 1e-13);
}

TEST(LineFit, ExactLineHasZeroResidual) {
  const LineFit fit = FitLine({1, 2, 3}, {5, 7, 9});
  EXPECT_NEAR(fit.slope, 2.0, 1e-15);
  EXPECT_NEAR(fit.intercept, 3.0, 1e-14);
  EXPECT_LT(fit.rms, 1e-14);
}

TEST(LineFit, SixComponentsExtrapolateIndependently) {
  std::vector<double> offsets;
  std::vector<Vector6d> poses;
  Vector6d slope;
  slope << 0.01, -0.02, 0.003, 0.001, 0.0, -0.002;
  Vector6d target;
  target << 100.0, 50.0, 20.0, 180.0, 0.5, -90.0;
  for (const double h : {80.0, 60.0, 40.0, 20.0}) {
    offsets.push_back(h);
    poses.push_back(target + h * slope);
  }
  const LineFit6 fit = FitLines(offsets, poses);
  EXPECT_LT((fit.Evaluate(0.0) - target).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(LineFit, BadInput) {
  EXPECT_THROW(FitLine({1.0}, {2.0}), std::invalid_argument);
  EXPECT_THROW(FitLine({1.0, 1.0}, {2.0, 3.0}), std::invalid_argument);
  EXPECT_THROW(FitLine({1.0, 2.0}, {2.0}), std::invalid_argument);
  EXPECT_THROW(FitLine({1.0, NAN}, {2.0, 3.0}), std::invalid_argument);
}

}  // namespace
}  // namespace waymark
