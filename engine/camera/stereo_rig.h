// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// StereoRig: two CameraModels and right_from_left (the left camera is the camera frame CCS).
// Rectification (rotations + new projection matrices, Bouguet-style), rectification maps for
// display, epipolar distance, triangulation minimising the reprojection error in both images
// (linear initialisation + Gauss–Newton), and the depth resolution of Eq. 41–42.
// Units: metres, pixels. Pixel convention as in camera_model.h.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "engine/camera/camera_model.h"
#include "engine/geometry/pose.h"

namespace waymark {

struct Rectification {
  Eigen::Matrix3d rect_from_left = Eigen::Matrix3d::Identity();   // rotation R1
  Eigen::Matrix3d rect_from_right = Eigen::Matrix3d::Identity();  // rotation R2
  Eigen::Matrix<double, 3, 4> projection_left;                    // P1 = K_rect [I | 0]
  Eigen::Matrix<double, 3, 4> projection_right;                   // P2 = K_rect [I | -b e_x]
  int width = 0;
  int height = 0;
  double baseline_m = 0.0;
};

// Per-pixel source coordinates for remapping a raw image to its rectified view (display only).
struct RectificationMap {
  int width = 0;
  int height = 0;
  std::vector<float> map_x;  // raw-image u for each rectified pixel, row-major; NaN if none
  std::vector<float> map_y;
};

struct Triangulation {
  Eigen::Vector3d p_in_left = Eigen::Vector3d::Zero();      // metres, left camera frame
  Eigen::Vector2d residual_left = Eigen::Vector2d::Zero();  // measured - projected, px
  Eigen::Vector2d residual_right = Eigen::Vector2d::Zero();
  double rms_px = 0.0;
  int iterations = 0;
  bool converged = false;
};

class StereoRig {
 public:
  StereoRig() = default;
  // right_from_left maps points from the left camera frame into the right camera frame.
  StereoRig(CameraModel left, CameraModel right, Pose right_from_left);

  const CameraModel& left() const { return left_; }
  const CameraModel& right() const { return right_; }
  const Pose& right_from_left() const { return right_from_left_; }
  double BaselineM() const;

  // The rectification, computed once when the rig is built.
  const Rectification& ComputeRectification() const { return rectification_; }
  RectificationMap ComputeRectificationMap(const Rectification& rect, bool for_left) const;

  // Distance (px) of a right-image point from the epipolar line of a left-image point, both raw
  // (distorted) pixels; computed in the rectified frame (|v_left - v_right| after rectifying).
  double EpipolarDistancePx(const Eigen::Vector2d& left_pixel,
                            const Eigen::Vector2d& right_pixel) const;

  // Triangulates a raw pixel pair. nullopt if either pixel cannot be undistorted or the rays are
  // (nearly) parallel.
  std::optional<Triangulation> Triangulate(const Eigen::Vector2d& left_pixel,
                                           const Eigen::Vector2d& right_pixel) const;

  // Eq. 41–42: depth resolution dZ = Z^2 / (f * b) * d_disparity at depth z_m, for a disparity
  // uncertainty in pixels (f in pixels of the left camera).
  double DepthResolutionM(double z_m, double disparity_uncertainty_px) const;

 private:
  Rectification BuildRectification() const;

  CameraModel left_;
  CameraModel right_;
  Pose right_from_left_;
  Rectification rectification_;  // computed once at construction
};

}  // namespace waymark
