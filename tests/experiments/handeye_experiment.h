// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Experiment `handeye` (thesis 5.7.2 and 5.7.3) on the simulator, with a perfect and with the
// default (erroneous) robot, for several pose counts and robots (seeds).
//  * chain study (5.7.2): the automatic hand-eye calibration; the thesis's Table 34
//    (X = flange_from_camera) and Table 35 (chain errors, Eq. 87) figures, and what the thesis
//    could not measure: the true error of X (and Z) against ground truth.
//  * drift study (5.7.3, Table 36): after a hand-eye calibration (from the calibration plate), a
//    static object is seen from a rows × cols grid of flange positions at constant orientation;
//    its pose in the robot base frame, base_from_flange_reported · flange_from_camera ·
//    camera_from_object, drifts over the grid. By default (DriftObject::kFpm) the object is the
//    thesis's static four-marker plate of Fiducial Propeller markers (ids 5..8 = A, B, F, G, 60 mm,
//    placed where the calibration plate lay, which is taken away), each marker's pose from
//    markers::DetectStereo with the FpmDetector; Table 36 is reported for marker A (the thesis's
//    ID5), the ranges of B, F and G beside it. The thesis's 170 mm spacing does not fit into the
//    stereo overlap at 450 mm over a 180 mm grid, so the markers are drift_marker_spacing_m
//    apart (70 mm by default). DriftObject::kPlate observes the calibration plate instead
//    (PlateDetection + PlatePoseFromStereo), as before real markers existed. The drift is
//    reported as Table 36 (mean, std, min, max, range of X, Y, Z, alpha, beta, gamma), with line
//    fits over the grid (line_fit.h) that show how linear it is, and against ground truth: the
//    true base_from_object and the drift a perfect hand-eye and perfect object pose would show
//    (the robot's share alone).
// Observations are either rendered and detected (the real pipeline) or, for fast multi-robot
// studies, the plate marks (or the FPM layout points, the sub-marker centres) projected through
// the true rig with Gaussian pixel noise (no rendering, no detector; labelled "projected").
// Either way the hand-eye calibration is workflows::HandEyeSession (RunLive with the simulated
// cameras, or with the projecting observer).
// End to end by default (StereoSource::kEstimated): the stereo rig is first calibrated from
// `stereo_views` rendered and detected plate views (CalibrateWithPerspectiveCorrection of the
// stereo-accuracy experiment), and the hand-eye and every measurement of the drift study use that
// estimated rig; the projected marks still come from the true cameras. StereoSource::kTrueRig
// gives the simulator's true rig instead: a reference row, labelled "true rig (reference)"; the
// figures below (before the estimated rig existed) are of that reference.
//
// Kinematic identification (issue 15, identify_kinematics, on by default): the session identifies
// 16 DH parameters with X and Z (kinematic_identification.h); rows give X's true error before
// (nominal kinematics) and after, X against the reachable X (the true X moved by the true joint-6
// DH errors, which no camera on the flange can see: the "unobservable" column is that floor),
// held-out loop errors and predictions of unseen poses. Measured (projected, 60 poses, default
// robot, true rig; `--tilt 10,50` for the wider tilts; 2026-12-17):
//   tilt 15-35 (default): X 0.350 / 1.122 / 0.466 mm -> 0.014 / 0.704 / 0.378 mm,
//     0.061 / 0.099 / 0.207 deg -> 0.014 / 0.017 / 0.028 deg (seeds 1-3);
//   tilt 10-50: X 0.343 / 1.071 / 0.516 mm -> 0.041 / 0.450 / 0.128 mm, 0.063 / 0.129 / 0.225 deg
//     -> 0.028 / 0.022 / 0.026 deg; against the reachable X 0.017 / 0.051 / 0.121 mm,
//     0.003 / 0.004 / 0.005 deg; unobservable floor 0.039 / 0.477 / 0.025 mm,
//     0.028 / 0.019 / 0.023 deg; held-out loop RMS 1.20 / 2.12 / 3.38 -> 0.19 / 0.21 / 0.21 mm;
//     unseen camera in the plate frame, mean 1.03 / 1.32 / 2.16 -> 0.028 / 0.015 / 0.053 mm.
//   With the estimated rig (tilt 10-50): X 0.236 / 0.581 / 0.132 mm, 0.029 / 0.026 / 0.023 deg.
// Measured end to end (issue 12; stereo calibration estimated from 20 rendered views, 2560 x 2048,
// seed 1: right_from_left off by 0.063 mm / 0.014°, fx by 1.09 / 1.40 px), projected marks: X error
// for 10 / 20 poses, perfect robot 0.231 / 0.228 mm, 0.0097 / 0.0084°; default robot
// 0.562 / 0.621 mm, 0.109 / 0.090° (the true-rig reference rows: 0.015 / 0.004 mm and
// 0.306 / 0.372 mm, as below). The stereo calibration's error, not the hand-eye, dominates X for
// a perfect robot. Drift (projected, perfect robot, seed 2, 10-pose hand-eye, 3 × 3 grid): marker
// A's mean minus truth 0.005 / -0.003 / -0.005 mm (reference 0.002 / -0.004 / 0.006 mm).
// Measured (session 2, on the true rig; robot model calibrated to Table 35, poses with a full
// roll turn, automatic refinement):
//  * rendered, 2560 × 2048, seed 1, X error for 10 / 20 / 60 poses: perfect robot 0.0043 /
//    0.0039 / 0.0035 mm, 0.0006 / 0.0002 / 0.0001°; default robot 0.295 / 0.366 / 0.343 mm,
//    0.095 / 0.082 / 0.064°; chain mean (60) 0.94 / 1.01 / 1.01 mm, 0.10 / 0.10 / 0.10°, max
//    2.21 / 2.60 / 2.26 mm, 0.23 / 0.21 / 0.25° (Table 35: 0.91 / 0.51 / 1.71 mm,
//    0.14 / 0.13 / 0.13°; max 3.03 / 1.43 / 4.97 mm, 0.55 / 0.45 / 0.58°).
//  * projected, seeds 1–6, median (max) X error, default robot: 10 poses 0.54 (1.32) mm /
//    0.137 (0.286)°, 20 poses 0.45 (1.09) mm / 0.124 (0.258)°, 60 poses 0.36 (1.12) mm /
//    0.097 (0.207)°; with --wrist-tilt (model-matched, an upper bound of what it gains)
//    0.24 / 0.21 / 0.22 mm, 0.029 / 0.022 / 0.020°.
//  * drift of FPM marker A (DriftObject::kFpm, 70 mm plate), rendered 2560 × 2048 and detected,
//    seed 1, 60-pose hand-eye, 10 × 10 grid of 20 mm (about 9 min with a parallel load):
//    marker A at all 100 points (B, G 98–99); default robot range 0.79 / 1.70 / 1.90 mm,
//    0.21 / 0.19 / 0.019°, std 0.18 / 0.41 / 0.43 mm, 0.043 / 0.034 / 0.004°, affine-fit residual
//    3–16 % of the range; robot share 0.88 / 1.61 / 1.81 mm, 0.17 / 0.12 / 0.014°; mean minus
//    truth 3.15 / -1.80 / 1.07 mm; perfect robot range 0.005 / 0.007 / 0.031 mm,
//    0.10 / 0.075 / 0.012°, mean minus truth below 0.004 mm / 0.003°.
//  * drift of FPM marker A (DriftObject::kFpm, 70 mm plate), projected, seeds 1–6, 60-pose
//    hand-eye, 10 × 10 grid of 20 mm: marker A seen at all 100 points for every seed; median
//    range 2.45 / 1.07 / 2.67 mm, 0.40 / 0.48 / 0.086° (Table 36: 6.50 / 3.83 / 3.63 mm,
//    0.52 / 0.75 / 0.10°); one 60 mm marker's tilt alone scatters by about 0.08° (1 sigma) at
//    0.05 px, so its alpha/beta ranges are mostly noise (robot share 0.03–0.17° / 0.12–0.57°).
//  * The drift figures below are of the calibration plate (DriftObject::kPlate, before markers):
//  * drift, rendered 2560 × 2048, seed 1, 60-pose hand-eye, 10 × 10 grid of 20 mm: range of the
//    measured plate pose 0.79 / 1.70 / 1.84 mm, 0.16 / 0.12 / 0.014°, std 0.18 / 0.41 / 0.42 mm,
//    0.041 / 0.028 / 0.004°; affine-fit residual 3–12 % of the range; the robot's share alone
//    0.88 / 1.61 / 1.74 mm, 0.17 / 0.12 / 0.014°; mean minus truth 3.1 / -1.8 / 1.0 mm.
//  * drift (projected, seeds 1–6, 20 mm grid), median range of the measured plate pose
//    2.4 / 1.08 / 2.59 mm, 0.16 / 0.31 / 0.05° (Table 36: 6.50 / 3.83 / 3.63 mm,
//    0.52 / 0.75 / 0.10°); affine-fit residual 3–12 % of the range (near-linear).

#include <cstdint>
#include <string>
#include <vector>

#include "engine/camera/stereo_rig.h"
#include "engine/workflows/hand_eye_session.h"
#include "tests/experiments/sim_cell.h"

namespace waymark::experiments {

enum class HandEyeStudy { kChain, kDrift, kBoth };
enum class ObservationMode { kRendered, kProjected };
enum class DriftObject { kFpm, kPlate };           // what the drift study observes over the grid
enum class StereoSource { kEstimated, kTrueRig };  // the stereo calibration the hand-eye is given
std::string ToString(StereoSource source);         // "estimated", "true rig (reference)"

struct HandEyeExperimentOptions {
  std::vector<int> pose_counts = {10, 20, 60};  // chain study: poses per calibration
  std::vector<bool> perfect_robot = {true, false};
  std::vector<std::uint64_t> seeds = {1};  // one simulated robot (and scene noise) per seed
  int width_px = 2560;
  int height_px = 2048;
  HandEyeStudy study = HandEyeStudy::kChain;
  ObservationMode images = ObservationMode::kRendered;
  double projected_noise_px = 0.05;       // projected mode: pixel noise of a mark centre (1 sigma)
  double max_roll_deg = 180.0;            // automatic poses: ± rotation about the optical axis
  double min_tilt_deg = 15.0;             // automatic poses: optical axis vs plate normal, deg
  double max_tilt_deg = 35.0;             // (wider tilts move the wrist joints more)
  bool estimate_wrist_axis_tilt = false;  // HandEyeOptions::estimate_wrist_axis_tilt
  bool identify_kinematics = true;        // HandEyeSessionOptions::identify_kinematics: rows
                                          // before / after the kinematic identification
  // The stereo calibration of every row: estimated from rendered views (end to end) and the true
  // rig as a labelled reference row.
  std::vector<StereoSource> stereo = {StereoSource::kEstimated, StereoSource::kTrueRig};
  int stereo_views = 20;  // kEstimated: rendered plate views of the stereo calibration
  // Drift study (Table 36).
  int drift_calibration_poses = 60;  // the hand-eye used for the drift (the thesis's 60 poses)
  int drift_rows = 10;               // grid of flange positions (Figure 126: 10 × 10)
  int drift_cols = 10;
  double drift_spacing_m = 0.02;  // grid pitch; the object stays in both images
  DriftObject drift_object = DriftObject::kFpm;
  double drift_marker_spacing_m = 0.07;  // FPM plate: distance of neighbouring marker centres

  std::vector<std::string> Validate() const;
};

struct ExperimentReport {
  std::string json;      // rows of the tables, mm and degrees
  std::string markdown;  // the same tables for the terminal
};

// The automatic hand-eye calibration of a plate cell (MakePlateCell) as the chain study runs it:
// HandEyeSession::RunLive from the cell's start pose with `poses` automatic poses, measured with
// `rig` (the estimated stereo calibration), rendered and detected or projected with
// `projected_noise_px` Gaussian noise, the default ± roll, the nominal hand-eye as the session's
// start. For other experiments that need a calibrated hand-eye (map-accuracy).
workflows::HandEyeSessionResult CalibrateCellHandEye(SimCell& cell, const StereoRig& rig,
                                                     ObservationMode mode, int poses,
                                                     std::uint64_t seed,
                                                     double projected_noise_px = 0.05);

// Throws std::invalid_argument listing every problem of `options`.
ExperimentReport RunHandEyeExperiment(const HandEyeExperimentOptions& options);

}  // namespace waymark::experiments
