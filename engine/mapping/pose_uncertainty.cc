// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/mapping/pose_uncertainty.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>

#include "engine/core/errors.h"
#include "engine/geometry/pose_stats.h"

namespace waymark::mapping {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

Eigen::Matrix3d ExpSo3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity() + Skew(w);
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Eigen::Vector3d LogSo3(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

}  // namespace

Pose Perturb(const Pose& pose, const Vector6d& xi) {
  const Eigen::Matrix3d r = pose.rotation();
  return Pose(r * ExpSo3(xi.head<3>()), pose.translation() + r * xi.tail<3>(), pose.target(),
              pose.source());
}

Vector6d Local(const Pose& a, const Pose& b) {
  const Eigen::Matrix3d ra_t = a.rotation().transpose();
  Vector6d xi;
  xi.head<3>() = LogSo3(ra_t * b.rotation());
  xi.tail<3>() = ra_t * (b.translation() - a.translation());
  return xi;
}

Matrix6d Adjoint(const Pose& pose) {
  const Eigen::Matrix3d r = pose.rotation();
  Matrix6d ad = Matrix6d::Zero();
  ad.topLeftCorner<3, 3>() = r;
  ad.bottomLeftCorner<3, 3>() = Skew(pose.translation()) * r;
  ad.bottomRightCorner<3, 3>() = r;
  return ad;
}

Matrix6d ThroughRight(const Pose& b, const Matrix6d& cov_a) {
  // A Delta(xi) B = A B Delta(Ad(B^-1) xi).
  const Matrix6d ad = Adjoint(b.inverse());
  return ad * cov_a * ad.transpose();
}

Matrix6d RightFromLeftCovariance(const Pose& pose, const Matrix6d& left_covariance) {
  // Exp(xi) T = T Delta(Ad(T^-1) xi).
  const Matrix6d ad = Adjoint(pose.inverse());
  return ad * left_covariance * ad.transpose();
}

std::optional<Matrix6d> MarkerPoseCovariance(const StereoRig& rig,
                                             const markers::MarkerPose3d& marker, double sigma_px) {
  Require(sigma_px > 0.0, "MarkerPoseCovariance needs a positive pixel sigma");
  const Eigen::Matrix3d r = marker.camera_from_marker.rotation();
  const Eigen::Vector3d t = marker.camera_from_marker.translation();
  const Eigen::Matrix3d r_rl = rig.right_from_left().rotation();
  const Eigen::Vector3d t_rl = rig.right_from_left().translation();
  // The pose is an unweighted rigid fit of the triangulated points (markers::DetectStereo):
  // delta = (J^T J)^-1 J^T dX with J = dX/dxi stacked over the points, each dX with the
  // covariance of its triangulation sigma^2 (P^T P)^-1 (P: its 4x3 projection Jacobian in both
  // images). The sandwich (J^T J)^-1 J^T Sigma_X J (J^T J)^-1 is the fit's covariance; the
  // fit is not the maximum-likelihood estimate (depth noise leaks into the tilt angles).
  Matrix6d jtj = Matrix6d::Zero();
  Matrix6d middle = Matrix6d::Zero();
  int points = 0;
  for (const auto& point : marker.points_camera_m) {
    if (!point || point->z() <= 0.0) continue;
    const Eigen::Vector3d in_right = r_rl * *point + t_rl;
    if (in_right.z() <= 0.0) continue;
    // X = T Delta(xi) p: dX/dw = -R [p]x = -[X - t]x R, dX/dv = R.
    Eigen::Matrix<double, 3, 6> dx;
    dx.leftCols<3>() = -Skew(*point - t) * r;
    dx.rightCols<3>() = r;
    Eigen::Matrix<double, 4, 3> projection;
    projection.topRows<2>() = rig.left().ProjectionJacobian(*point);
    projection.bottomRows<2>() = rig.right().ProjectionJacobian(in_right) * r_rl;
    const Eigen::Matrix3d point_covariance =
        (projection.transpose() * projection).inverse() * (sigma_px * sigma_px);
    jtj += dx.transpose() * dx;
    middle += dx.transpose() * point_covariance * dx;
    ++points;
  }
  if (points < 3) return std::nullopt;
  const Eigen::LDLT<Matrix6d> ldlt(jtj);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  const Matrix6d jtj_inverse = ldlt.solve(Matrix6d::Identity());
  return Matrix6d(jtj_inverse * middle * jtj_inverse);
}

double EffectiveSigmaPx(const markers::MarkerPose3d& marker, double nominal_sigma_px) {
  double sum2 = 0.0;
  int n = 0;
  for (const double rms : marker.triangulation_rms_px) {
    if (!std::isfinite(rms)) continue;
    sum2 += rms * rms;
    ++n;
  }
  if (n == 0) return nominal_sigma_px;
  return std::max(nominal_sigma_px, std::sqrt(4.0 * sum2 / n));
}

FusedPose FusePoses(const std::vector<Pose>& poses, const std::vector<Matrix6d>& information) {
  Require(!poses.empty() && poses.size() == information.size(),
          "FusePoses needs one information matrix per pose");
  std::vector<double> weights;
  weights.reserve(poses.size());
  for (const Matrix6d& w : information) weights.push_back(std::max(w.trace(), 1e-300));
  FusedPose out;
  out.mean = WeightedMeanPose(poses, weights).mean;
  for (const Matrix6d& w : information) out.information += w;
  const Eigen::LDLT<Matrix6d> ldlt(out.information);
  Require(ldlt.info() == Eigen::Success, "FusePoses: singular total information");
  for (int iteration = 0; iteration < 5; ++iteration) {
    Vector6d rhs = Vector6d::Zero();
    for (std::size_t i = 0; i < poses.size(); ++i) {
      rhs += information[i] * Local(out.mean, poses[i]);
    }
    const Vector6d step = ldlt.solve(rhs);
    out.mean = Perturb(out.mean, step);
    out.iterations = iteration + 1;
    if (step.head<3>().norm() < 1e-12 && step.tail<3>().norm() < 1e-12) break;
  }
  out.gains.reserve(poses.size());
  for (const Matrix6d& w : information) out.gains.push_back(ldlt.solve(w));
  return out;
}

}  // namespace waymark::mapping
