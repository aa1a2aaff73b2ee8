// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/line_fit.h"

#include <algorithm>
#include <cmath>

#include "engine/core/errors.h"

namespace waymark {

LineFit FitLine(const std::vector<double>& x, const std::vector<double>& y) {
  Require(x.size() == y.size(), "line fit: x and y differ in length");
  Require(x.size() >= 2, "line fit: need at least 2 points");
  const double n = static_cast<double>(x.size());
  double mean_x = 0.0;
  double mean_y = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    Require(std::isfinite(x[i]) && std::isfinite(y[i]), "line fit: non-finite value");
    mean_x += x[i];
    mean_y += y[i];
  }
  mean_x /= n;
  mean_y /= n;
  // Minimising Eq. 95 in centred coordinates avoids cancellation for large offsets.
  double sxx = 0.0;
  double sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mean_x) * (x[i] - mean_x);
    sxy += (x[i] - mean_x) * (y[i] - mean_y);
  }
  Require(sxx > 0.0, "line fit: all x values are equal; the slope is undetermined");
  LineFit fit;
  fit.slope = sxy / sxx;
  fit.intercept = mean_y - fit.slope * mean_x;
  fit.residuals.reserve(x.size());
  double sum2 = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double r = y[i] - fit.Evaluate(x[i]);
    fit.residuals.push_back(r);
    sum2 += r * r;
    fit.max_abs_residual = std::max(fit.max_abs_residual, std::abs(r));
  }
  fit.rms = std::sqrt(sum2 / n);
  return fit;
}

Vector6d LineFit6::Evaluate(double x) const {
  Vector6d v;
  for (int c = 0; c < 6; ++c) v[c] = lines[c].Evaluate(x);
  return v;
}

LineFit6 FitLines(const std::vector<double>& x, const std::vector<Vector6d>& y) {
  Require(x.size() == y.size(), "line fit: x and y differ in length");
  LineFit6 fit;
  std::vector<double> component(y.size());
  for (int c = 0; c < 6; ++c) {
    for (std::size_t i = 0; i < y.size(); ++i) component[i] = y[i][c];
    fit.lines[c] = FitLine(x, component);
  }
  return fit;
}

}  // namespace waymark
