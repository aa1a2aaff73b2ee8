// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Private helpers of engine/calibration's solvers (not included by other modules): the 6-double
// pose blocks [angle-axis (3), translation in metres (3)] the Ceres problems optimise.

#include <array>

#include "engine/geometry/pose.h"

namespace waymark::calibration::detail {

using PoseBlock = std::array<double, 6>;

inline PoseBlock ToBlock(const Pose& pose) {
  const Eigen::Vector3d r = pose.RotationVector();
  const Eigen::Vector3d t = pose.translation();
  return {r.x(), r.y(), r.z(), t.x(), t.y(), t.z()};
}

inline Pose FromBlock(const PoseBlock& b) {
  return Pose::FromTranslationRotationVector({b[3], b[4], b[5]}, {b[0], b[1], b[2]});
}

}  // namespace waymark::calibration::detail
