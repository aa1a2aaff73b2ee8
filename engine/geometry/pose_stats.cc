// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/pose_stats.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "engine/core/errors.h"
#include "engine/geometry/rotation.h"

namespace waymark {

Eigen::Quaterniond MeanRotation(const std::vector<Eigen::Quaterniond>& rotations,
                                const std::vector<double>& weights) {
  Require(!rotations.empty(), "MeanRotation needs at least one rotation");
  Require(rotations.size() == weights.size(), "MeanRotation needs one weight per rotation");
  Eigen::Matrix4d accumulator = Eigen::Matrix4d::Zero();
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    const Eigen::Vector4d q = rotations[i].normalized().coeffs();
    accumulator += weights[i] * q * q.transpose();  // q and -q contribute the same
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(accumulator);
  const Eigen::Vector4d principal = solver.eigenvectors().col(3);  // largest eigenvalue
  Eigen::Quaterniond mean(principal[3], principal[0], principal[1], principal[2]);
  mean.normalize();
  if (mean.w() < 0.0) mean.coeffs() = -mean.coeffs();
  return mean;
}

PoseMean WeightedMeanPose(const std::vector<Pose>& poses, const std::vector<double>& weights) {
  Require(!poses.empty(), "mean of an empty pose set");
  Require(poses.size() == weights.size(), "weighted pose mean: " + std::to_string(weights.size()) +
                                              " weights for " + std::to_string(poses.size()) +
                                              " poses");
  double weight_sum = 0.0;
  for (const double w : weights) {
    Require(std::isfinite(w) && w >= 0.0, "pose weights must be finite and non-negative");
    weight_sum += w;
  }
  Require(weight_sum > 0.0, "pose weights are all zero");
  const Frame target = poses.front().target();
  const Frame source = poses.front().source();
  for (const Pose& pose : poses) {
    Require(pose.target() == target && pose.source() == source,
            "pose mean over poses between different frames");
  }

  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  std::vector<Eigen::Quaterniond> rotations;
  rotations.reserve(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    translation += weights[i] * poses[i].translation();
    rotations.push_back(CanonicalQuaternion(poses[i].rotation()));
  }
  translation /= weight_sum;
  const Eigen::Quaterniond rotation = MeanRotation(rotations, weights);

  PoseMean result;
  result.mean = Pose(rotation.toRotationMatrix(), translation, target, source);
  double sum_t2 = 0.0;
  double sum_r2 = 0.0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const PoseDifference d = Difference(result.mean, poses[i]);
    sum_t2 += weights[i] * d.translation_m * d.translation_m;
    sum_r2 += weights[i] * d.rotation_rad * d.rotation_rad;
    result.max_translation_m = std::max(result.max_translation_m, d.translation_m);
    result.max_rotation_rad = std::max(result.max_rotation_rad, d.rotation_rad);
  }
  result.rms_translation_m = std::sqrt(sum_t2 / weight_sum);
  result.rms_rotation_rad = std::sqrt(sum_r2 / weight_sum);
  return result;
}

PoseMean MeanPose(const std::vector<Pose>& poses) {
  return WeightedMeanPose(poses, std::vector<double>(poses.size(), 1.0));
}

}  // namespace waymark
