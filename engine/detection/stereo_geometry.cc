// SPDX-License-Identifier: GPL-3.0-or-later
// The geometry of the stereo methods that needs no image search (stereo_geometry_impl.h).

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/detection/stereo_geometry_impl.h"

namespace waymark::detection::internal {

Eigen::Matrix3d ProjectedCircleConic(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
                                     double radius_m) {
  const Eigen::Vector3d n = normal.normalized();
  const double h = n.dot(centre);
  return h * h * Eigen::Matrix3d::Identity() -
         h * (n * centre.transpose() + centre * n.transpose()) +
         (centre.squaredNorm() - radius_m * radius_m) * n * n.transpose();
}

std::optional<Eigen::Vector2d> ConicCentre(const Eigen::Matrix3d& q) {
  const Eigen::Matrix2d a = q.topLeftCorner<2, 2>();
  if (!(std::abs(a.determinant()) > 1e-300)) return std::nullopt;
  const Eigen::Vector2d centre = a.partialPivLu().solve(-q.topRightCorner<2, 1>());
  if (!centre.allFinite()) return std::nullopt;
  return centre;
}

Eigen::Vector2d EllipseCentreOffset(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
                                    double radius_m) {
  const auto e = ConicCentre(ProjectedCircleConic(centre, normal, radius_m));
  if (!e) return Eigen::Vector2d::Zero();
  return *e - centre.head<2>() / centre.z();
}

Eigen::Vector2d IdealFromNormalized(const CameraModel& camera, const Eigen::Vector2d& m) {
  const Intrinsics& k = camera.intrinsics();
  return {k.fx * m.x() + k.skew * m.y() + k.cx, k.fy * m.y() + k.cy};
}

Eigen::Vector2d NormalizedFromIdeal(const CameraModel& camera, const Eigen::Vector2d& ideal_px) {
  const Intrinsics& k = camera.intrinsics();
  const double y = (ideal_px.y() - k.cy) / k.fy;
  return {(ideal_px.x() - k.cx - k.skew * y) / k.fx, y};
}

Eigen::Vector2d IdealFromRaw(const CameraModel& camera, const Eigen::Vector2d& raw_px, bool* ok) {
  const auto m = camera.UndistortPixel(raw_px);
  if (ok) *ok = m.has_value();
  if (!m) return raw_px;
  return IdealFromNormalized(camera, *m);
}

Eigen::Vector2d RawFromIdeal(const CameraModel& camera, const Eigen::Vector2d& ideal_px) {
  return camera.PixelFromNormalized(camera.Distort(NormalizedFromIdeal(camera, ideal_px)));
}

double SampsonDistance(const Conic& c, const Eigen::Vector2d& p) {
  const double x = p.x(), y = p.y();
  const double value = c.a * x * x + c.b * x * y + c.c * y * y + c.d * x + c.e * y + c.f;
  const double gx = 2 * c.a * x + c.b * y + c.d;
  const double gy = c.b * x + 2 * c.c * y + c.e;
  const double g = std::hypot(gx, gy);
  return g > 0.0 ? std::abs(value) / g : std::abs(value);
}

std::optional<RimEllipse> FitRimEllipse(const CameraModel& camera,
                                        const std::vector<Eigen::Vector2d>& rim_raw_px,
                                        double floor_px) {
  std::vector<Eigen::Vector2d> ideal;
  std::vector<int> index;
  for (int i = 0; i < static_cast<int>(rim_raw_px.size()); ++i) {
    bool ok = false;
    const Eigen::Vector2d p = IdealFromRaw(camera, rim_raw_px[i], &ok);
    if (!ok) continue;
    ideal.push_back(p);
    index.push_back(i);
  }
  std::vector<int> use(ideal.size());
  for (std::size_t i = 0; i < use.size(); ++i) use[i] = static_cast<int>(i);
  std::optional<Conic> conic;
  for (int round = 0; round < 5; ++round) {
    std::vector<Eigen::Vector2d> points;
    for (int i : use) points.push_back(ideal[i]);
    conic = FitEllipseDirect(points);
    if (!conic) return std::nullopt;
    std::vector<double> distances(ideal.size());
    for (std::size_t i = 0; i < ideal.size(); ++i) distances[i] = SampsonDistance(*conic, ideal[i]);
    std::vector<double> used_distances;
    for (int i : use) used_distances.push_back(distances[i]);
    std::nth_element(used_distances.begin(), used_distances.begin() + used_distances.size() / 2,
                     used_distances.end());
    // Distances are >= 0: their median is the MAD about a zero centre.
    const double mad = used_distances[used_distances.size() / 2];
    const double limit = std::max(3.0 * 1.4826 * mad, floor_px);
    std::vector<int> next;
    for (std::size_t i = 0; i < ideal.size(); ++i) {
      if (distances[i] <= limit) next.push_back(static_cast<int>(i));
    }
    if (next.size() < 6) return std::nullopt;
    if (next == use) break;
    use = std::move(next);
  }
  RimEllipse out;
  out.conic_ideal = *conic;
  double sum2 = 0.0;
  for (int i : use) {
    const double d = SampsonDistance(*conic, ideal[i]);
    sum2 += d * d;
    out.inliers.push_back(index[i]);
    out.inlier_ideal_px.push_back(ideal[i]);
    out.fit.rim_px.push_back(rim_raw_px[index[i]]);
  }
  out.fit.points = static_cast<int>(use.size());
  out.fit.residual_px = std::sqrt(sum2 / static_cast<double>(use.size()));
  out.fit.centre_px = RawFromIdeal(camera, conic->centre);
  out.fit.semi_major_px = conic->semi_major;
  out.fit.semi_minor_px = conic->semi_minor;
  out.fit.angle_rad = conic->angle_rad;
  return out;
}

Eq59Weights Eq59(const StereoRig& rig, const Pose& left_from_object_a,
                 const Pose& right_from_object_b, const Eigen::Vector3d& feature_object_m,
                 const Eigen::Vector3d& p_in_left) {
  const Pose& right_from_left = rig.right_from_left();
  const Eigen::Vector3d a_left = left_from_object_a * feature_object_m;
  const Eigen::Vector3d b_right = right_from_object_b * feature_object_m;
  const Eigen::Vector3d a_right = right_from_left * a_left;
  const Eigen::Vector3d b_left = right_from_left.inverse() * b_right;
  const Eigen::Vector3d p_right = right_from_left * p_in_left;
  auto dist2 = [](const std::optional<Eigen::Vector2d>& x,
                  const std::optional<Eigen::Vector2d>& y) {
    if (!x || !y) return 1e12;
    return (*x - *y).squaredNorm();
  };
  const auto p1 = rig.left().Project(p_in_left);
  const auto p2 = rig.right().Project(p_right);
  Eq59Weights w;
  w.dist_a_px2 = dist2(p1, rig.left().Project(a_left)) + dist2(p2, rig.right().Project(a_right));
  w.dist_b_px2 = dist2(p1, rig.left().Project(b_left)) + dist2(p2, rig.right().Project(b_right));
  constexpr double kFloorPx2 = 1e-4;  // (0.01 px)^2
  w.w_a = 1.0 / std::max(w.dist_a_px2, kFloorPx2);
  w.w_b = 1.0 / std::max(w.dist_b_px2, kFloorPx2);
  return w;
}

Pose PerturbLeft(const Pose& pose, const Vector6d& delta) {
  const Eigen::Vector3d w = delta.head<3>();
  const double angle = w.norm();
  const Eigen::Matrix3d r = angle > 0.0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                                        : Eigen::Matrix3d::Identity();
  return Pose(r * pose.rotation(), r * pose.translation() + delta.tail<3>(), pose.target(),
              pose.source());
}

std::optional<Eigen::Matrix<double, 3, 4>> TriangulationJacobian(const StereoRig& rig,
                                                                 const Eigen::Vector2d& left_px,
                                                                 const Eigen::Vector2d& right_px) {
  constexpr double kStepPx = 0.05;
  Eigen::Matrix<double, 3, 4> j;
  for (int k = 0; k < 4; ++k) {
    Eigen::Vector2d lp = left_px, lm = left_px, rp = right_px, rm = right_px;
    if (k < 2) {
      lp(k) += kStepPx;
      lm(k) -= kStepPx;
    } else {
      rp(k - 2) += kStepPx;
      rm(k - 2) -= kStepPx;
    }
    const auto plus = rig.Triangulate(lp, rp);
    const auto minus = rig.Triangulate(lm, rm);
    if (!plus || !minus) return std::nullopt;
    j.col(k) = (plus->p_in_left - minus->p_in_left) / (2 * kStepPx);
  }
  return j;
}

Eigen::Matrix2d ProjectedPointCovariance(const CameraModel& camera, const Pose& camera_from_object,
                                         const Matrix6d& covariance,
                                         const Eigen::Vector3d& point_object_m) {
  const Eigen::Vector3d x = camera_from_object * point_object_m;
  // d(X)/d(delta) for exp(delta) X: [-[X]x  I].
  Eigen::Matrix<double, 3, 6> dx;
  dx.leftCols<3>() << 0, x.z(), -x.y(), -x.z(), 0, x.x(), x.y(), -x.x(), 0;
  dx.rightCols<3>().setIdentity();
  const Eigen::Matrix<double, 2, 6> j = camera.ProjectionJacobian(x) * dx;
  return j * covariance * j.transpose();
}

Matrix6d ComposeCovariance(const Eigen::Matrix3d& rotation_cov, const Eigen::Matrix3d& point_cov,
                           const Eigen::Vector3d& anchor) {
  // v = dX + [X]x w  (w x X = -[X]x w).
  Eigen::Matrix3d skew;
  skew << 0, -anchor.z(), anchor.y(), anchor.z(), 0, -anchor.x(), -anchor.y(), anchor.x(), 0;
  Matrix6d c = Matrix6d::Zero();
  c.topLeftCorner<3, 3>() = rotation_cov;
  c.bottomRightCorner<3, 3>() = point_cov + skew * rotation_cov * skew.transpose();
  c.topRightCorner<3, 3>() = rotation_cov * skew.transpose();
  c.bottomLeftCorner<3, 3>() = skew * rotation_cov;
  return c;
}

Eigen::Matrix3d RotationCovarianceInLeft(const StereoRig& rig, const Matrix6d& right_covariance) {
  const Eigen::Matrix3d r = rig.right_from_left().inverse().rotation();
  return r * right_covariance.topLeftCorner<3, 3>() * r.transpose();
}

RimObservation SearchRim(const CameraModel& camera, const EdgeImage& edges,
                         const Pose& camera_from_object, const cad::HoleFeature& hole,
                         const cad::Mesh* occluder, double search_px) {
  RimObservation rim;
  const Eigen::Vector3d axis_object = hole.axis.normalized();
  const Eigen::Vector3d centre = camera_from_object * hole.centre_m;
  const Eigen::Vector3d axis = camera_from_object.rotation() * axis_object;
  if (axis.dot(-centre) <= 0.0 || centre.z() <= 0.0) return rim;  // the hole's face looks away
  const Eigen::Vector3d u = axis_object.unitOrthogonal();
  const Eigen::Vector3d v = axis_object.cross(u);
  const double radius_px = camera.intrinsics().fx * hole.radius_m / centre.z();
  const int n = std::clamp(static_cast<int>(2 * std::numbers::pi * radius_px), 36, 720);
  const double delta = 0.01 * hole.radius_m;
  const double max_angle_rad = kRimMaxAngleDeg * std::numbers::pi / 180.0;
  const Eigen::Vector3d eye_object = camera_from_object.inverse().translation();
  std::vector<Eigen::Vector2d> ideal;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * std::numbers::pi * i / n;
    const Eigen::Vector3d radial = std::cos(t) * u + std::sin(t) * v;
    const Eigen::Vector3d x = camera_from_object * (hole.centre_m + hole.radius_m * radial);
    ideal.push_back(IdealFromNormalized(camera, x.head<2>() / x.z()));
    const auto p = camera.Project(x);
    const auto p_out =
        camera.Project(camera_from_object * (hole.centre_m + (hole.radius_m + delta) * radial));
    const auto p_in =
        camera.Project(camera_from_object * (hole.centre_m + (hole.radius_m - delta) * radial));
    if (!p || !p_out || !p_in || !camera.Contains(*p)) continue;
    if (occluder) {
      const Eigen::Vector3d rim_point = hole.centre_m + hole.radius_m * radial;
      const Eigen::Vector3d to_eye = eye_object - rim_point;
      constexpr double kStartM = 1e-5;  // off the rim's own faces
      if (occluder->Occluded(rim_point, to_eye.normalized(), kStartM, to_eye.norm())) continue;
    }
    const Eigen::Vector2d normal = (*p_out - *p_in).normalized();
    if (!normal.allFinite()) continue;
    ++rim.visible;
    const auto found = edges.SearchAlong(*p, normal, search_px, max_angle_rad);
    if (found) rim.found_raw_px.push_back(found->pixel);
  }
  if (const auto projected = FitEllipseDirect(ideal))
    rim.model_semi_major_px = projected->semi_major;
  return rim;
}

std::vector<int> CoaxialRims(const cad::CadModel& model, int feature_hole) {
  std::vector<int> rims;
  if (feature_hole < 0 || feature_hole >= static_cast<int>(model.holes.size())) return rims;
  rims.push_back(feature_hole);
  const cad::HoleFeature& f = model.holes[static_cast<std::size_t>(feature_hole)];
  const Eigen::Vector3d axis = f.axis.normalized();
  for (int i = 0; i < static_cast<int>(model.holes.size()); ++i) {
    if (i == feature_hole) continue;
    const cad::HoleFeature& h = model.holes[static_cast<std::size_t>(i)];
    const Eigen::Vector3d d = h.centre_m - f.centre_m;
    const bool same_direction =
        h.axis.normalized().dot(axis) > std::cos(1.0 * std::numbers::pi / 180);
    const bool on_axis = (d - d.dot(axis) * axis).norm() < 0.02 * f.radius_m;
    if (same_direction && on_axis) rims.push_back(i);
  }
  return rims;
}

std::optional<RimCentre> TriangulateRimCentre(const StereoRig& rig, const Conic& left_ideal,
                                              const Conic& right_ideal,
                                              const Eigen::Matrix3d& rotation,
                                              const Eigen::Vector3d& initial_centre_in_left,
                                              const cad::HoleFeature& hole, bool correct) {
  const Eigen::Vector3d axis_left = rotation * hole.axis.normalized();
  const Eigen::Matrix3d right_rotation = rig.right_from_left().rotation();
  auto centre_raw = [&](const CameraModel& camera, const Conic& fit, const Eigen::Vector3d& c,
                        const Eigen::Vector3d& axis) {
    Eigen::Vector2d m = NormalizedFromIdeal(camera, fit.centre);
    if (correct) m -= EllipseCentreOffset(c, axis, hole.radius_m);
    return camera.PixelFromNormalized(camera.Distort(m));
  };
  Eigen::Vector3d centre = initial_centre_in_left;
  std::optional<RimCentre> out;
  for (int round = 0; round < (correct ? 2 : 1); ++round) {
    RimCentre r;
    r.left_px = centre_raw(rig.left(), left_ideal, centre, axis_left);
    r.right_px = centre_raw(rig.right(), right_ideal, rig.right_from_left() * centre,
                            right_rotation * axis_left);
    const auto tri = rig.Triangulate(r.left_px, r.right_px);
    if (!tri) return std::nullopt;
    r.triangulation = *tri;
    centre = tri->p_in_left;
    out = r;
  }
  return out;
}

}  // namespace waymark::detection::internal
