// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Experiment `stereo-accuracy` (thesis 5.2–5.3) on the simulator: the stereo calibration from
// rendered plate views and the thesis's accuracy checks, with the ground-truth errors the thesis
// could not measure beside the uncertainties the calibration reports.
//
// 1. Calibration (5.2): `views` placements of the circle-mark plate, the first third moved and
//    spun in a plane facing the cameras, the rest also tilted (up to max_tilt_deg), every one
//    fully inside both images. Detection (DetectCirclePlate), CalibrateStereo, then
//    `perspective_iterations` rounds of perspective correction of the mark centres
//    (CorrectMarkCentres with the calibrated cameras and plate poses) and recalibration.
// 2. Checks (5.3) with the calibrated rig:
//    - Table 8 (5.2): on the same static grabs, each camera alone: plate pose by PnP of its own
//      perspective-corrected marks with its calibrated intrinsics, P0..P3 in the plate plane of
//      that pose, the four distances (mean over the grabs), Eq. 96–97 tolerance and verdict.
//    - Table 10: `static_measurements` grabs of one static plate (new sensor noise each grab):
//      range and tol of the X, Y, Z coordinates of P0..P3 (left camera frame).
//    - Figure 77 / Eq. 98–99: `placements` random placements of the plate in one plane (moved and
//      spun, 450 mm from the left camera): the distances P0/P1, P2/P3, P0/P2, P1/P3 (112.5 mm
//      nominal) and tol_XY worst and best case.
//    - Figure 79: every triangulated mark of every placement against one best-fit plane: tol_Z.
//    - Eq. 100–101: tol_Stereo worst and best case.
//    - Table 7 (mean calibration error per camera) and Eq. 39/40 (rectification error).
// 3. Ground truth: fx, fy, cx, cy, k1..p2, the distortion's effect in pixels, right_from_left
//    translation and rotation errors, each beside its reported standard deviation (within 3σ?);
//    the true 3D error of the triangulated marks and of P0..P3.
//
// How P0..P3 are measured. P0..P3 are the outer corners of the plate's frame; the detector finds
// them only to pixel accuracy, so they are not triangulated directly. Each measurement
// triangulates the (perspective-corrected) marks, fits a plane through them, fits a plane
// homography from the nominal mark positions (plate frame) to the triangulated marks in that
// plane, and maps the nominal P0..P3 through it. The distances therefore measure the scale and
// shape of the reconstruction over the plate, extrapolated 18.75 mm beyond the outer marks (for the
// 7 x 7 / 12.5 mm plate). The simulated frame is one printed part, so the true P0..P3 distances
// are exactly the nominal 112.5 mm; the marks carry the manufacturing tolerance (as built).

#include <cstdint>
#include <string>
#include <vector>

#include "engine/calibration/camera_calibration.h"
#include "engine/calibration/plate.h"
#include "engine/calibration/plate_detection.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/handeye_experiment.h"  // ExperimentReport

namespace waymark::experiments {

struct StereoAccuracyOptions {
  sim::Scenario scenario = sim::DefaultScenario();  // rig, noise, rendering; workstation replaced
  int views = 60;                    // calibration placements (first third flat, rest tilted)
  int static_measurements = 70;      // grabs of the static plate (Table 10)
  int placements = 70;               // random placements in a plane (Figure 77, 79)
  double max_tilt_deg = 30.0;        // tilt of the tilted calibration views, degrees
  double working_distance_m = 0.45;  // distance of the measurement plane from the left camera, m
  int perspective_iterations = 2;    // correction + recalibration rounds (0: ellipse centres only)
  std::uint64_t seed = 1;            // placements (the scenario's seed drives noise and the plate)

  std::vector<std::string> Validate() const;
};

// One calibration parameter against ground truth.
struct ParameterCheck {
  std::string name;  // "left.fx", "right_from_left.tx", ...
  std::string unit;  // "px", "mm", "deg", "" (distortion coefficients)
  double truth = 0.0;
  double estimate = 0.0;
  double error = 0.0;    // estimate - truth
  double std_dev = 0.0;  // reported by the solver (0: not reported)
  bool within_3_sigma = false;
};

// Statistics of one quantity over repeated measurements (mm).
struct MeasurementStats {
  std::string name;
  int count = 0;
  double mean = 0.0;
  double std_dev = 0.0;
  double min = 0.0;
  double max = 0.0;
  double range = 0.0;
  double tol = 0.0;    // ThesisTol(std_dev): ± half-width at Cm = 1.67
  double truth = 0.0;  // true value where one exists (distances)
};

// Table 8: monocular measurement in the calibration plane, one camera, over the static grabs.
// Each grab: PnP of the ellipse centres, perspective correction with that pose, PnP again
// (PlatePoseFromMono); every corrected mark's ray intersected with the plate plane of the pose; a
// plane homography from the nominal marks to those points maps the nominal P0..P3 (a rigid pose
// alone would give exactly the nominal distances).
struct MonoPlaneMeasurement {
  std::string camera;                       // "c1" (left), "c2" (right)
  int used = 0;                             // static grabs measured
  std::vector<MeasurementStats> distances;  // P0/P1, P2/P3, P0/P2, P1/P3 (mean over the grabs)
  double err_calib_px = 0.0;                // Table 7 mean calibration error of this camera
  int active_area_px = 0;                   // image height (the thesis's 2048)
  double fov_mm = 0.0;                      // image height at the working distance (fy calibrated)
  double err_meas_mm = 0.0;                 // Eq. 96: fov / active area * err_calib
  double tolerance_mm = 0.0;                // Eq. 97: ± (mtol + 2 err_meas)
  double max_abs_deviation_mm = 0.0;        // max |nominal - mean| over the four distances
  bool within_tolerance = false;
};

struct StereoAccuracyResult {
  bool ok = false;
  std::string message;
  int width_px = 0;
  int height_px = 0;
  std::uint64_t seed = 0;

  // Calibration.
  int views_rendered = 0;
  int views_detected = 0;                   // plate found in both images
  std::vector<std::string> rejected_views;  // "view 12: left image: ..."
  double mean_error_left_px = 0.0;          // Table 7
  double mean_error_right_px = 0.0;
  double rms_px = 0.0;
  double rectification_error_px = 0.0;                   // Eq. 39, joint solution
  double best_single_view_rectification_error_px = 0.0;  // Eq. 40
  double rectification_error_truth_px = 0.0;           // Eq. 39 with the TRUE rig, same detections
  std::vector<double> left_from_right_xyz_mm_abg_deg;  // Table 9, ours
  std::vector<double> left_from_right_truth_xyz_mm_abg_deg;

  // Ground truth.
  std::vector<ParameterCheck> parameters;
  double fx_left_error_percent = 0.0;
  double fy_left_error_percent = 0.0;
  double fx_right_error_percent = 0.0;
  double fy_right_error_percent = 0.0;
  double distortion_rms_left_px = 0.0;  // effect of the distortion error over the image
  double distortion_max_left_px = 0.0;
  double distortion_rms_right_px = 0.0;
  double distortion_max_right_px = 0.0;
  double right_from_left_translation_error_mm = 0.0;
  double right_from_left_rotation_error_deg = 0.0;

  // Table 8 (static plate, each camera alone): c1, c2.
  std::vector<MonoPlaneMeasurement> table8;

  // Table 10 (static plate): P0..P3 coordinates (worst point per axis) and the distances.
  int static_used = 0;
  std::vector<MeasurementStats> static_axes;       // X, Y, Z (max range / tol over P0..P3)
  std::vector<MeasurementStats> static_distances;  // P0/P1, P2/P3, P0/P2, P1/P3

  // Figure 77 (placements in a plane).
  int placements_used = 0;
  std::vector<std::string> rejected_measurements;
  std::vector<MeasurementStats> distances;  // P0/P1, P2/P3, P0/P2, P1/P3
  double max_abs_mean_deviation_mm = 0.0;   // max |112.5 - mean|
  double distance_tol_mm = 0.0;             // ± (max over the four distances)
  double manufacturer_tol_mm = 0.0;         // ± between two plate features
  double tol_xy_worst_mm = 0.0;             // Eq. 98
  double tol_xy_best_mm = 0.0;              // Eq. 99
  // Figure 79.
  int plane_points = 0;
  double plane_range_mm = 0.0;
  double tol_z_mm = 0.0;
  double tol_stereo_worst_mm = 0.0;  // Eq. 100
  double tol_stereo_best_mm = 0.0;   // Eq. 101
  // Truth the thesis could not see: triangulated marks and P0..P3 against their true positions
  // in the left camera frame, over all placements.
  double mark_error_rms_mm = 0.0;
  double mark_error_max_mm = 0.0;
  std::vector<double> mark_error_mean_xyz_mm;  // bias
  double corner_error_rms_mm = 0.0;
  double corner_error_max_mm = 0.0;
  double distance_error_rms_mm = 0.0;  // measured distance - true distance

  // Wall-clock seconds.
  double render_s = 0.0;
  double detect_s = 0.0;
  double calibrate_s = 0.0;
};

// Throws std::invalid_argument listing every problem of the options.
StereoAccuracyResult RunStereoAccuracyExperiment(const StereoAccuracyOptions& options);

// Pieces shared with tests/bench/stereo_calibration_bench.cc (the same simulated views).
// The scenario reduced to its first calibration plate lying on the table (world_from_plate =
// WorldFromPlate()), no parts; `plate` is the matching CirclePlate description.
struct PlateScene {
  sim::Scenario scenario;
  sim::PatternPlacement placement;
  calibration::CirclePlate plate;
};
PlateScene MakePlateScene(const sim::Scenario& scenario);
Pose WorldFromPlate();
// The calibration placements (left_from_plate): a third flat, the rest tilted, all fully in view.
std::vector<Pose> CalibrationPlacements(const StereoAccuracyOptions& options);
// CalibrateStereo on the detections, then `iterations` rounds of CorrectMarkCentres with the
// calibrated cameras and plate poses and recalibration. left[i], right[i]: one placement.
calibration::StereoCalibrationResult CalibrateWithPerspectiveCorrection(
    int width, int height, const calibration::CirclePlate& plate,
    std::vector<calibration::PlateDetection>& left, std::vector<calibration::PlateDetection>& right,
    int iterations);
// Effect of a distortion error in pixels over a 21 x 17 grid of the image: the true and the
// estimated distortion applied to the same undistorted point, scaled by the true focal lengths.
void DistortionEffect(const CameraModel& truth, const CameraModel& estimate, double& rms_px,
                      double& max_px);

std::string StereoAccuracyJson(const StereoAccuracyResult& result);
std::string StereoAccuracyMarkdown(const StereoAccuracyResult& result);
ExperimentReport StereoAccuracyReport(const StereoAccuracyResult& result);

}  // namespace waymark::experiments
