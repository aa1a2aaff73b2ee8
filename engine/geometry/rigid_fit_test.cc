// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/rigid_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/geometry/rotation.h"

namespace waymark {
namespace {

TEST(RigidFit, ExactPointsGiveExactPose) {
  const Pose truth(RotationFromEuler({0.1, 0.2, 0.3}), Eigen::Vector3d(0.01, 0.02, 0.45));
  // The four corners of a 60 mm marker.
  const std::vector<Eigen::Vector3d> corners = {
      {-0.03, -0.03, 0}, {0.03, -0.03, 0}, {0.03, 0.03, 0}, {-0.03, 0.03, 0}};
  std::vector<Eigen::Vector3d> seen;
  for (const auto& c : corners) seen.push_back(truth * c);
  const RigidFit fit = FitRigid(corners, seen);
  EXPECT_TRUE(fit.target_from_source.IsApprox(truth, 1e-14, 1e-13));
  EXPECT_LT(fit.rms_m, 1e-15);
}

TEST(RigidFit, NoisyPointsErrorMatchesNoise) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  const Pose truth(RotationFromEuler({-0.5, 0.4, 2.0}), Eigen::Vector3d(0.2, -0.1, 0.5));
  const double sigma = 1e-4;  // 0.1 mm
  const int kPoints = 400;
  std::vector<Eigen::Vector3d> model;
  std::vector<Eigen::Vector3d> measured;
  for (int i = 0; i < kPoints; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    model.push_back(p);
    measured.push_back(truth * p + sigma * Eigen::Vector3d(n(rng), n(rng), n(rng)));
  }
  const RigidFit fit = FitRigid(model, measured);
  // Residual RMS of a 3D isotropic Gaussian: sigma * sqrt(3 - 6/n) ≈ sigma * sqrt(3).
  EXPECT_NEAR(fit.rms_m, sigma * std::sqrt(3.0), 0.1 * sigma * std::sqrt(3.0));
  // Translation error of the centroid: sigma / sqrt(n) per axis, plus lever arm of rotation.
  EXPECT_LT(Difference(fit.target_from_source, truth).translation_m, 5.0 * sigma / 10.0);
  EXPECT_LT(Difference(fit.target_from_source, truth).rotation_rad, 5.0 * sigma / 0.06 / 20.0);
}

TEST(RigidFit, MirroredPointsStillGiveARotation) {
  // Planar points: the SVD may propose a reflection; the fit must return a proper rotation.
  const std::vector<Eigen::Vector3d> a = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<Eigen::Vector3d> b = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const RigidFit fit = FitRigid(a, b);
  EXPECT_NEAR(fit.target_from_source.rotation().determinant(), 1.0, 1e-12);
  EXPECT_TRUE(fit.target_from_source.IsApprox(Pose::Identity(), 1e-12, 1e-12));
}

TEST(RigidFit, BadInput) {
  const std::vector<Eigen::Vector3d> three = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW(FitRigid(three, two), std::invalid_argument);
  EXPECT_THROW(FitRigid(two, two), std::invalid_argument);
  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  EXPECT_THROW(FitRigid(line, line), std::invalid_argument);
  std::vector<Eigen::Vector3d> nan_points = three;
  nan_points[1].x() = NAN;
  EXPECT_THROW(FitRigid(three, nan_points), std::invalid_argument);
}

}  // namespace
}  // namespace waymark
