// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The thesis's repeatability of a set of poses (Tables 11–13, 17–21): per component of
// [X, Y, Z] mm and [α, β, γ] deg, the range and tol (Eq. 48 spread at Cm = 1.67, statistics.h).
// Shared by the marker- and object-accuracy experiments.

#include <array>
#include <vector>

#include "engine/geometry/pose.h"

namespace waymark::experiments {

struct Spread6 {
  std::array<double, 6> range{};
  std::array<double, 6> tol{};
};

// [X, Y, Z mm, α, β, γ deg] of a pose with the angles unwrapped next to `reference` when given
// (α is near ±180° for a camera looking down, where the signed representation jumps).
Vector6d PoseComponents(const Pose& pose, const Vector6d* reference = nullptr);

// Range and tol of each component of the samples (ToXyzMmEulerDeg vectors, angles already
// unwrapped near one another); zeros for fewer than two samples.
Spread6 SpreadOf(const std::vector<Vector6d>& samples);

}  // namespace waymark::experiments
