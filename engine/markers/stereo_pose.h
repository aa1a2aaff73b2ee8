// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Marker poses from the stereo pair (thesis 4.4.2–4.4.4) and, for ARTM-M, from the left image
// alone (4.4.1): detect in both raw images, match by id, undistort only the feature points,
// triangulate each layout point and build camera_from_marker either with the thesis's frame
// construction (Eq. 66–69) or with a least-squares rigid fit of the nominal layout to all
// triangulated points.
//
// Frames: camera_from_marker maps MCS_i to the left camera frame CCS (Frame::Camera() from
// Frame::Marker(id)); points in metres.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "engine/camera/frame_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/geometry/pose.h"
#include "engine/markers/marker.h"

namespace waymark::markers {

enum class FrameMethod {
  kThesisFrame,  // origin and axes from the triangulated points as in Eq. 66–69
  kRigidFit,     // least-squares rigid fit of the nominal layout to every triangulated point
  kPnp,          // monocular: reprojection-error minimising pose from one image (Eq. 61–64)
};

struct StereoPoseOptions {
  FrameMethod method = FrameMethod::kRigidFit;
  double max_epipolar_px = 2.0;  // a matched point further from its epipolar line is dropped
  double max_fit_rms_mm = 1.0;   // a marker whose layout fit is worse is rejected
  int min_points = 3;            // fewest triangulated layout points for a pose

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

struct MarkerPose3d {
  MarkerType type = MarkerType::kFpm;
  int id = 0;
  Pose camera_from_marker;  // CCS from MCS_id
  FrameMethod method = FrameMethod::kRigidFit;
  // Per layout point, in layout order: triangulated position in CCS (nullopt when not seen in
  // both images or dropped) and the triangulation's reprojection RMS, px (NaN where nullopt).
  // DetectMono: the layout point placed by the estimated pose, and its reprojection error, px.
  std::vector<std::optional<Eigen::Vector3d>> points_camera_m;
  std::vector<double> triangulation_rms_px;
  // Per layout point: distance between the triangulated point and the posed layout point, m.
  std::vector<std::optional<double>> fit_residual_m;
  double fit_rms_m = 0.0;  // RMS distance between the fitted layout and the triangulated points
  double reprojection_rms_px = 0.0;  // DetectMono: RMS over the points of Eq. 63's distances
};

// camera_from_marker from layout points measured in CCS (nullopt entries are missing points).
// kRigidFit: FitRigid of the layout (z = 0) to every present point (>= 3). kThesisFrame (Eq.
// 66–69): the four layout points at the corners of the layout's axis-aligned rectangle (ARTM
// corners; QRCM Ref, X_Axis, Diag, Y_Axis) give x = mean of the two unit vectors along +x and y
// likewise (Eq. 67), z = x × y (Eq. 68); the rotation is the nearest one to [x y z] (the
// thesis's x and y are not exactly orthogonal); t is the mean of the present points (Eq. 66/73)
// less the rotated mean of their layout positions (zero for the symmetric layouts of the thesis).
struct MarkerFrameEstimate {
  std::optional<Pose> camera_from_marker;  // untagged frames; nullopt on failure
  std::string failure;                     // why there is no pose ("corner_2 missing ...")
};
MarkerFrameEstimate EstimateMarkerFrame(const MarkerLayout& layout,
                                        const std::vector<std::optional<Eigen::Vector3d>>& points,
                                        FrameMethod method);

struct MonoPoseOptions {
  double max_reprojection_rms_px = 3.0;  // a marker whose PnP residual is worse is dropped

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

struct StereoDetections {
  std::vector<MarkerPose3d> markers;  // sorted by id
  ImageDetections left;
  ImageDetections right;
  // Stereo-level rejections ("id 7 seen only in the left image", "fit RMS 1.4 mm above 1.0").
  std::vector<RejectedCandidate> rejected;
};

// Detects with `detector` in both images and builds one pose per marker seen in both.
StereoDetections DetectStereo(const MarkerDetector& detector, const FramePair& frames,
                              const StereoRig& rig, const StereoPoseOptions& options = {});

// ARTM-M (4.4.1): pose of each marker from its four corners in one image (PnP, Eq. 61–64).
// Markers with fewer than four located points, or a PnP residual above the option, are left out.
std::vector<MarkerPose3d> DetectMono(const MarkerDetector& detector, const Image8& image,
                                     const CameraModel& camera,
                                     const MonoPoseOptions& options = {});
// The PnP step alone, on raw pixels of the layout points (nullopt: not located).
std::optional<MarkerPose3d> PoseFromImagePoints(
    const MarkerLayout& layout, const std::vector<std::optional<Eigen::Vector2d>>& points_px,
    const CameraModel& camera);

}  // namespace waymark::markers
