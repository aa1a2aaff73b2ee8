// SPDX-License-Identifier: GPL-3.0-or-later
// The right-perturbation helpers, and the stereo marker pose covariance against a Monte Carlo
// of the same synthetic detection.
#include "engine/mapping/pose_uncertainty.h"

#include <gtest/gtest.h>

#include "engine/mapping/mapping_test_util.h"

namespace waymark::mapping {
namespace {

using testing::SyntheticScene;
using testing::Xyz;

TEST(PoseUncertainty, PerturbAndLocalAreInverse) {
  const Pose a = Xyz(10, -20, 400, 5, -3, 40);
  Vector6d xi;
  xi << 0.01, -0.02, 0.03, 0.001, 0.002, -0.003;
  const Pose b = Perturb(a, xi);
  EXPECT_TRUE(Local(a, b).isApprox(xi, 1e-12));
  EXPECT_TRUE(Perturb(a, Local(a, Xyz(1, 2, 3, 4, 5, 6))).IsApprox(Xyz(1, 2, 3, 4, 5, 6), 1e-12));
}

TEST(PoseUncertainty, AdjointMovesAPerturbationThroughAComposition) {
  const Pose a = Xyz(10, -20, 400, 5, -3, 40);
  const Pose b = Xyz(-90, 30, 3, 0.5, 0.2, 90);
  Vector6d xi;
  xi << 1e-6, -2e-6, 3e-6, 1e-7, 2e-7, -3e-7;
  // A Delta(xi) B = A B Delta(Ad(B^-1) xi), to first order.
  const Vector6d moved = Adjoint(b.inverse()) * xi;
  const Vector6d local = Local(a * b, Perturb(a, xi) * b);
  EXPECT_LT((local - moved).norm(), 1e-11);
}

TEST(PoseUncertainty, MarkerCovarianceMatchesMonteCarlo) {
  SyntheticScene scene({5}, 7);
  const Pose camera_from_object = SyntheticScene::ViewPose(1, 10);
  markers::StereoDetections first;
  const auto reference = scene.SeeMarker(camera_from_object, 5, first);
  ASSERT_TRUE(reference.has_value());
  const auto predicted = MarkerPoseCovariance(scene.rig(), *reference, testing::kFpmSigmaPx);
  ASSERT_TRUE(predicted.has_value());
  const Pose truth = camera_from_object * scene.object_from_marker(5);
  const int n = 400;
  Matrix6d scatter = Matrix6d::Zero();
  for (int k = 0; k < n; ++k) {
    markers::StereoDetections d;
    const auto pose = scene.SeeMarker(camera_from_object, 5, d);
    ASSERT_TRUE(pose.has_value());
    const Vector6d xi = Local(truth, pose->camera_from_marker);
    scatter += xi * xi.transpose();
  }
  scatter /= n;
  // Each diagonal variance within the sampling error of 400 draws (sd of a variance estimate
  // sqrt(2/n) = 7 %: 4 sd), the rigid fit being nearly the maximum-likelihood estimate.
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(scatter(i, i) / (*predicted)(i, i), 1.0, 0.35) << "component " << i;
  }
}

TEST(PoseUncertainty, EffectiveSigmaRisesWithTheTriangulationResidual) {
  markers::MarkerPose3d m;
  m.triangulation_rms_px = {0.1, 0.1, std::nan("")};
  EXPECT_NEAR(EffectiveSigmaPx(m, 0.03), 0.2, 1e-12);
  m.triangulation_rms_px = {0.001, 0.001};
  EXPECT_DOUBLE_EQ(EffectiveSigmaPx(m, 0.03), 0.03);
}

TEST(PoseUncertainty, FusedPoseOfTwoEqualPosesWeighsByInformation) {
  const Pose a = Xyz(0, 0, 400, 0, 0, 0);
  const Pose b = Xyz(1, 0, 400, 0, 0, 0);
  Matrix6d wa = Matrix6d::Identity(), wb = Matrix6d::Identity() * 3.0;
  const FusedPose f = FusePoses({a, b}, {wa, wb});
  EXPECT_NEAR(MmFromM(f.mean.translation().x()), 0.75, 1e-9);
  EXPECT_NEAR(f.information(0, 0), 4.0, 1e-12);
}

}  // namespace
}  // namespace waymark::mapping
