// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/calibration_quality.h"

#include <gtest/gtest.h>

#include <iostream>

#include "engine/calibration/synthetic_views_test_util.h"

namespace waymark::calibration {
namespace {

std::vector<PlateObservation> Views(int count, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<PlateObservation> views;
  for (const Pose& p : PlatePoses(count, seed))
    views.push_back(Observe(TrueLeft(), p, PlatePoints(), sigma, rng));
  return views;
}

TEST(ProjectionUncertainty, ShrinksWithMoreViewsAndGrowsWithNoise) {
  const auto plate = PlatePoints();
  const auto few = CalibrateMono(2560, 2048, plate, Views(10, 0.05, 21));
  const auto many = CalibrateMono(2560, 2048, plate, Views(40, 0.05, 21));
  const auto noisy = CalibrateMono(2560, 2048, plate, Views(40, 0.2, 21));
  ASSERT_TRUE(few.IsUsable() && many.IsUsable() && noisy.IsUsable());
  const UncertaintyMap u_few = ProjectionUncertainty(few, 0.45);
  const UncertaintyMap u_many = ProjectionUncertainty(many, 0.45);
  const UncertaintyMap u_noisy = ProjectionUncertainty(noisy, 0.45);
  EXPECT_EQ(u_many.std_px.size(), 16u * 13u);
  EXPECT_LT(u_many.mean_std_px, u_few.mean_std_px);
  // Uncertainty scales linearly with the noise: 4x noise -> ~4x std.
  EXPECT_NEAR(u_noisy.mean_std_px / u_many.mean_std_px, 4.0, 0.8);
  // Corners are less certain than the centre of a plate-covered image.
  EXPECT_GE(u_many.max_std_px, u_many.mean_std_px);
  EXPECT_NEAR(u_many.mean_lateral_std_mm, u_many.mean_std_px * 450.0 / 2502.3, 1e-3);
}

TEST(ProjectionUncertainty, PredictsTheActualProjectionError) {
  // The true projection error of the estimate over the image should be of the size the
  // covariance predicts (between 0.2x and 3x of the predicted 1-sigma, averaged over the grid).
  const auto plate = PlatePoints();
  const auto result = CalibrateMono(2560, 2048, plate, Views(30, 0.1, 22));
  ASSERT_TRUE(result.IsUsable());
  const UncertaintyMap u = ProjectionUncertainty(result, 0.45);
  const CameraModel truth = TrueLeft();
  double sum = 0.0;
  int n = 0;
  for (int j = 0; j < 13; ++j) {
    for (int i = 0; i < 16; ++i) {
      const Eigen::Vector2d pixel(2559.0 * i / 15, 2047.0 * j / 12);
      const auto ray = truth.Unproject(pixel);
      ASSERT_TRUE(ray.has_value());
      const auto est = result.camera.Project(*ray * (0.45 / ray->z()));
      ASSERT_TRUE(est.has_value());
      sum += (*est - pixel).norm() / std::sqrt(2.0);
      ++n;
    }
  }
  // Without alignment, the truth and the estimate differ by what the unaligned map predicts.
  const double actual = sum / n;
  EXPECT_GT(actual, 0.2 * u.mean_unaligned_std_px);
  EXPECT_LT(actual, 3.0 * u.mean_unaligned_std_px);
  EXPECT_LT(u.mean_std_px, u.mean_unaligned_std_px);
}

TEST(CrossValidation, HalvesAgreeToTheNoiseLevel) {
  const auto plate = PlatePoints();
  const CrossValidation good = CrossValidate(2560, 2048, plate, Views(40, 0.05, 23), 0.45);
  ASSERT_TRUE(good.ok) << good.message;
  const CrossValidation noisy = CrossValidate(2560, 2048, plate, Views(40, 0.3, 23), 0.45);
  ASSERT_TRUE(noisy.ok) << noisy.message;
  EXPECT_LT(good.mean_difference_px, noisy.mean_difference_px);
  EXPECT_LE(good.mean_difference_px, good.mean_unaligned_difference_px);
  EXPECT_GE(good.max_difference_px, good.mean_difference_px);
  // Two independent halves differ by about sqrt(2) x the aligned projection uncertainty of one
  // half.
  std::vector<PlateObservation> half;
  const auto all = Views(40, 0.05, 23);
  for (std::size_t v = 0; v < all.size(); v += 2) half.push_back(all[v]);
  const auto half_result = CalibrateMono(2560, 2048, plate, half);
  ASSERT_TRUE(half_result.IsUsable());
  const double half_std = ProjectionUncertainty(half_result, 0.45).mean_std_px;
  EXPECT_LT(good.mean_difference_px, 3.0 * std::sqrt(2.0) * half_std)
      << "aligned " << good.mean_difference_px << " px, half std " << half_std << " px";
  EXPECT_GT(good.mean_difference_px, 0.2 * std::sqrt(2.0) * half_std)
      << "aligned " << good.mean_difference_px << " px, half std " << half_std << " px";
  std::cout << "cross-validation: aligned " << good.mean_difference_px << " px (max "
            << good.max_difference_px << "), unaligned " << good.mean_unaligned_difference_px
            << " px; one half's projection std " << half_std << " px\n";
  const CrossValidation too_few = CrossValidate(2560, 2048, plate, Views(6, 0.05, 23), 0.45);
  EXPECT_FALSE(too_few.ok);
  EXPECT_NE(too_few.message.find("each half"), std::string::npos);
}

TEST(Coverage, FlatCentredViewsGetAdviceToTiltAndMove) {
  const auto plate = PlatePoints();
  std::mt19937_64 rng(24);
  std::vector<PlateObservation> centred;
  for (int i = 0; i < 6; ++i) {
    const Pose p(RotationFromEuler({0, 0, RadFromDeg(30.0 * i)}), Eigen::Vector3d(0, 0, 0.45));
    centred.push_back(Observe(TrueLeft(), p, plate, 0.05, rng));
  }
  const CoverageReport poor = AssessCoverage(TrueLeft(), plate, centred);
  EXPECT_LT(poor.score, 0.5);
  // A fronto-parallel 112 mm plate at 450 mm is close to weak perspective: its tilt from PnP
  // jitters by about a degree; far below the 40 degrees the advice asks for.
  EXPECT_LT(poor.tilt_x_range_deg, 3.0);
  bool corner = false, tilt_x = false, more = false;
  for (const std::string& a : poor.advice) {
    corner |= a.find("top-left corner") != std::string::npos;
    tilt_x |= a.find("about its X axis") != std::string::npos;
    more |= a.find("more views") != std::string::npos;
  }
  EXPECT_TRUE(corner && tilt_x && more);

  const CoverageReport good = AssessCoverage(TrueLeft(), plate, Views(40, 0.05, 25));
  EXPECT_GT(good.score, poor.score);
  EXPECT_GT(good.tilt_x_range_deg, 30.0);
  EXPECT_GT(good.tilt_y_range_deg, 30.0);
}

}  // namespace
}  // namespace waymark::calibration
