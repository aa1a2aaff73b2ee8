// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/rotation.h"

#include <gtest/gtest.h>

#include <random>

#include "engine/core/units.h"

namespace waymark {
namespace {

double MatrixError(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

TEST(Euler, MatchesThesisEquation4) {
  const double a = 0.3, b = -0.7, g = 1.9;
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b),
               cg = std::cos(g), sg = std::sin(g);
  Eigen::Matrix3d eq4;
  eq4 << cb * cg, -cb * sg, sb,                                  //
      ca * sg + cg * sa * sb, ca * cg - sa * sb * sg, -cb * sa,  //
      sa * sg - ca * cg * sb, sa * cg + ca * sb * sg, ca * cb;
  EXPECT_LT(MatrixError(RotationFromEuler({a, b, g}), eq4), 1e-15);
}

TEST(Euler, RoundTripOverRandomRotations) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
    q.normalize();
    const Eigen::Matrix3d r = q.toRotationMatrix();
    const EulerAngles e = EulerFromRotation(r);
    EXPECT_GE(e.beta, -kPi / 2.0);
    EXPECT_LE(e.beta, kPi / 2.0);
    worst = std::max(worst, MatrixError(RotationFromEuler(e), r));
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(Euler, RoundTripWithinMicroradiansOfGimbalLock) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  std::uniform_real_distribution<double> offset(-1e-6, 1e-6);
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double sign = (i % 2 == 0) ? 1.0 : -1.0;
    // Every tenth sample exactly at the lock, the rest within 1e-6 rad of it.
    const double beta = sign * kPi / 2.0 + (i % 10 == 0 ? 0.0 : offset(rng));
    const Eigen::Matrix3d r = RotationFromEuler({angle(rng), beta, angle(rng)});
    worst = std::max(worst, MatrixError(RotationFromEuler(EulerFromRotation(r)), r));
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(Euler, GimbalLockSetsAlphaToZero) {
  const Eigen::Matrix3d r = RotationFromEuler({0.4, kPi / 2.0, 0.2});
  const EulerAngles e = EulerFromRotation(r);
  EXPECT_DOUBLE_EQ(e.alpha, 0.0);
  EXPECT_NEAR(e.beta, kPi / 2.0, 1e-12);
  EXPECT_NEAR(e.gamma, 0.6, 1e-12);  // alpha + gamma carried by gamma (Eq. 6)
  const Eigen::Matrix3d down = RotationFromEuler({0.4, -kPi / 2.0, 0.2});
  const EulerAngles d = EulerFromRotation(down);
  EXPECT_DOUBLE_EQ(d.alpha, 0.0);
  EXPECT_NEAR(d.gamma, 0.2 - 0.4, 1e-12);  // gamma - alpha is what R keeps (Eq. 7)
}

TEST(RotationVector, ZeroAndSmallAngles) {
  EXPECT_EQ(RotationVectorFromRotation(Eigen::Matrix3d::Identity()), Eigen::Vector3d::Zero());
  EXPECT_EQ(RotationFromRotationVector(Eigen::Vector3d::Zero()), Eigen::Matrix3d::Identity());
  const Eigen::Vector3d tiny(1e-9, -2e-9, 3e-9);
  EXPECT_LT((RotationVectorFromRotation(RotationFromRotationVector(tiny)) - tiny).norm(), 1e-20);
}

TEST(RotationVector, AngleOfPiIsStable) {
  for (const Eigen::Vector3d& axis :
       {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1),
        Eigen::Vector3d(1, 1, 1).normalized(), Eigen::Vector3d(1, -2, 0.5).normalized()}) {
    const Eigen::Matrix3d r = RotationFromRotationVector(axis * kPi);
    const Eigen::Vector3d rv = RotationVectorFromRotation(r);
    EXPECT_NEAR(rv.norm(), kPi, 1e-12);
    EXPECT_LT(MatrixError(RotationFromRotationVector(rv), r), 1e-12);
    // axis or -axis: both are the same rotation
    EXPECT_NEAR(std::abs(rv.normalized().dot(axis)), 1.0, 1e-12);
  }
  // Just below pi the rotation vector is unique and must be kept.
  const Eigen::Vector3d near_pi = Eigen::Vector3d(0, -1, 0) * (kPi - 1e-7);
  EXPECT_LT((RotationVectorFromRotation(RotationFromRotationVector(near_pi)) - near_pi).norm(),
            1e-8);
}

TEST(RotationVector, RoundTripRandom) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, kPi - 1e-6);
  for (int i = 0; i < 10000; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::Vector3d rv = axis * angle(rng);
    EXPECT_LT((RotationVectorFromRotation(RotationFromRotationVector(rv)) - rv).norm(), 1e-9);
  }
}

TEST(Quaternion, CanonicalHemisphereAndAngle) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(3.0, Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Quaterniond q = CanonicalQuaternion(r);
  EXPECT_GE(q.w(), 0.0);
  EXPECT_NEAR(RotationAngle(r), 3.0, 1e-12);
  EXPECT_NEAR(RotationAngle(Eigen::AngleAxisd(1e-10, Eigen::Vector3d::UnitX()).matrix()), 1e-10,
              1e-22);
}

TEST(Wrap, DegreesToThesisRange) {
  EXPECT_NEAR(WrapDeg360(-0.37), 359.63, 1e-12);
  EXPECT_DOUBLE_EQ(WrapDeg360(360.0), 0.0);
  EXPECT_DOUBLE_EQ(WrapDeg360(725.0), 5.0);
  EXPECT_DOUBLE_EQ(WrapDeg180(359.0), -1.0);
  EXPECT_DOUBLE_EQ(WrapDeg180(180.0), 180.0);
  EXPECT_DOUBLE_EQ(WrapDeg180(-180.0), 180.0);
}

}  // namespace
}  // namespace waymark
