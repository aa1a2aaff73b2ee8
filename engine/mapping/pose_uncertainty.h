// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Pose uncertainty for the maps: the right-perturbation convention of map.h, conversions,
// the covariance of a stereo marker pose from its image noise, and the information-weighted
// SE(3) mean that Eq. 53 becomes when the markers' uncertainties differ.
//
// Perturbation: xi = [w; v] (rad, m), T * Delta(xi) with Delta(xi) = (Exp(w), v), i.e. the
// rotation R Exp(w) and the translation t + R v. Delta's inverse is Local(T, T') below.

#include <Eigen/Core>
#include <vector>

#include "engine/camera/stereo_rig.h"
#include "engine/geometry/pose.h"
#include "engine/mapping/map.h"
#include "engine/markers/stereo_pose.h"

namespace waymark::mapping {

// T * Delta(xi) (frames of T kept).
Pose Perturb(const Pose& pose, const Vector6d& xi);
// xi with Perturb(a, xi) == b: [log(Ra^T Rb); Ra^T (tb - ta)].
Vector6d Local(const Pose& a, const Pose& b);

// Ad(T) for [w; v]: T Delta(xi) T^-1 = Delta(Ad(T) xi) to first order; [[R, 0], [[t]x R, R]].
Matrix6d Adjoint(const Pose& pose);

// Covariance moved through a composition: for C = A * B with A perturbed on the right by
// cov_a (in A's source frame), the right perturbation of C (in B's source frame).
Matrix6d ThroughRight(const Pose& b, const Matrix6d& cov_a);
// A left-multiplied covariance (Exp(xi) * T, target frame, as engine/detection reports it)
// as a right perturbation of T.
Matrix6d RightFromLeftCovariance(const Pose& pose, const Matrix6d& left_covariance);

// Covariance (right perturbation, MCS) of a stereo marker pose as markers::DetectStereo makes
// it (kRigidFit: unweighted rigid fit of the triangulated layout points): every point's
// triangulation covariance from both raw images' pixel noise `sigma_px`, propagated through the
// fit (the points_camera_m stand in for the posed layout points). nullopt with fewer than three
// points (the pose is then unobservable).
std::optional<Matrix6d> MarkerPoseCovariance(const StereoRig& rig,
                                             const markers::MarkerPose3d& marker, double sigma_px);

// Pixel noise of one marker detection from its own evidence: the nominal sigma, raised where
// the triangulation residuals say the detection was worse (each point's rms over its four pixel
// coordinates has one degree of freedom: E[rms^2] = sigma^2 / 4).
double EffectiveSigmaPx(const markers::MarkerPose3d& marker, double nominal_sigma_px);

// Information-weighted SE(3) mean: minimises sum_i Local(mean, pose_i)^T W_i Local(mean,
// pose_i) by Gauss–Newton from the scalar-weighted eigenvector mean (geometry/pose_stats.h).
struct FusedPose {
  Pose mean;
  Matrix6d information = Matrix6d::Zero();         // sum of the W_i (right perturbation of `mean`)
  std::vector<Eigen::Matrix<double, 6, 6>> gains;  // A_i = (sum W)^-1 W_i: dmean = sum A_i dxi_i
  int iterations = 0;
};
FusedPose FusePoses(const std::vector<Pose>& poses, const std::vector<Matrix6d>& information);

}  // namespace waymark::mapping
