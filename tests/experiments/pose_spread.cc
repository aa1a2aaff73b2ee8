// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/pose_spread.h"

#include <cmath>

#include "engine/geometry/statistics.h"

namespace waymark::experiments {

Vector6d PoseComponents(const Pose& pose, const Vector6d* reference) {
  Vector6d v = pose.ToXyzMmEulerDeg();
  if (reference == nullptr) return v;
  for (int i = 3; i < 6; ++i) {
    v[i] = (*reference)[i] + std::remainder(v[i] - (*reference)[i], 360.0);  // nearest turn
  }
  return v;
}

Spread6 SpreadOf(const std::vector<Vector6d>& samples) {
  Spread6 s;
  if (samples.size() < 2) return s;
  for (int c = 0; c < 6; ++c) {
    std::vector<double> v;
    v.reserve(samples.size());
    for (const auto& x : samples) v.push_back(x[c]);
    const SampleStats d = Describe(v);
    s.range[static_cast<std::size_t>(c)] = d.range;
    s.tol[static_cast<std::size_t>(c)] = ThesisTol(d.std_dev);
  }
  return s;
}

}  // namespace waymark::experiments
