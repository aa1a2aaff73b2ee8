// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Least-squares line fit y = k x + d (Eq. 93–95) with residuals (Eq. 94) and extrapolation;
// the robot extrapolation of section 4.5.3 fits one line per coordinate of the object pose
// (X, Y, Z, alpha, beta, gamma) over the support-point offsets and evaluates it at offset 0.

#include <array>
#include <vector>

#include "engine/geometry/pose.h"

namespace waymark {

struct LineFit {
  double slope = 0.0;             // k
  double intercept = 0.0;         // d
  std::vector<double> residuals;  // eps_i = y_i - k x_i - d (Eq. 94)
  double rms = 0.0;
  double max_abs_residual = 0.0;

  double Evaluate(double x) const { return slope * x + intercept; }
};

// Needs >= 2 points with distinct x; throws std::invalid_argument otherwise.
LineFit FitLine(const std::vector<double>& x, const std::vector<double>& y);

// One line per component of a 6-vector over x (e.g. object pose vs. support-point offset).
struct LineFit6 {
  std::array<LineFit, 6> lines;
  Vector6d Evaluate(double x) const;
};
LineFit6 FitLines(const std::vector<double>& x, const std::vector<Vector6d>& y);

}  // namespace waymark
