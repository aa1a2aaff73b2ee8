// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/detection: the Levenberg–Marquardt refinement of the 6 pose parameters of a CAD model
// (thesis 4.3.1, last step of SBM): minimise the distances, along the projected edge normal,
// between the projected visible model contours and the image's subpixel edge points, robustly
// (Huber), re-finding correspondences between iterations. Mono (one camera) and joint stereo
// (both images at once, optionally with the hole ellipse term), the "beyond the thesis" method.
//
// Frames: camera_from_object maps OCS to the (left) camera frame; the right camera sees
// right_from_left * camera_from_object.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/camera/camera_model.h"
#include "engine/camera/frame_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/detection/contours.h"
#include "engine/detection/edge_image.h"
#include "engine/geometry/pose.h"

namespace waymark::detection {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct RefineOptions {
  double search_distance_px = 6.0;  // correspondence search along the normal, each side
  double max_angle_deg = 30.0;      // model normal vs image gradient (polarity-free)
  double huber_px = 1.0;            // robust loss scale
  int max_iterations = 10;          // correspondence re-searches (each an LM solve)
  double sample_step_px = 2.0;      // contour sample spacing
  double converged_px = 0.01;       // stop when the largest sample moves less than this
  double min_support = 0.5;         // converged only when this fraction of samples has an edge
  // Stereo only: prior standard deviation (mm) of the real part's deviation from each sharp CAD
  // edge line (ContourSample::deviation_line: rounding, deburring), estimated with the pose as
  // one nuisance rounding radius per line; 0: the CAD edges are taken as exact.
  double edge_deviation_mm = 0.5;
  EdgeOptions edges;  // edge extraction of the images

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// The evidence every refined pose carries.
struct RefinedPose {
  Pose camera_from_object;
  double residual_px = 0.0;   // RMS of the inlier edge distances after the last iteration
  double edge_support = 0.0;  // fraction of visible model samples with a supporting edge
  int samples = 0;            // visible model samples used (both images for stereo)
  int supported = 0;          // of them with a supporting image edge
  Matrix6d covariance = Matrix6d::Zero();  // of [rx ry rz tx ty tz] (rad, m), left-multiplied
  int iterations = 0;
  // The iteration settled (largest sample move below converged_px) with enough support
  // (edge_support >= min_support, at least 12 supported samples): the pose is usable.
  bool converged = false;
  // Stereo: the same per image (left, right); mono: only left filled.
  double residual_left_px = 0.0, residual_right_px = 0.0;
  double support_left = 0.0, support_right = 0.0;
  // Stereo with edge_deviation_mm > 0: the estimated rounding radius (m) of each sharp edge
  // line seen at the final pose (ContourSample::deviation_line; negative: the image edge lies
  // outside the CAD edge), as (line, radius).
  std::vector<std::pair<int, double>> edge_deviations;
};

// Mono refinement on one raw image (the EdgeImage is computed by the caller, so that search and
// refinement share it).
RefinedPose RefinePose(const ContourProjector& projector, const CameraModel& camera,
                       const EdgeImage& edges, const Pose& initial_camera_from_object,
                       const RefineOptions& options = {});

// The image region a refinement from this pose can look at: the bounding box of the projected
// contour samples grown by the search distance plus margin_px (for the start pose's own error),
// clipped to the image. Build the EdgeImage of this region to skip the rest of the image.
PixelRegion RefinementRegion(const ContourProjector& projector, const CameraModel& camera,
                             const Pose& camera_from_object, const RefineOptions& options = {},
                             double margin_px = 16.0);

// An ellipse term for the joint refinement: the hole's rim circle (OCS) should project onto the
// ellipse fitted in each image.
struct HoleObservation {
  Eigen::Vector3d centre_object_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_object = Eigen::Vector3d::UnitZ();
  double radius_m = 0.0;
  std::vector<Eigen::Vector2d> rim_left_px;  // subpixel rim edge points, raw pixels
  std::vector<Eigen::Vector2d> rim_right_px;
};

// Joint stereo refinement of all six parameters on the edge distances in both images (and the
// hole's rim points, when given).
RefinedPose RefinePoseStereo(const ContourProjector& projector, const StereoRig& rig,
                             const EdgeImage& left, const EdgeImage& right,
                             const Pose& initial_camera_from_object,
                             const std::optional<HoleObservation>& hole = std::nullopt,
                             const RefineOptions& options = {});

}  // namespace waymark::detection
