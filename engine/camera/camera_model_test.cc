// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/camera/camera_model.h"

#include <gtest/gtest.h>

#include <random>

namespace waymark {
namespace {

// The thesis camera: 2560x2048, 5 µm pixels, 12.5 mm lens -> f = 2500 px; moderate barrel
// distortion as a 12.5 mm C-mount lens has.
CameraModel ThesisCamera() {
  return CameraModel(2560, 2048, Intrinsics{2500.0, 2500.5, 1279.5 + 3.2, 1023.5 - 4.1, 0.0},
                     Distortion{-0.12, 0.08, -0.01, 2e-4, -1.5e-4});
}

TEST(CameraModel, ProjectUnprojectRoundTripOverTheImage) {
  const CameraModel cam = ThesisCamera();
  double worst_px = 0.0;
  for (int v = 0; v < cam.height(); v += 64) {
    for (int u = 0; u < cam.width(); u += 64) {
      const Eigen::Vector2d pixel(u, v);
      const auto ray = cam.Unproject(pixel);
      ASSERT_TRUE(ray.has_value()) << u << "," << v;
      EXPECT_NEAR(ray->norm(), 1.0, 1e-12);
      const auto back = cam.Project(0.45 / ray->z() * *ray);  // a point at 450 mm depth
      ASSERT_TRUE(back.has_value());
      worst_px = std::max(worst_px, (*back - pixel).norm());
    }
  }
  EXPECT_LT(worst_px, 1e-8);
}

TEST(CameraModel, DistortionInversionAcrossTheImage) {
  const CameraModel cam = ThesisCamera();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, cam.width() - 1.0);
  std::uniform_real_distribution<double> v(0.0, cam.height() - 1.0);
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector2d distorted = cam.NormalizedFromPixel({u(rng), v(rng)});
    const UndistortResult r = cam.Undistort(distorted);
    ASSERT_TRUE(r.converged);
    EXPECT_LT((cam.Distort(r.normalized) - distorted).norm(), 1e-12);
    EXPECT_LE(r.iterations, 10);
  }
}

TEST(CameraModel, UndistortFailsClearlyOutsideTheValidRegion) {
  // Strong barrel distortion folds back at r^2 = 1 / (3 * 0.5) ≈ 0.667: beyond the fold there
  // is no inverse, and points there do not project.
  const CameraModel cam(640, 480, Intrinsics{500, 500, 320, 240}, Distortion{-0.5, 0, 0, 0, 0});
  const Eigen::Vector2d inside(0.3, 0.2);
  EXPECT_TRUE(cam.Undistort(cam.Distort(inside)).converged);
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(1.2, 0.0, 1.0)).has_value());  // r^2 = 1.44 > 0.667
  // The maximum distorted radius is f(r*) = r*(1 - 0.5 r*^2) ≈ 0.544: nothing maps beyond it.
  const UndistortResult outside = cam.Undistort({0.7, 0.0});
  EXPECT_FALSE(outside.converged);
  EXPECT_FALSE(cam.Unproject(cam.PixelFromNormalized({0.7, 0.0})).has_value());
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(0.0, 0.0, -1.0)).has_value());  // behind
}

TEST(CameraModel, TemplatedProjectionMatchesAndJacobianMatchesFiniteDifferences) {
  const CameraModel cam = ThesisCamera();
  const std::vector<double> params = cam.Parameters();
  ASSERT_EQ(params.size(), static_cast<std::size_t>(CameraModel::kParameterCount));
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> xy(-0.2, 0.2);
  std::uniform_real_distribution<double> z(0.35, 0.6);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(xy(rng), xy(rng), z(rng));
    double pixel[2];
    ASSERT_TRUE(CameraModel::ProjectWithParameters(params.data(), p.data(), pixel));
    const Eigen::Vector2d expected = *cam.Project(p);
    EXPECT_NEAR(pixel[0], expected.x(), 1e-9);
    EXPECT_NEAR(pixel[1], expected.y(), 1e-9);
    const Eigen::Matrix<double, 2, 3> j = cam.ProjectionJacobian(p);
    for (int c = 0; c < 3; ++c) {
      Eigen::Vector3d dp = Eigen::Vector3d::Zero();
      dp[c] = 1e-7;
      const Eigen::Vector2d numeric = (*cam.Project(p + dp) - *cam.Project(p - dp)) / 2e-7;
      EXPECT_LT((j.col(c) - numeric).norm(), 1e-3 * std::max(1.0, numeric.norm()));
    }
  }
  const double behind[3] = {0.0, 0.0, -1.0};
  double unused[2];
  EXPECT_FALSE(CameraModel::ProjectWithParameters(params.data(), behind, unused));
}

TEST(CameraModel, ParametersRoundTripAndPixelConvention) {
  const CameraModel cam = ThesisCamera();
  const CameraModel copy = CameraModel::FromParameters(cam.width(), cam.height(), cam.Parameters());
  EXPECT_EQ(copy.Parameters(), cam.Parameters());
  // The optical axis hits the principal point; pixel centres are integers.
  EXPECT_LT(
      (*cam.Project({0, 0, 1}) - Eigen::Vector2d(cam.intrinsics().cx, cam.intrinsics().cy)).norm(),
      1e-12);
  EXPECT_TRUE(cam.Contains({-0.5, -0.5}));
  EXPECT_TRUE(cam.Contains({2559.5, 2047.5}));
  EXPECT_FALSE(cam.Contains({2559.6, 100}));
  EXPECT_NEAR(cam.K()(0, 0), 2500.0, 0.0);
}

TEST(CameraModel, BadParametersNameTheField) {
  auto message = [](auto make) -> std::string {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message([] {
              CameraModel(0, 10, Intrinsics{1, 1, 0, 0});
            }).find("width and height"),
            std::string::npos);
  EXPECT_NE(message([] {
              CameraModel(10, 10, Intrinsics{-1, 1, 0, 0});
            }).find("fx"),
            std::string::npos);
  EXPECT_NE(message([] {
              CameraModel(10, 10, Intrinsics{1, 1, 0, 0}, Distortion{NAN});
            }).find("k1"),
            std::string::npos);
  EXPECT_THROW(CameraModel::FromParameters(10, 10, {1, 2, 3}), std::invalid_argument);
}

}  // namespace
}  // namespace waymark
