// SPDX-License-Identifier: GPL-3.0-or-later
// The stereo-accuracy experiment (thesis 5.2–5.3) at a small size: 1280 x 1024 with 10 µm pixels
// (the thesis cameras' field of view at half the resolution), 12 calibration views, 4 static
// grabs and 6 placements in a plane. Checks that the pipeline runs end to end and that its
// numbers agree with the ground truth and with the uncertainties it reports; the full-size run
// lives in `waymark-cli experiment stereo-accuracy`.

#include "tests/experiments/stereo_accuracy_experiment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "engine/camera/stereo_rig.h"
#include "engine/core/units.h"

namespace waymark::experiments {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
namespace {

StereoAccuracyOptions SmallOptions() {
  StereoAccuracyOptions options;
  sim::SetResolution(options.scenario, 1280, 1024);
  options.views = 12;
  options.static_measurements = 4;
  options.placements = 6;
  options.seed = 3;
  options.scenario.seed = 3;
  return options;
}

// Calibration against the truth and the uncertainties it reports.
void CheckCalibration(const StereoAccuracyResult& r) {
  EXPECT_EQ(r.views_rendered, 12);
  EXPECT_EQ(r.views_detected, 12);  // every placement is fully inside both images
  // HALCON's criterion the thesis uses (Table 7): mean calibration error below 0.1 px.
  EXPECT_LT(r.mean_error_left_px, 0.1);
  EXPECT_LT(r.mean_error_right_px, 0.1);
  // Eq. 39 of the calibrated rig stays near the noise floor the true rig gives on the same
  // detections (the joint solve fits the noise a little, so it may even be lower).
  EXPECT_LT(r.rectification_error_px, 1.25 * r.rectification_error_truth_px);
  EXPECT_LT(r.rectification_error_px, 0.1);
  // Every estimated parameter within 4 reported sigma of the truth (24 parameters: a correct
  // covariance fails this with probability ~0.2 %; a biased solve or an overconfident one fails).
  EXPECT_EQ(r.parameters.size(), 24u);
  for (const ParameterCheck& p : r.parameters) {
    EXPECT_GT(p.std_dev, 0.0) << p.name;
    EXPECT_LT(std::abs(p.error), 4.0 * p.std_dev)
        << p.name << ": truth " << p.truth << ", ours " << p.estimate;
  }
}

// The thesis's figures (no truth of their own) against the true 3D errors.
void CheckThesisFigures(const StereoAccuracyResult& r) {
  EXPECT_EQ(r.static_used, 4);
  EXPECT_EQ(r.placements_used, 6);
  EXPECT_EQ(r.distances.size(), 4u);
  EXPECT_EQ(r.static_axes.size(), 3u);
  // The plate's frame is one printed part: its true corner distances are the nominal 112.5 mm.
  for (const MeasurementStats& d : r.distances) EXPECT_DOUBLE_EQ(d.truth, 112.5);
  // Figure 79 against Eq. 39: both see the same detection noise. Eq. 39's mean |dv| gives the
  // noise of a rectified coordinate difference, sigma = e * sqrt(pi / 2); through Eq. 42 the depth
  // noise of one triangulated mark is z^2 / (B f) * sigma, the spread Figure 79 should show
  // (the plate is frontal, so the plane normal is the depth). Within a factor of 2 either way:
  // the calibration views (Eq. 39) include tilted, defocused ones.
  const sim::Scenario s = SmallOptions().scenario;
  const StereoRig true_rig(s.rig.left.Model(), s.rig.right.Model(), s.right_from_left());
  const double sigma_d_px = r.rectification_error_truth_px * std::sqrt(kPi / 2.0);
  const double sigma_z_mm = 1000.0 * true_rig.DepthResolutionM(0.45, sigma_d_px);
  EXPECT_GT(r.tol_z_mm / 5.01, 0.5 * sigma_z_mm);
  EXPECT_LT(r.tol_z_mm / 5.01, 2.0 * sigma_z_mm);
  // The true triangulation error is what the depth resolution predicts for a disparity error of
  // at most 0.1 px at this size (Eq. 42), not more.
  EXPECT_LT(r.mark_error_rms_mm, 1000.0 * true_rig.DepthResolutionM(0.45, 0.1));
  // Figure 77: the distances P0..P3 are true to the plate's manufacturing tolerance (±0.03 mm).
  EXPECT_LT(r.distance_error_rms_mm, 0.03);
  // Eq. 98 / 99 take full widths: (max deviation + mtol + tol) / 2 and tol / 2 in half-widths.
  EXPECT_NEAR(r.tol_xy_worst_mm,
              (r.max_abs_mean_deviation_mm + r.manufacturer_tol_mm + r.distance_tol_mm) / 2.0,
              1e-12);
  EXPECT_NEAR(r.tol_xy_best_mm, r.distance_tol_mm / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.manufacturer_tol_mm, 0.03);
  // Table 10: a static plate repeats far better than the placements in the plane vary.
  for (const MeasurementStats& axis : r.static_axes) EXPECT_LT(axis.range, 0.05) << axis.name;
}

// Table 8: each camera alone on the static plate. The frame's true P0..P3 distances are the
// nominal 112.5 mm. Bound from the noise at this size: the per-coordinate detection noise
// sigma_px = err_calib / sqrt(pi / 2) (mean of a 2D Gaussian norm), in the plate plane
// sigma_px * FOV / ActiveArea (Eq. 96); an extrapolated corner distance from the 7 x 7 marks
// carries at most that (about 0.7 of it for an affine fit), averaged over the grabs; the marks'
// as-built offsets (uniform in a disc of radius mtol / 2, sigma mtol / 4 per axis) are the same in
// every grab. 4 sigma of both.
void CheckTable8(const StereoAccuracyResult& r) {
  ASSERT_EQ(r.table8.size(), 2u);
  for (const MonoPlaneMeasurement& t : r.table8) {
    EXPECT_EQ(t.used, 4) << t.camera;
    ASSERT_EQ(t.distances.size(), 4u) << t.camera;
    EXPECT_EQ(t.active_area_px, 1024);
    EXPECT_NEAR(t.err_meas_mm, t.fov_mm / t.active_area_px * t.err_calib_px, 1e-12);
    EXPECT_NEAR(t.tolerance_mm, 0.03 + 2.0 * t.err_meas_mm, 1e-12);
    const double sigma_plane_mm =
        t.err_calib_px / std::sqrt(kPi / 2.0) * t.fov_mm / t.active_area_px;
    const double sigma_mfg_mm = 0.03 / 4.0;
    const double bound_mm =
        4.0 * std::sqrt(sigma_plane_mm * sigma_plane_mm / t.used + sigma_mfg_mm * sigma_mfg_mm);
    for (const MeasurementStats& d : t.distances) {
      EXPECT_DOUBLE_EQ(d.truth, 112.5);
      EXPECT_LT(std::abs(d.mean - d.truth), bound_mm) << t.camera << " " << d.name;
    }
    // The thesis's verdict (Eq. 97) follows.
    EXPECT_TRUE(t.within_tolerance) << t.camera << ": max deviation " << t.max_abs_deviation_mm
                                    << " mm, tolerance ±" << t.tolerance_mm << " mm";
  }
}

void CheckReport(const StereoAccuracyResult& r) {
  const nlohmann::json j = nlohmann::json::parse(StereoAccuracyJson(r));
  EXPECT_EQ(j["experiment"], "stereo-accuracy");
  EXPECT_DOUBLE_EQ(j["calibration"]["table7_mean_error_px"]["thesis"].get<double>(), 0.0968);
  EXPECT_DOUBLE_EQ(j["calibration"]["table7_mean_error_px"]["left"].get<double>(),
                   r.mean_error_left_px);
  EXPECT_DOUBLE_EQ(j["eq98_101"]["tol_stereo_worst_mm"]["ours"].get<double>(),
                   r.tol_stereo_worst_mm);
  EXPECT_DOUBLE_EQ(j["eq98_101"]["tol_stereo_worst_mm"]["thesis"].get<double>(), 0.17);
  EXPECT_EQ(j["ground_truth"]["parameters"].size(), 24u);
  EXPECT_EQ(j["figure77_distances"]["distances"].size(), 4u);
  ASSERT_EQ(j["table8_mono_static"]["cameras"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["table8_mono_static"]["cameras"][1]["thesis_mm"][3].get<double>(), 112.543);
  EXPECT_DOUBLE_EQ(j["table8_mono_static"]["cameras"][0]["distances"][0]["mean_mm"].get<double>(),
                   r.table8[0].distances[0].mean);
  const std::string md = StereoAccuracyMarkdown(r);
  EXPECT_NE(md.find("Table 8"), std::string::npos);
  EXPECT_NE(md.find("Eq. 100 tol_Stereo_w"), std::string::npos);
  EXPECT_NE(md.find("| left.fx [px] |"), std::string::npos);
}

// One run (rendering is the cost), three groups of checks.
TEST(StereoAccuracyExperiment, SmallRunAgreesWithGroundTruthAndReportsTheThesisTables) {
  const StereoAccuracyResult r = RunStereoAccuracyExperiment(SmallOptions());
  std::cout << StereoAccuracyMarkdown(r);
  ASSERT_TRUE(r.ok) << r.message;
  CheckCalibration(r);
  CheckThesisFigures(r);
  CheckTable8(r);
  CheckReport(r);
}

TEST(StereoAccuracyExperiment, BadOptionsNameTheirField) {
  StereoAccuracyOptions options = SmallOptions();
  options.views = 2;
  options.placements = 1;
  options.max_tilt_deg = 80.0;
  const std::vector<std::string> problems = options.Validate();
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_EQ(problems[0].rfind("views:", 0), 0u) << problems[0];
  EXPECT_EQ(problems[1].rfind("placements:", 0), 0u) << problems[1];
  EXPECT_EQ(problems[2].rfind("max_tilt_deg:", 0), 0u) << problems[2];
  EXPECT_THROW(RunStereoAccuracyExperiment(options), std::invalid_argument);

  StereoAccuracyOptions no_plate = SmallOptions();
  no_plate.scenario.workstation.patterns.clear();
  const std::vector<std::string> plate_problems = no_plate.Validate();
  ASSERT_EQ(plate_problems.size(), 1u);
  EXPECT_NE(plate_problems[0].find("calibration_plate"), std::string::npos);
}

}  // namespace
}  // namespace waymark::experiments
