// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/camera/stereo_rig.h"

#include <gtest/gtest.h>

#include <random>

#include "engine/geometry/statistics.h"

namespace waymark {
namespace {

CameraModel Camera(double cx_offset, double k1) {
  return CameraModel(2560, 2048, Intrinsics{2500.0, 2500.0, 1279.5 + cx_offset, 1023.5, 0.0},
                     Distortion{k1, 0.05, 0.0, 1e-4, -1e-4});
}

// Table 9 gives ^{c1}T_{c2}, i.e. left_from_right: the right camera 113.68 mm to the right,
// turned 13.69° towards the left one. right_from_left is its inverse.
StereoRig ThesisRig() {
  Vector6d left_from_right;
  left_from_right << 113.68, 0.18, 13.70, 359.63 - 360.0, 346.31 - 360.0, 359.71 - 360.0;
  return StereoRig(Camera(4.0, -0.12), Camera(-3.0, -0.11),
                   Pose::FromXyzMmEulerDeg(left_from_right).inverse());
}

// Random points in the common field of view around the working distance (450 mm).
std::vector<Eigen::Vector3d> CommonPoints(const StereoRig& rig, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(-0.15, 0.25);
  std::uniform_real_distribution<double> y(-0.18, 0.18);
  std::uniform_real_distribution<double> z(0.42, 0.49);
  std::vector<Eigen::Vector3d> points;
  while (static_cast<int>(points.size()) < count) {
    const Eigen::Vector3d p(x(rng), y(rng), z(rng));
    const auto l = rig.left().Project(p);
    const auto r = rig.right().Project(rig.right_from_left() * p);
    if (l && r && rig.left().Contains(*l) && rig.right().Contains(*r)) points.push_back(p);
  }
  return points;
}

TEST(StereoRig, BaselineAndFrames) {
  const StereoRig rig = ThesisRig();
  EXPECT_NEAR(rig.BaselineM(), 0.11451, 1e-4);  // |(113.68, 0.18, 13.70)| mm
  EXPECT_EQ(rig.right_from_left().target(), Frame::RightCamera());
  EXPECT_THROW(StereoRig(Camera(0, 0), Camera(0, 0), Pose()), std::invalid_argument);
  EXPECT_THROW(
      StereoRig(Camera(0, 0), Camera(0, 0), Pose::Identity(Frame::Base(), Frame::Flange())),
      std::invalid_argument);
}

TEST(StereoRig, RectifiedEpipolarLinesAreHorizontal) {
  const StereoRig rig = ThesisRig();
  const Rectification& rect = rig.ComputeRectification();
  // Both rectified cameras share one orientation; the right centre lies on the rectified x axis.
  const Eigen::Vector3d right_centre_in_rect =
      rect.rect_from_left *
      (-rig.right_from_left().rotation().transpose() * rig.right_from_left().translation());
  EXPECT_NEAR(right_centre_in_rect.y(), 0.0, 1e-15);
  EXPECT_NEAR(right_centre_in_rect.z(), 0.0, 1e-15);
  EXPECT_GT(right_centre_in_rect.x(), 0.0);
  double worst = 0.0;
  for (const Eigen::Vector3d& p : CommonPoints(rig, 500, 1)) {
    const Eigen::Vector2d l = *rig.left().Project(p);
    const Eigen::Vector2d r = *rig.right().Project(rig.right_from_left() * p);
    worst = std::max(worst, rig.EpipolarDistancePx(l, r));
  }
  EXPECT_LT(worst, 0.01);
  // A wrong correspondence (2 px off vertically) is seen as such.
  const Eigen::Vector3d p(0.05, 0.02, 0.45);
  const Eigen::Vector2d l = *rig.left().Project(p);
  const Eigen::Vector2d r = *rig.right().Project(rig.right_from_left() * p);
  EXPECT_NEAR(rig.EpipolarDistancePx(l, r + Eigen::Vector2d(0, 2.0)), 2.0, 0.1);
}

TEST(StereoRig, RectificationMapPointsIntoTheRawImage) {
  // Small cameras so the full map is cheap.
  const CameraModel small(320, 256, Intrinsics{312.5, 312.5, 159.5, 127.5},
                          Distortion{-0.12, 0.05, 0, 0, 0});
  Vector6d v;
  v << 113.68, 0.18, 13.70, -0.37, -13.69, -0.29;
  const StereoRig rig(small, small, Pose::FromXyzMmEulerDeg(v).inverse());
  const Rectification& rect = rig.ComputeRectification();
  const RectificationMap map = rig.ComputeRectificationMap(rect, true);
  ASSERT_EQ(map.map_x.size(), 320u * 256u);
  // Map a rectified pixel back and check that it re-projects onto the same rectified pixel.
  const int u = 200;
  const int w = 100;
  const std::size_t i = static_cast<std::size_t>(w) * 320 + u;
  ASSERT_FALSE(std::isnan(map.map_x[i]));
  const auto n = small.UndistortPixel({map.map_x[i], map.map_y[i]});
  ASSERT_TRUE(n.has_value());
  const Eigen::Vector3d in_rect = rect.rect_from_left * Eigen::Vector3d(n->x(), n->y(), 1.0);
  const Eigen::Vector3d projected = rect.projection_left.leftCols<3>() * (in_rect / in_rect.z());
  EXPECT_NEAR(projected.x(), u, 1e-3);  // float storage of the map
  EXPECT_NEAR(projected.y(), w, 1e-3);
}

TEST(StereoRig, NoiselessTriangulationIsExact) {
  const StereoRig rig = ThesisRig();
  for (const Eigen::Vector3d& p : CommonPoints(rig, 300, 2)) {
    const auto t =
        rig.Triangulate(*rig.left().Project(p), *rig.right().Project(rig.right_from_left() * p));
    ASSERT_TRUE(t.has_value());
    EXPECT_LT((t->p_in_left - p).norm(), 1e-9);
    EXPECT_LT(t->rms_px, 1e-6);
  }
}

TEST(StereoRig, NoisyTriangulationDepthErrorMatchesEquation42) {
  // Parallel rig (pure x baseline), the geometry Eq. 41–42 describe.
  const CameraModel cam(2560, 2048, Intrinsics{2500, 2500, 1279.5, 1023.5});
  const StereoRig rig(cam, cam,
                      Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.1137, 0.0, 0.0)));
  const double sigma_px = 0.1;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, sigma_px);
  const Eigen::Vector3d p(0.0569, 0.01, 0.45);  // midway between the cameras
  std::vector<double> depth_errors;
  std::vector<double> residuals;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector2d l = *cam.Project(p) + Eigen::Vector2d(noise(rng), noise(rng));
    const Eigen::Vector2d r =
        *cam.Project(rig.right_from_left() * p) + Eigen::Vector2d(noise(rng), noise(rng));
    const auto t = rig.Triangulate(l, r);
    ASSERT_TRUE(t.has_value());
    depth_errors.push_back(t->p_in_left.z() - p.z());
    residuals.push_back(t->rms_px);
  }
  // The disparity is the difference of two noisy u's: sigma_d = sqrt(2) sigma.
  const double predicted = rig.DepthResolutionM(0.45, std::sqrt(2.0) * sigma_px);
  const SampleStats s = Describe(depth_errors);
  EXPECT_NEAR(s.std_dev, predicted, 0.05 * predicted);  // 4000 samples: ~1.1% standard error
  EXPECT_NEAR(s.mean, 0.0, 4.0 * predicted / std::sqrt(4000.0));
  // One of the four coordinates is absorbed by the depth: rms ≈ sigma * sqrt(1/4 * ... ) > 0.
  EXPECT_GT(Describe(residuals).mean, 0.3 * sigma_px);
}

TEST(StereoRig, ParallelRaysAndBadPixelsAreRejected) {
  const StereoRig rig = ThesisRig();
  // A pixel far outside the invertible region of the lens model.
  EXPECT_FALSE(rig.Triangulate({1e6, 1e6}, {100, 100}).has_value());
  EXPECT_THROW(rig.DepthResolutionM(-1.0, 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace waymark
