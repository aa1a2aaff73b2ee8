// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/pose_stats.h"

#include <gtest/gtest.h>

#include <random>

#include "engine/core/units.h"
#include "engine/geometry/rotation.h"

namespace waymark {
namespace {

Pose Rotated(const Pose& center, const Eigen::Vector3d& rotation_vector,
             const Eigen::Vector3d& offset) {
  return Pose(center.rotation() * RotationFromRotationVector(rotation_vector),
              center.translation() + offset);
}

TEST(PoseMean, SymmetricSetAveragesToCentre) {
  const Pose center(RotationFromEuler({0.3, -0.2, 1.0}), Eigen::Vector3d(0.5, -0.1, 0.8));
  std::vector<Pose> poses;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {-1.0, 1.0}) {
      Eigen::Vector3d rv = Eigen::Vector3d::Zero();
      rv[axis] = sign * RadFromDeg(10.0);
      Eigen::Vector3d offset = Eigen::Vector3d::Zero();
      offset[axis] = sign * 0.02;
      poses.push_back(Rotated(center, rv, offset));
    }
  }
  const PoseMean m = MeanPose(poses);
  EXPECT_TRUE(m.mean.IsApprox(center, 1e-12, 1e-12)) << m.mean.ToString();
  EXPECT_NEAR(m.rms_translation_m, 0.02, 1e-12);
  EXPECT_NEAR(m.rms_rotation_rad, RadFromDeg(10.0), 1e-9);
  EXPECT_NEAR(m.max_rotation_rad, RadFromDeg(10.0), 1e-9);
}

TEST(PoseMean, QuaternionSignFlipsDoNotMatter) {
  // Rotations around 180 degrees: their quaternions straddle w = 0, so half of them have the
  // opposite sign. A naive component mean would land near the identity.
  const Eigen::Vector3d axis = Eigen::Vector3d(0, 0, 1);
  std::vector<Pose> poses;
  for (const double deg : {175.0, 178.0, 182.0, 185.0}) {
    poses.emplace_back(Eigen::AngleAxisd(RadFromDeg(deg), axis).matrix(), Eigen::Vector3d::Zero());
  }
  const PoseMean m = MeanPose(poses);
  EXPECT_NEAR(RotationAngle(m.mean.rotation()), kPi, 1e-9);
}

TEST(PoseMean, WeightsShiftTheMean) {
  const std::vector<Pose> poses = {
      Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0)),
      Pose(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).matrix(), Eigen::Vector3d(1, 0, 0))};
  const PoseMean m = WeightedMeanPose(poses, {3.0, 1.0});
  EXPECT_NEAR(m.mean.translation().x(), 0.25, 1e-12);
  EXPECT_NEAR(RotationAngle(m.mean.rotation()), 0.05, 2e-4);  // chordal ~ geodesic for small
}

TEST(PoseMean, NoisySetConvergesToTruth) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const Pose truth(RotationFromEuler({1.0, 0.5, -2.0}), Eigen::Vector3d(0.1, 0.2, 0.3));
  std::vector<Pose> poses;
  for (int i = 0; i < 2000; ++i) {
    poses.push_back(Rotated(truth, RadFromDeg(0.5) * Eigen::Vector3d(n(rng), n(rng), n(rng)),
                            0.001 * Eigen::Vector3d(n(rng), n(rng), n(rng))));
  }
  const PoseMean m = MeanPose(poses);
  // Standard error: 0.5 deg / sqrt(2000) ≈ 0.011 deg, 1 mm / sqrt(2000) ≈ 0.022 mm per axis.
  const PoseDifference d = Difference(m.mean, truth);
  EXPECT_LT(d.rotation_rad, RadFromDeg(0.05));
  EXPECT_LT(d.translation_m, 0.0001);
}

TEST(PoseMean, BadInput) {
  EXPECT_THROW(MeanPose({}), std::invalid_argument);
  const std::vector<Pose> two = {Pose(), Pose()};
  EXPECT_THROW(WeightedMeanPose(two, {1.0}), std::invalid_argument);
  EXPECT_THROW(WeightedMeanPose(two, {0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(WeightedMeanPose(two, {-1.0, 2.0}), std::invalid_argument);
  const std::vector<Pose> mixed = {Pose::Identity(Frame::Camera(), Frame::Marker(1)),
                                   Pose::Identity(Frame::Camera(), Frame::Marker(2))};
  EXPECT_THROW(MeanPose(mixed), std::invalid_argument);
}

}  // namespace
}  // namespace waymark
