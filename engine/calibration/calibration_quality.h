// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// How good is a calibration, and how to make it better — the figures the calibration wizard shows.
//  - Projection uncertainty over the image: the standard deviation (px) of where a point at the
//    working distance projects, propagated from the intrinsics covariance of the solve
//    (Sigma_q = J Sigma_theta J^T with J = dq/dtheta), and the 3D uncertainty (mm) it implies at
//    that distance. As in mrcal, parameter changes that only move the camera frame rigidly
//    (a principal-point shift that a small rotation reproduces, for example) are not counted: the
//    pixel shifts J dtheta over the grid are projected onto the complement of the shifts a rigid
//    transform of the frame produces, P = I - J_T J_T^+, before the per-point covariances are
//    taken. The unaligned figure is reported too.
//  - Cross-validation: calibrate two disjoint halves of the views and report how far their
//    projections disagree over the image (px).
//  - Coverage: how well the views cover the image area and the tilt range, and in plain words
//    which views to add.

#include <string>
#include <vector>

#include "engine/calibration/camera_calibration.h"

namespace waymark::calibration {

struct UncertaintyMap {
  int columns = 0;  // grid cells across the image
  int rows = 0;
  std::vector<double> std_px;  // per grid point (row-major, rows x columns): sqrt(trace/2)
  double mean_std_px = 0.0;
  double max_std_px = 0.0;
  double mean_unaligned_std_px = 0.0;  // without removing rigid frame motion
  double max_unaligned_std_px = 0.0;
  double working_distance_m = 0.0;
  double mean_lateral_std_mm = 0.0;  // std_px * z / f at the working distance
  double max_lateral_std_mm = 0.0;
};

// Needs a result with a covariance (parameter_std not empty); throws std::invalid_argument
// otherwise.
UncertaintyMap ProjectionUncertainty(const MonoCalibrationResult& calibration,
                                     double working_distance_m, int columns = 16, int rows = 13);

struct CrossValidation {
  bool ok = false;
  std::string message;
  // Over an image grid, points at the working distance. "Aligned": after the rigid transform
  // between the two halves' camera frames that best explains the grid (as mrcal does), so that
  // differences the plate poses absorb (principal point vs. rotation) are not counted.
  double mean_difference_px = 0.0;
  double max_difference_px = 0.0;
  double mean_unaligned_difference_px = 0.0;  // same point in both camera frames, no alignment
  double max_unaligned_difference_px = 0.0;
  double rms_first_px = 0.0;  // fit quality of the two halves
  double rms_second_px = 0.0;
};

// Splits the views alternately (even / odd) and calibrates each half.
CrossValidation CrossValidate(int width, int height,
                              const std::vector<Eigen::Vector3d>& plate_points,
                              const std::vector<PlateObservation>& views, double working_distance_m,
                              const CalibrationOptions& options = {});

struct CoverageReport {
  double area_fraction = 0.0;     // share of image grid cells with at least one detected mark
  double tilt_x_range_deg = 0.0;  // spread of plate tilt about its X axis over the views
  double tilt_y_range_deg = 0.0;
  double score = 0.0;               // 0..1; >= 0.8 is good enough to calibrate
  std::vector<std::string> advice;  // plain-English suggestions, most important first
};

// camera: a rough model (nominal intrinsics are enough) to estimate the plate tilt per view.
CoverageReport AssessCoverage(const CameraModel& camera,
                              const std::vector<Eigen::Vector3d>& plate_points,
                              const std::vector<PlateObservation>& views);

}  // namespace waymark::calibration
