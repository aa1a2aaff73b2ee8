// SPDX-License-Identifier: GPL-3.0-or-later
// The hand-eye experiment at small size (projected points, few poses, 3 × 3 or 4 × 4 grid): the
// drift study (thesis 5.7.3, Table 36) of the static four-FPM-marker plate against ground truth,
// the calibration-plate variant (--drift-object plate), and the bad options. The assertions on
// the drift itself are on the true-rig reference row (its numbers are those from before the
// estimated rig existed); the end-to-end row (stereo calibration estimated from rendered views)
// has a test of its own.

#include "tests/experiments/handeye_experiment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

namespace waymark::experiments {
namespace {

HandEyeExperimentOptions Small(bool perfect, int grid,
                               std::vector<StereoSource> stereo = {StereoSource::kTrueRig}) {
  HandEyeExperimentOptions o;
  o.stereo = std::move(stereo);
  o.study = HandEyeStudy::kDrift;
  o.images = ObservationMode::kProjected;
  o.perfect_robot = {perfect};
  o.seeds = {2};
  o.width_px = 2560;  // full resolution: projected points cost nothing to "render"
  o.height_px = 2048;
  o.drift_calibration_poses = 10;
  o.drift_rows = grid;
  o.drift_cols = grid;
  return o;
}

const char* kKeys[6] = {"x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg"};

// Noise of one FPM marker pose at 0.05 px per layout point, 450 mm away (114 mm baseline,
// 2500 px focal length): stereo depth 0.05 mm per point, so the marker's z scatters by
// 0.05 / sqrt(5) = 0.022 mm (x, y far less) and its tilt (alpha, beta) by 0.05 mm over the
// corner sub-markers' ±18 mm lever (0.3 S), 0.05 / (2 · 18) rad = 0.08°; gamma far less.
// Bounds: ranges of up to 16 samples within 6 sigma (0.15 mm, 0.5°), means within about
// 4 sigma of the mean plus the 10-pose hand-eye's constant offset (0.1 mm, 0.1°).
constexpr double kRangeMm = 0.15;
constexpr double kRangeDeg = 0.5;
constexpr double kMeanMm = 0.1;
constexpr double kMeanDeg = 0.1;

TEST(HandEyeExperimentDrift, PerfectRobotSeesTheStaticFpmMarkersWhereTheyAre) {
  const ExperimentReport report = RunHandEyeExperiment(Small(true, 3));
  const nlohmann::json j = nlohmann::json::parse(report.json);
  EXPECT_EQ(j.at("drift_object"), "fpm");
  const nlohmann::json& row = j.at("drift").at(0);
  ASSERT_EQ(row.at("calibration_status"), "ok") << report.markdown;
  EXPECT_EQ(row.at("grid").at("points_used"), 9) << report.markdown;
  EXPECT_NE(std::string(row.at("observed_object")).find("Fiducial Propeller"), std::string::npos);
  EXPECT_NE(report.markdown.find("Measured base_from_marker A"), std::string::npos);
  // Marker A (Table 36): base_from_flange_reported · flange_from_camera · camera_from_marker
  // stays on the true base_from_marker within the noise.
  for (int k = 0; k < 6; ++k) {
    const bool mm = k < 3;
    EXPECT_LT(double(row.at("measured").at(kKeys[k]).at("range")), mm ? kRangeMm : kRangeDeg)
        << kKeys[k];
    EXPECT_LT(std::abs(double(row.at("mean_minus_truth_mm_deg").at(k))), mm ? kMeanMm : kMeanDeg)
        << kKeys[k];
    // Without robot errors the robot's share is zero.
    EXPECT_LT(double(row.at("robot_share").at(kKeys[k]).at("range")), 1e-6) << kKeys[k];
  }
  // All four markers (70 mm apart: a swapped id or a wrong chain is off by centimetres).
  const nlohmann::json& targets = row.at("targets");
  ASSERT_EQ(targets.size(), 4u);
  for (const nlohmann::json& t : targets) {
    EXPECT_EQ(t.at("points_seen"), 9) << t.at("name");
    for (int k = 0; k < 6; ++k) {
      const bool mm = k < 3;
      EXPECT_LT(double(t.at("range_mm_deg").at(k)), mm ? kRangeMm : kRangeDeg) << t.at("name");
      EXPECT_LT(std::abs(double(t.at("mean_minus_truth_mm_deg").at(k))), mm ? kMeanMm : kMeanDeg)
          << t.at("name") << " " << kKeys[k];
    }
  }
}

TEST(HandEyeExperimentDrift, DefaultRobotMakesTheStaticMarkerDriftNearlyLinearly) {
  const ExperimentReport report = RunHandEyeExperiment(Small(false, 4));
  const nlohmann::json j = nlohmann::json::parse(report.json);
  const nlohmann::json& row = j.at("drift").at(0);
  ASSERT_EQ(row.at("calibration_status"), "ok") << report.markdown;
  EXPECT_EQ(row.at("grid").at("points_used"), 16) << report.markdown;
  // The robot's error moves the static marker in the base frame by tenths of a millimetre over
  // a 60 mm grid (seed 2), far above the 0.02 mm noise.
  double largest = 0.0;
  for (int k = 0; k < 3; ++k) {
    largest = std::max(largest, double(row.at("robot_share").at(kKeys[k]).at("range")));
  }
  EXPECT_GT(largest, 0.3);
  // The measured marker drifts as the robot's share predicts: they differ by the noise and by
  // the hand-eye's rotation error turning the flange's offsets (at most X error [rad] times
  // the grid diagonal, 60 mm · sqrt 2).
  const double x_error_rad = double(row.at("x_error_deg")) * M_PI / 180.0;
  const double bound_mm = kRangeMm + x_error_rad * 60.0 * std::sqrt(2.0);
  for (int k = 0; k < 3; ++k) {
    const double measured = row.at("measured").at(kKeys[k]).at("range");
    const double robot = row.at("robot_share").at(kKeys[k]).at("range");
    EXPECT_LT(std::abs(measured - robot), bound_mm) << kKeys[k];
    // Near-linear (thesis 5.7.3): the robot's share is noise-free, so this is the model's own
    // linearity.
    EXPECT_LT(double(row.at("robot_share").at(kKeys[k]).at("nonlinearity")), 0.25) << kKeys[k];
  }
}

TEST(HandEyeExperimentDrift, PlateVariantStillObservesTheCalibrationPlate) {
  HandEyeExperimentOptions o = Small(true, 3);
  o.drift_object = DriftObject::kPlate;
  const ExperimentReport report = RunHandEyeExperiment(o);
  const nlohmann::json j = nlohmann::json::parse(report.json);
  EXPECT_EQ(j.at("drift_object"), "plate");
  const nlohmann::json& row = j.at("drift").at(0);
  ASSERT_EQ(row.at("calibration_status"), "ok") << report.markdown;
  EXPECT_EQ(row.at("grid").at("points_used"), 9);
  EXPECT_NE(std::string(row.at("observed_object")).find("calibration plate"), std::string::npos);
  EXPECT_FALSE(row.contains("targets"));
  // Plate pose noise at 0.05 px: about 0.01 mm and 0.02° (many marks); bounds 0.1 mm / 0.1°.
  for (int k = 0; k < 6; ++k) {
    EXPECT_LT(double(row.at("measured").at(kKeys[k]).at("range")), 0.1) << kKeys[k];
    EXPECT_LT(std::abs(double(row.at("mean_minus_truth_mm_deg").at(k))), 0.1) << kKeys[k];
  }
}

// End to end (the default): the stereo rig calibrated from rendered views (640 x 512 keeps the
// rendering cheap; the projected marks keep 0.05 px), then the hand-eye and the markers measured
// with it. The estimated rig's own error moves the measured markers: a baseline error db scales
// depths at 450 mm by db / 114 mm, a rotation error dr tilts the rays by dr; the hand-eye, solved
// with the same rig, absorbs part of both. Bound: the noise bound above plus both effects.
TEST(HandEyeExperimentDrift, EndToEndRowMeasuresWithTheEstimatedStereoCalibration) {
  HandEyeExperimentOptions o = Small(true, 3, {StereoSource::kEstimated, StereoSource::kTrueRig});
  o.width_px = 640;
  o.height_px = 512;
  const ExperimentReport report = RunHandEyeExperiment(o);
  const nlohmann::json j = nlohmann::json::parse(report.json);
  ASSERT_EQ(j.at("drift").size(), 2u);
  const nlohmann::json& row = j.at("drift").at(0);
  const nlohmann::json& stereo = row.at("stereo_calibration");
  EXPECT_EQ(stereo.at("source"), "estimated");
  EXPECT_EQ(j.at("drift").at(1).at("stereo_calibration").at("source"), "true rig (reference)");
  EXPECT_GE(int(stereo.at("views_detected")), 15) << stereo.dump();
  // 640 x 512, 20 views: right_from_left within 0.5 mm / 0.05 deg (calibrate_contract.sh).
  const double db_mm = stereo.at("right_from_left_error_mm");
  const double dr_deg = stereo.at("right_from_left_error_deg");
  EXPECT_LT(db_mm, 0.5) << stereo.dump();
  EXPECT_LT(dr_deg, 0.05) << stereo.dump();
  ASSERT_EQ(row.at("calibration_status"), "ok") << report.markdown;
  EXPECT_EQ(row.at("grid").at("points_used"), 9) << report.markdown;
  const double bound_mm = kMeanMm + 450.0 * db_mm / 114.0 + 450.0 * dr_deg * M_PI / 180.0;
  std::cout << "end to end: right_from_left error " << db_mm << " mm / " << dr_deg
            << " deg; mean minus truth " << row.at("mean_minus_truth_mm_deg").dump() << "; bound "
            << bound_mm << " mm\n";
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(std::abs(double(row.at("mean_minus_truth_mm_deg").at(k))), bound_mm) << kKeys[k];
  }
}

TEST(HandEyeExperimentBadInput, EveryBadOptionIsNamed) {
  HandEyeExperimentOptions o;
  o.drift_rows = 1;
  o.seeds = {};
  o.drift_spacing_m = 0.0;
  o.drift_marker_spacing_m = 0.05;  // 60 mm markers would overlap
  o.stereo = {};
  o.stereo_views = 3;
  try {
    RunHandEyeExperiment(o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("drift_rows"), std::string::npos) << m;
    EXPECT_NE(m.find("seeds"), std::string::npos) << m;
    EXPECT_NE(m.find("drift_spacing_m"), std::string::npos) << m;
    EXPECT_NE(m.find("drift_marker_spacing_m"), std::string::npos) << m;
    EXPECT_NE(m.find("stereo: empty"), std::string::npos) << m;
    EXPECT_NE(m.find("stereo_views"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace waymark::experiments
