// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Mono and stereo camera calibration from observations of a planar calibration plate
// (thesis 3.2.3, 3.2.6, 5.2–5.3).
//
// Mono: closed-form initialisation (OpenCV's planar-homography focal estimate + PnP per view),
// then one Ceres bundle adjustment of the intrinsics and every view's camera_from_plate with a
// robust (Huber) loss; per-view RMS; outlier views flagged with the reason; parameter covariance.
// Stereo: one joint Ceres problem over both cameras' intrinsics, right_from_left and the plate
// poses (instead of the thesis's single best view, Eq. 40), with Eq. 39/40 kept as metrics.
//
// Units: plate points in metres (plate frame, z = 0 for planar plates), pixels as in
// camera_model.h (raw, distorted, pixel centres at integers).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "engine/camera/camera_model.h"
#include "engine/camera/stereo_rig.h"
#include "engine/core/progress.h"
#include "engine/geometry/pose.h"

namespace waymark::calibration {

// The detected marks of one plate in one image.
struct PlateObservation {
  std::vector<int> point_ids;           // indices into the plate's point list
  std::vector<Eigen::Vector2d> pixels;  // raw pixels, one per id
};

struct CalibrationOptions {
  bool fix_skew = true;         // skew = 0 (true for all modern sensors)
  bool fix_k3 = false;          // estimate the 6th-order radial term
  bool fix_tangential = false;  // estimate p1, p2
  double huber_loss_px = 1.0;  // residuals beyond this (px) are down-weighted; <= 0: no robust loss
  int max_iterations = 200;    // Ceres iterations
  int min_views = 4;           // fewer usable views: refuse (status kTooFewViews)
  int min_points_per_view = 6;       // a view with fewer detected points is not used
  double outlier_view_factor = 3.0;  // view RMS above factor * median RMS: flagged outlier
  double min_tilt_spread_deg = 5.0;  // plate normals must spread at least this much
  bool compute_covariance = true;    // parameter covariance from the solver

  // Every problem at once, each naming the field, its value and the rule.
  std::vector<std::string> Validate() const;
};

enum class CalibrationStatus {
  kOk,
  kTooFewViews,    // not enough usable views
  kDegenerate,     // all views nearly parallel; focal length and distortion undetermined
  kNoConvergence,  // the solver failed
  kInvalidInput,   // observation ids out of range, mismatched sizes, image size unknown
};
std::string ToString(CalibrationStatus status);

struct ViewReport {
  int view = 0;          // index into the input views
  bool used = false;     // entered the solve
  bool outlier = false;  // flagged after the solve
  std::string reason;    // why not used / why flagged, plain English
  int points = 0;
  double rms_px = 0.0;     // RMS reprojection error of this view (per point, 2D norm)
  Pose camera_from_plate;  // camera_from_plate; for stereo the left camera
};

struct MonoCalibrationResult {
  CalibrationStatus status = CalibrationStatus::kInvalidInput;
  std::string message;
  CameraModel camera;
  std::vector<ViewReport> views;
  double rms_px = 0.0;         // over all used points: sqrt(mean |r|^2)
  double mean_error_px = 0.0;  // mean |r|, the figure HALCON reports (thesis Table 7)
  int iterations = 0;
  // Standard deviation of each of the 10 parameters (CameraModel::Parameters order); 0 for
  // fixed parameters. Empty when the covariance was not computed or is rank-deficient.
  std::vector<double> parameter_std;
  Eigen::Matrix<double, 10, 10> covariance = Eigen::Matrix<double, 10, 10>::Zero();
  double noise_estimate_px = 0.0;  // sigma of one coordinate, from the final cost and dof

  bool IsUsable() const { return status == CalibrationStatus::kOk; }
};

// plate_points: the plate's mark centres in the plate frame (metres).
MonoCalibrationResult CalibrateMono(int width, int height,
                                    const std::vector<Eigen::Vector3d>& plate_points,
                                    const std::vector<PlateObservation>& views,
                                    const CalibrationOptions& options = {},
                                    const CancellationToken& cancel = {},
                                    ProgressSink& progress = NullProgress::Instance());

struct StereoCalibrationResult {
  CalibrationStatus status = CalibrationStatus::kInvalidInput;
  std::string message;
  std::optional<StereoRig> rig;
  MonoCalibrationResult left_initial;  // the mono calibrations used as initialisation
  MonoCalibrationResult right_initial;
  std::vector<ViewReport> left_views;  // after the joint solve
  std::vector<ViewReport> right_views;
  double mean_error_left_px = 0.0;  // Table 7 figure per camera after the joint solve
  double mean_error_right_px = 0.0;
  double rms_px = 0.0;
  // Eq. 39 with the joint solution: mean over views of the mean |v_left - v_right| (rectified).
  double rectification_error_px = 0.0;
  // Eq. 40: the single view whose own right_from_left minimises Eq. 39, and its error.
  int best_single_view = -1;
  double best_single_view_rectification_error_px = 0.0;
  // Standard deviations of right_from_left: [rx, ry, rz (rad), tx, ty, tz (m)].
  std::vector<double> extrinsic_std;
  // Standard deviations of each camera's 10 intrinsic parameters (CameraModel::Parameters order)
  // from the joint solve; 0 for fixed parameters, empty when the covariance was not computed.
  std::vector<double> left_parameter_std;
  std::vector<double> right_parameter_std;
  int iterations = 0;

  bool IsUsable() const { return status == CalibrationStatus::kOk; }
};

// left_views[i] and right_views[i] are the same plate placement seen by both cameras.
StereoCalibrationResult CalibrateStereo(int width, int height,
                                        const std::vector<Eigen::Vector3d>& plate_points,
                                        const std::vector<PlateObservation>& left_views,
                                        const std::vector<PlateObservation>& right_views,
                                        const CalibrationOptions& options = {},
                                        const CancellationToken& cancel = {},
                                        ProgressSink& progress = NullProgress::Instance());

// Eq. 39: mean over views of the mean rectified vertical distance of corresponding points.
double RectificationError(const StereoRig& rig, const std::vector<PlateObservation>& left_views,
                          const std::vector<PlateObservation>& right_views);

}  // namespace waymark::calibration
