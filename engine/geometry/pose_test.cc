// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/pose.h"

#include <gtest/gtest.h>

#include <random>

#include "engine/core/units.h"
#include "engine/geometry/rotation.h"

namespace waymark {
namespace {

Pose RandomPose(std::mt19937_64& rng, Frame target = {}, Frame source = {}) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return Pose(q.toRotationMatrix(), Eigen::Vector3d(n(rng), n(rng), n(rng)), target, source);
}

TEST(Pose, InverseComposesToIdentity) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 100; ++i) {
    const Pose a = RandomPose(rng, Frame::Camera(), Frame::Marker(1));
    const Pose identity = a * a.inverse();
    EXPECT_TRUE(identity.IsApprox(Pose::Identity(), 1e-12, 1e-12));
    EXPECT_EQ(a.inverse().target(), Frame::Marker(1));
    EXPECT_EQ(a.inverse().source(), Frame::Camera());
  }
}

TEST(Pose, ChainMapsPointsAndFrames) {
  std::mt19937_64 rng(2);
  const Pose base_from_flange = RandomPose(rng, Frame::Base(), Frame::Flange());
  const Pose flange_from_camera = RandomPose(rng, Frame::Flange(), Frame::Camera());
  const Pose camera_from_object = RandomPose(rng, Frame::Camera(), Frame::Object());
  const Pose base_from_object = base_from_flange * flange_from_camera * camera_from_object;
  EXPECT_EQ(base_from_object.target(), Frame::Base());
  EXPECT_EQ(base_from_object.source(), Frame::Object());
  const Eigen::Vector3d p_in_object(0.01, -0.02, 0.03);
  const Eigen::Vector3d expected =
      base_from_flange * (flange_from_camera * (camera_from_object * p_in_object));
  EXPECT_LT((base_from_object * p_in_object - expected).norm(), 1e-12);
}

TEST(Pose, CompositionWithMismatchedFramesThrows) {
  const Pose base_from_flange = Pose::Identity(Frame::Base(), Frame::Flange());
  const Pose camera_from_object = Pose::Identity(Frame::Camera(), Frame::Object());
  EXPECT_THROW(base_from_flange * camera_from_object, std::invalid_argument);
  // Untagged poses compose with anything.
  EXPECT_NO_THROW(base_from_flange * Pose() * camera_from_object);
}

TEST(Pose, RejectsNonRotations) {
  Eigen::Matrix3d scaled = 2.0 * Eigen::Matrix3d::Identity();
  EXPECT_THROW(Pose(scaled, Eigen::Vector3d::Zero()), std::invalid_argument);
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1.0;
  EXPECT_THROW(Pose(reflection, Eigen::Vector3d::Zero()), std::invalid_argument);
  EXPECT_THROW(Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(NAN, 0, 0)),
               std::invalid_argument);
}

TEST(Pose, SixVectorInMmAndDegreesRoundTrips) {
  Vector6d v;
  v << 113.68, 0.18, 13.70, -0.37, -13.69, -0.29;  // Table 9, angles signed
  const Pose right_from_left = Pose::FromXyzMmEulerDeg(v);
  EXPECT_NEAR(right_from_left.translation().x(), 0.11368, 1e-15);
  EXPECT_LT((right_from_left.ToXyzMmEulerDeg() - v).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_NEAR(WrapDeg360(v[4]), 346.31, 1e-10);  // as Table 9 prints beta
}

TEST(Pose, RotationVectorConstructorMatchesAxisAngle) {
  const Eigen::Vector3d rv(0.0, 0.0, kPi / 2.0);
  const Pose p = Pose::FromTranslationRotationVector(Eigen::Vector3d(1, 2, 3), rv);
  EXPECT_LT((p * Eigen::Vector3d::UnitX() - Eigen::Vector3d(1, 3, 3)).norm(), 1e-12);
  EXPECT_LT((p.RotationVector() - rv).norm(), 1e-12);
}

TEST(Pose, DifferenceMeasuresTranslationAndAngle) {
  const Pose a = Pose::Identity();
  const Pose b(Eigen::AngleAxisd(RadFromDeg(0.5), Eigen::Vector3d::UnitY()).toRotationMatrix(),
               Eigen::Vector3d(0.003, 0.004, 0.0));
  const PoseDifference d = Difference(a, b);
  EXPECT_NEAR(d.translation_m, 0.005, 1e-15);
  EXPECT_NEAR(d.rotation_rad, RadFromDeg(0.5), 1e-15);
}

TEST(Pose, NearestRotationRepairsDrift) {
  Eigen::Matrix3d r = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  Eigen::Matrix3d drifted = r;
  drifted(0, 1) += 1e-5;
  const Eigen::Matrix3d repaired = NearestRotation(drifted);
  EXPECT_LT((repaired.transpose() * repaired - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_NEAR(repaired.determinant(), 1.0, 1e-14);
  EXPECT_LT((repaired - r).norm(), 2e-5);
}

TEST(Pose, ToStringNamesFrames) {
  const Pose p = Pose::Identity(Frame::Camera(), Frame::Marker(3));
  EXPECT_EQ(p.ToString().rfind("camera_from_marker_3 ", 0), 0u) << p.ToString();
}

}  // namespace
}  // namespace waymark
