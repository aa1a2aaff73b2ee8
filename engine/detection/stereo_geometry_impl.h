// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/detection, internal (only stereo_detection.cc and the tests include it): the geometry
// of the stereo methods that needs no image search — the exact image conic of a 3D circle and
// the offset of its centre from the projected circle centre, the rim ellipse fit with outlier
// rejection on undistorted points, the Eq. 59 weights, pose perturbations and the covariance
// propagation of a triangulated point.
//
// Coordinates: "ideal pixels" are undistorted pixels, K * (x/z, y/z, 1): the pinhole image the
// camera would take without distortion. Raw pixels are the camera's (distorted) pixels.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "engine/cad/cad_model.h"
#include "engine/camera/camera_model.h"
#include "engine/camera/stereo_rig.h"
#include "engine/detection/edge_image.h"
#include "engine/detection/stereo_detection.h"
#include "engine/geometry/pose.h"

namespace waymark::detection::internal {

// The image conic (normalised coordinates m = (x, y, 1), m^T Q m = 0) of the circle with centre
// `centre` (camera frame, m), unit plane normal `normal` and radius `radius_m`: every ray
// m hits the plane n^T X = h at X = h m / (n^T m), and |X - C| = r gives
//   Q = h^2 I - h (n C^T + C n^T) + (|C|^2 - r^2) n n^T.
Eigen::Matrix3d ProjectedCircleConic(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
                                     double radius_m);
// Centre of a conic given as a symmetric 3x3 matrix (nullopt when it has none).
std::optional<Eigen::Vector2d> ConicCentre(const Eigen::Matrix3d& q);

// The offset (normalised coordinates) of the image ellipse's centre from the projection of the
// circle's centre: perspective moves the ellipse centre towards the part of the circle nearer
// the camera. Zero only for a circle facing the camera (or centred on the optical axis).
Eigen::Vector2d EllipseCentreOffset(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
                                    double radius_m);

Eigen::Vector2d IdealFromRaw(const CameraModel& camera, const Eigen::Vector2d& raw_px,
                             bool* ok = nullptr);
Eigen::Vector2d RawFromIdeal(const CameraModel& camera, const Eigen::Vector2d& ideal_px);
Eigen::Vector2d IdealFromNormalized(const CameraModel& camera, const Eigen::Vector2d& m);
Eigen::Vector2d NormalizedFromIdeal(const CameraModel& camera, const Eigen::Vector2d& ideal_px);

// Geometric (Sampson) distance of a point from a conic, in the points' units.
double SampsonDistance(const Conic& conic, const Eigen::Vector2d& p);

struct RimEllipse {
  EllipseFit fit;            // raw centre, ideal-pixel axes, inlier rim points (raw)
  Conic conic_ideal;         // the fit in ideal pixels
  std::vector<int> inliers;  // indices into the input points
  std::vector<Eigen::Vector2d> inlier_ideal_px;
};

// Fits the rim ellipse to raw rim points: undistorts them to ideal pixels, fits (Eq. 57–58),
// rejects points whose Sampson distance is above max(3 * 1.4826 * MAD, floor_px) and refits,
// until nothing changes (at most 5 rounds). nullopt with fewer than 6 usable points or a
// degenerate conic.
std::optional<RimEllipse> FitRimEllipse(const CameraModel& camera,
                                        const std::vector<Eigen::Vector2d>& rim_raw_px,
                                        double floor_px = 0.3);

// Eq. 59: the weights of the two SBM poses (A in the left frame, B in the right frame) from the
// squared image distances between their projected feature point and that of the triangulated
// point P (left frame): w_a = 1 / (|p1 - a1|^2 + |p2 - a2|^2), likewise w_b. A floor of
// (0.01 px)^2 keeps a perfect agreement finite.
struct Eq59Weights {
  double w_a = 0.5, w_b = 0.5;
  double dist_a_px2 = 0.0, dist_b_px2 = 0.0;
};
Eq59Weights Eq59(const StereoRig& rig, const Pose& left_from_object_a,
                 const Pose& right_from_object_b, const Eigen::Vector3d& feature_object_m,
                 const Eigen::Vector3d& p_in_left);

// exp(delta) * pose to first order, delta = [rx ry rz tx ty tz] (the covariance convention of
// pose_refinement.h: left-multiplied).
Pose PerturbLeft(const Pose& pose, const Vector6d& delta);

// 3x4 Jacobian of the triangulated point (left frame) w.r.t. [u_l v_l u_r v_r] (raw px), by
// central differences; nullopt when the triangulation fails.
std::optional<Eigen::Matrix<double, 3, 4>> TriangulationJacobian(const StereoRig& rig,
                                                                 const Eigen::Vector2d& left_px,
                                                                 const Eigen::Vector2d& right_px);

// 2x2 covariance (px^2) of the raw projection of an object point, from a pose covariance.
Eigen::Matrix2d ProjectedPointCovariance(const CameraModel& camera, const Pose& camera_from_object,
                                         const Matrix6d& covariance,
                                         const Eigen::Vector3d& point_object_m);

// The 6x6 pose covariance (left-multiplied [r t]) of a pose whose rotation has covariance
// rotation_cov and whose point `anchor_in_camera` (the triangulated point) has covariance
// point_cov, independently: exp([w v]) T moves the anchor by w x X + v, so v = dX - w x X.
Matrix6d ComposeCovariance(const Eigen::Matrix3d& rotation_cov, const Eigen::Matrix3d& point_cov,
                           const Eigen::Vector3d& anchor_in_camera);

// The rotation block of a covariance given for right_from_object, expressed for
// left_from_object = left_from_right * right_from_object (the adjoint: w_left = R_lr w_right).
Eigen::Matrix3d RotationCovarianceInLeft(const StereoRig& rig, const Matrix6d& right_covariance);

// ---- SBM-ECT: the rim of the feature hole in one image, its centre in both ----------------------

// Rim search along the projected normal: the SBM pose puts the rim within a pixel or two; the
// chamfer's other ring is about its width away (5.5 px for the demo part's 1 mm at 450 mm and
// f = 2500 px), so the search stays inside half of that.
inline constexpr double kRimSearchPx = 2.5;
inline constexpr double kRimMaxAngleDeg = 30.0;

struct RimObservation {
  std::vector<Eigen::Vector2d> found_raw_px;  // edge points found along the rim normals
  int visible = 0;                            // rim samples in the image, facing the camera
  double model_semi_major_px = 0.0;           // of the rim projected with the pose (ideal px)
};

// Samples the rim circle of `hole` (about one sample per pixel of circumference, at least 36),
// projected with camera_from_object, and searches the nearest image edge along each sample's
// image normal within search_px. With `occluder` (the model mesh, OCS), samples hidden by the
// part itself (the bore's far rim, the near side of a deep rim) are not counted as visible.
RimObservation SearchRim(const CameraModel& camera, const EdgeImage& edges,
                         const Pose& camera_from_object, const cad::HoleFeature& hole,
                         const cad::Mesh* occluder = nullptr, double search_px = kRimSearchPx);

// The rims SBM-ECT may use for the feature hole: the feature's own rim first, then every other
// rim on the same axis line (the other ring of a chamfer, a counterbore's step) facing the same
// way. Indices into model.holes.
std::vector<int> CoaxialRims(const cad::CadModel& model, int feature_hole);

// The rim centre triangulated from the ellipses fitted in both images (ideal pixels). With
// `correct`, each fitted centre is first moved by -EllipseCentreOffset, predicted with the
// rotation and the current centre (twice: from `initial_centre_in_left`, then from the first
// triangulation); without it the ellipse centres are triangulated as they are (the thesis).
struct RimCentre {
  Triangulation triangulation;
  Eigen::Vector2d left_px = Eigen::Vector2d::Zero();  // raw pixels triangulated
  Eigen::Vector2d right_px = Eigen::Vector2d::Zero();
};
std::optional<RimCentre> TriangulateRimCentre(const StereoRig& rig, const Conic& left_ideal,
                                              const Conic& right_ideal,
                                              const Eigen::Matrix3d& left_from_object_rotation,
                                              const Eigen::Vector3d& initial_centre_in_left,
                                              const cad::HoleFeature& hole, bool correct = true);

}  // namespace waymark::detection::internal
