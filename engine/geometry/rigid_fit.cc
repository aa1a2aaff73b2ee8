// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/rigid_fit.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "engine/core/errors.h"

namespace waymark {

RigidFit FitRigidWeighted(const std::vector<Eigen::Vector3d>& source,
                          const std::vector<Eigen::Vector3d>& target,
                          const std::vector<double>& weights) {
  Require(source.size() == target.size(), "rigid fit: point sets differ in size (" +
                                              std::to_string(source.size()) + " vs " +
                                              std::to_string(target.size()) + ")");
  Require(weights.size() == source.size(), "rigid fit: need one weight per point");
  Require(source.size() >= 3,
          "rigid fit: need at least 3 points, got " + std::to_string(source.size()));
  double weight_sum = 0.0;
  for (std::size_t i = 0; i < source.size(); ++i) {
    Require(source[i].allFinite() && target[i].allFinite(), "rigid fit: non-finite point");
    Require(std::isfinite(weights[i]) && weights[i] >= 0.0, "rigid fit: bad weight");
    weight_sum += weights[i];
  }
  Require(weight_sum > 0.0, "rigid fit: weights are all zero");

  Eigen::Vector3d source_centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_centroid = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < source.size(); ++i) {
    source_centroid += weights[i] * source[i];
    target_centroid += weights[i] * target[i];
  }
  source_centroid /= weight_sum;
  target_centroid /= weight_sum;

  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double spread = 0.0;
  for (std::size_t i = 0; i < source.size(); ++i) {
    const Eigen::Vector3d s = source[i] - source_centroid;
    covariance += weights[i] * (target[i] - target_centroid) * s.transpose();
    spread += weights[i] * s.squaredNorm();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d singular = svd.singularValues();
  // Collinear points leave rotation about their line undetermined: the second singular value
  // of the cross-covariance vanishes relative to the spread.
  Require(spread > 0.0 && singular[1] > 1e-10 * singular[0] && singular[0] > 0.0,
          "rigid fit: points are collinear or coincident; the rotation is undetermined");

  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) d(2, 2) = -1.0;
  const Eigen::Matrix3d rotation = svd.matrixU() * d * svd.matrixV().transpose();
  const Eigen::Vector3d translation = target_centroid - rotation * source_centroid;

  RigidFit fit;
  fit.target_from_source = Pose(rotation, translation);
  fit.residuals_m.reserve(source.size());
  double sum2 = 0.0;
  for (std::size_t i = 0; i < source.size(); ++i) {
    const double r = (target[i] - fit.target_from_source * source[i]).norm();
    fit.residuals_m.push_back(r);
    sum2 += r * r;
    fit.max_m = std::max(fit.max_m, r);
  }
  fit.rms_m = std::sqrt(sum2 / static_cast<double>(source.size()));
  return fit;
}

RigidFit FitRigid(const std::vector<Eigen::Vector3d>& source,
                  const std::vector<Eigen::Vector3d>& target) {
  return FitRigidWeighted(source, target, std::vector<double>(source.size(), 1.0));
}

}  // namespace waymark
