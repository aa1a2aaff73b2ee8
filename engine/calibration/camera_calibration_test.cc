// SPDX-License-Identifier: GPL-3.0-or-later
// Calibration round trips through ground truth: a known camera (rig) observes a known plate at
// known poses; projections get Gaussian noise; the estimate is compared with the truth using
// tolerances derived from the noise and from the solver's own covariance.

#include "engine/calibration/camera_calibration.h"

#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "engine/calibration/synthetic_views_test_util.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"

namespace waymark::calibration {
namespace {

constexpr double kSigmaPx = 0.05;

TEST(MonoCalibration, RecoversTheCameraWithinItsOwnUncertainty) {
  const auto plate = PlatePoints();
  const CameraModel truth = TrueLeft();
  std::mt19937_64 rng(10);
  std::vector<PlateObservation> views;
  for (const Pose& p : PlatePoses(30, 1)) views.push_back(Observe(truth, p, plate, kSigmaPx, rng));
  RecordingProgress progress;
  const MonoCalibrationResult r =
      CalibrateMono(2560, 2048, plate, views, CalibrationOptions{}, CancellationToken(), progress);
  ASSERT_TRUE(r.IsUsable()) << r.message;
  EXPECT_DOUBLE_EQ(progress.last_fraction(), 1.0);
  // Noise estimate from the residuals matches the injected noise.
  EXPECT_NEAR(r.noise_estimate_px, kSigmaPx, 0.1 * kSigmaPx);
  // Mean |r| of a 2D Gaussian is sigma * sqrt(pi/2) (slightly less after fitting).
  EXPECT_NEAR(r.mean_error_px, kSigmaPx * std::sqrt(kPi / 2.0), 0.15 * kSigmaPx);
  ASSERT_EQ(r.parameter_std.size(), 10u);
  const std::vector<double> est = r.camera.Parameters();
  const std::vector<double> tru = truth.Parameters();
  for (const int i : {0, 1, 2, 3, 5, 6, 7, 8, 9}) {
    EXPECT_GT(r.parameter_std[i], 0.0) << i;
    EXPECT_LT(std::abs(est[i] - tru[i]), 4.5 * r.parameter_std[i])
        << "parameter " << i << " est " << est[i] << " true " << tru[i] << " std "
        << r.parameter_std[i];
  }
  EXPECT_EQ(r.parameter_std[4], 0.0);         // skew fixed
  EXPECT_LT(std::abs(est[0] - tru[0]), 1.0);  // focal length within 1 px of 2500
  for (const ViewReport& v : r.views) {
    EXPECT_TRUE(v.used);
    EXPECT_FALSE(v.outlier) << v.reason;
  }
}

TEST(MonoCalibration, FlagsAnOutlierViewWithItsReason) {
  const auto plate = PlatePoints();
  const CameraModel truth = TrueLeft();
  std::mt19937_64 rng(11);
  std::vector<PlateObservation> views;
  const auto poses = PlatePoses(20, 2);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    views.push_back(Observe(truth, poses[i], plate, i == 7 ? 1.5 : kSigmaPx, rng));
  }
  const MonoCalibrationResult r = CalibrateMono(2560, 2048, plate, views);
  ASSERT_TRUE(r.IsUsable()) << r.message;
  for (const ViewReport& v : r.views) EXPECT_EQ(v.outlier, v.view == 7) << v.view;
  EXPECT_NE(r.views[7].reason.find("median"), std::string::npos);
  EXPECT_NE(r.message.find("outlier"), std::string::npos);
}

TEST(MonoCalibration, BadInputGivesStatusAndPlainMessage) {
  const auto plate = PlatePoints();
  const CameraModel truth = TrueLeft();
  std::mt19937_64 rng(12);
  const auto poses = PlatePoses(12, 3);
  std::vector<PlateObservation> views;
  for (const Pose& p : poses) views.push_back(Observe(truth, p, plate, kSigmaPx, rng));

  // Too few views.
  const std::vector<PlateObservation> three(views.begin(), views.begin() + 3);
  const auto few = CalibrateMono(2560, 2048, plate, three);
  EXPECT_EQ(few.status, CalibrationStatus::kTooFewViews);
  EXPECT_NE(few.message.find("3 of 3 views"), std::string::npos) << few.message;

  // Views with too few marks are not used, and say why.
  std::vector<PlateObservation> partial = views;
  partial[0].point_ids.resize(4);
  partial[0].pixels.resize(4);
  const auto with_partial = CalibrateMono(2560, 2048, plate, partial);
  ASSERT_TRUE(with_partial.IsUsable()) << with_partial.message;
  EXPECT_FALSE(with_partial.views[0].used);
  EXPECT_NE(with_partial.views[0].reason.find("only 4 marks"), std::string::npos);

  // All plates parallel to the image plane: degenerate.
  std::vector<PlateObservation> flat;
  for (int i = 0; i < 8; ++i) {
    const Pose p(RotationFromEuler({0, 0, RadFromDeg(40.0 * i)}),
                 Eigen::Vector3d(0.01 * i - 0.04, 0.005 * i, 0.45));
    flat.push_back(Observe(truth, p, plate, kSigmaPx, rng));
  }
  const auto degenerate = CalibrateMono(2560, 2048, plate, flat);
  EXPECT_EQ(degenerate.status, CalibrationStatus::kDegenerate);
  EXPECT_NE(degenerate.message.find("Tilt the plate"), std::string::npos) << degenerate.message;

  // Ids not on the plate, mismatched sizes, bad image size, bad options.
  std::vector<PlateObservation> bad_id = views;
  bad_id[2].point_ids[0] = 49;
  EXPECT_EQ(CalibrateMono(2560, 2048, plate, bad_id).status, CalibrationStatus::kInvalidInput);
  std::vector<PlateObservation> bad_size = views;
  bad_size[1].pixels.pop_back();
  EXPECT_NE(CalibrateMono(2560, 2048, plate, bad_size).message.find("ids but"), std::string::npos);
  EXPECT_EQ(CalibrateMono(0, 2048, plate, views).status, CalibrationStatus::kInvalidInput);
  CalibrationOptions bad_options;
  bad_options.min_views = 1;
  bad_options.huber_loss_px = -1.0;
  EXPECT_EQ(bad_options.Validate().size(), 2u);
  const auto invalid = CalibrateMono(2560, 2048, plate, views, bad_options);
  EXPECT_NE(invalid.message.find("min_views = 1"), std::string::npos) << invalid.message;
  EXPECT_NE(invalid.message.find("huber_loss_px"), std::string::npos) << invalid.message;
}

TEST(MonoCalibration, CancelledSolveThrows) {
  const auto plate = PlatePoints();
  std::mt19937_64 rng(13);
  std::vector<PlateObservation> views;
  for (const Pose& p : PlatePoses(10, 4))
    views.push_back(Observe(TrueLeft(), p, plate, kSigmaPx, rng));
  const CancellationToken token;
  token.Cancel();
  EXPECT_THROW(CalibrateMono(2560, 2048, plate, views, {}, token), Cancelled);
}

TEST(StereoCalibration, JointSolveRecoversTheRigAndBeatsTheBestSingleView) {
  const auto plate = PlatePoints();
  const CameraModel left = TrueLeft();
  const CameraModel right = TrueRight();
  const Pose right_from_left = TrueRightFromLeft();
  std::mt19937_64 rng(14);
  std::vector<PlateObservation> left_views;
  std::vector<PlateObservation> right_views;
  for (const Pose& left_from_plate : PlatePoses(30, 5)) {
    left_views.push_back(Observe(left, left_from_plate, plate, kSigmaPx, rng));
    right_views.push_back(Observe(right, right_from_left * left_from_plate, plate, kSigmaPx, rng));
  }
  const StereoCalibrationResult r = CalibrateStereo(2560, 2048, plate, left_views, right_views);
  ASSERT_TRUE(r.IsUsable()) << r.message;
  ASSERT_TRUE(r.rig.has_value());
  const PoseDifference d = Difference(r.rig->right_from_left(), right_from_left);
  // Absolute sanity (the thesis's stereo tolerance is ±0.16 mm); the real check is against the
  // solver's own covariance below.
  EXPECT_LT(d.translation_m, 5e-5);  // 0.05 mm
  EXPECT_LT(d.rotation_rad, RadFromDeg(0.02));
  ASSERT_EQ(r.extrinsic_std.size(), 6u);
  const Eigen::Vector3d r_err =
      r.rig->right_from_left().RotationVector() - right_from_left.RotationVector();
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(r.extrinsic_std[i], 0.0);
    EXPECT_LT(std::abs(r_err[i]), 4.5 * r.extrinsic_std[i]) << "rotation axis " << i;
  }
  const Eigen::Vector3d t_err =
      r.rig->right_from_left().translation() - right_from_left.translation();
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(r.extrinsic_std[3 + i], 0.0);
    EXPECT_LT(std::abs(t_err[i]), 4.5 * r.extrinsic_std[3 + i]) << "axis " << i;
  }
  // The joint solve's intrinsic standard deviations: fx, fy, cx, cy, k1, k2 within 4.5 sigma.
  ASSERT_EQ(r.left_parameter_std.size(), 10u);
  ASSERT_EQ(r.right_parameter_std.size(), 10u);
  for (const bool is_left : {true, false}) {
    const std::vector<double> truth = (is_left ? left : right).Parameters();
    const std::vector<double> estimate = (is_left ? r.rig->left() : r.rig->right()).Parameters();
    const std::vector<double>& std_dev = is_left ? r.left_parameter_std : r.right_parameter_std;
    EXPECT_EQ(std_dev[4], 0.0);  // skew is fixed
    for (const int i : {0, 1, 2, 3, 5, 6}) {
      EXPECT_GT(std_dev[i], 0.0) << "parameter " << i;
      EXPECT_LT(std::abs(estimate[i] - truth[i]), 4.5 * std_dev[i])
          << (is_left ? "left" : "right") << " parameter " << i;
    }
  }
  EXPECT_NEAR(r.mean_error_left_px, kSigmaPx * std::sqrt(kPi / 2.0), 0.15 * kSigmaPx);
  EXPECT_NEAR(r.mean_error_right_px, kSigmaPx * std::sqrt(kPi / 2.0), 0.15 * kSigmaPx);
  // Eq. 39: the rectified vertical offsets are pure detection noise (|N(0, sqrt(2) sigma)|).
  EXPECT_LT(r.rectification_error_px, 2.0 * kSigmaPx);
  EXPECT_GE(r.best_single_view, 0);
  EXPECT_LE(r.rectification_error_px, r.best_single_view_rectification_error_px);
  std::cout << "stereo: |dt| = " << MmFromM(d.translation_m)
            << " mm, |dR| = " << DegFromRad(d.rotation_rad) << " deg, Eq. 39 joint "
            << r.rectification_error_px << " px vs best single view (Eq. 40) "
            << r.best_single_view_rectification_error_px << " px\n";
}

// The covariance's degrees of freedom count only the placements that entered the solve: unusable
// placements (no marks) change nothing, so the reported sigmas equal those without them (a dof
// that counted every view inflates them here by 2.1 %).
TEST(StereoCalibration, UnusedViewsDoNotChangeTheReportedUncertainty) {
  const auto plate = PlatePoints();
  const CameraModel left = TrueLeft();
  const CameraModel right = TrueRight();
  const Pose right_from_left = TrueRightFromLeft();
  std::mt19937_64 rng(15);
  std::vector<PlateObservation> left_views;
  std::vector<PlateObservation> right_views;
  for (const Pose& left_from_plate : PlatePoses(8, 6)) {
    left_views.push_back(Observe(left, left_from_plate, plate, kSigmaPx, rng));
    right_views.push_back(Observe(right, right_from_left * left_from_plate, plate, kSigmaPx, rng));
  }
  const StereoCalibrationResult base = CalibrateStereo(2560, 2048, plate, left_views, right_views);
  ASSERT_TRUE(base.IsUsable()) << base.message;
  left_views.resize(left_views.size() + 10);  // ten placements where the plate was not found
  right_views.resize(right_views.size() + 10);
  const StereoCalibrationResult padded =
      CalibrateStereo(2560, 2048, plate, left_views, right_views);
  ASSERT_TRUE(padded.IsUsable()) << padded.message;
  ASSERT_EQ(base.extrinsic_std.size(), 6u);
  ASSERT_EQ(padded.extrinsic_std.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_GT(base.extrinsic_std[i], 0.0);
    EXPECT_NEAR(padded.extrinsic_std[i] / base.extrinsic_std[i], 1.0, 1e-4) << "extrinsic " << i;
  }
  ASSERT_EQ(padded.left_parameter_std.size(), 10u);
  EXPECT_NEAR(padded.left_parameter_std[0] / base.left_parameter_std[0], 1.0, 1e-4);
}

TEST(StereoCalibration, MismatchedViewListsAreRejected) {
  const auto plate = PlatePoints();
  const StereoCalibrationResult r = CalibrateStereo(
      2560, 2048, plate, std::vector<PlateObservation>(5), std::vector<PlateObservation>(4));
  EXPECT_EQ(r.status, CalibrationStatus::kInvalidInput);
  EXPECT_NE(r.message.find("differ in length"), std::string::npos);
}

}  // namespace
}  // namespace waymark::calibration
