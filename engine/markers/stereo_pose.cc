// SPDX-License-Identifier: GPL-3.0-or-later
// Stereo and monocular marker poses (thesis 4.4.1–4.4.3): id matching between the two images,
// epipolar gating, triangulation, the thesis's frame construction (Eq. 66–69) or a rigid layout
// fit, and the PnP pose of ARTM-M (Eq. 61–64).
#include "engine/markers/stereo_pose.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/geometry/rigid_fit.h"

namespace waymark::markers {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector3d OnPlane(const LayoutPoint& p) { return {p.position_m.x(), p.position_m.y(), 0.0}; }

Eigen::Vector2d Centre(const Detection2d& d) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int n = 0;
  for (const auto& p : d.points_px) {
    if (p) {
      sum += *p;
      ++n;
    }
  }
  return n > 0 ? Eigen::Vector2d(sum / n) : sum;
}

// Indices of the layout points at the corners of its axis-aligned rectangle, in the order
// (-x,-y), (+x,-y), (+x,+y), (-x,+y) (thesis Corner 1..4; QRCM Ref, X_Axis, Diag, Y_Axis);
// empty when the layout has no such rectangle.
std::vector<int> AxisRectangle(const MarkerLayout& layout) {
  const int n = static_cast<int>(layout.points.size());
  if (n < 4) return {};
  const Eigen::Vector2d signs[4] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  std::vector<int> corners;
  for (const Eigen::Vector2d& s : signs) {
    int best = -1;
    double best_score = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      const double score = s.dot(layout.points[static_cast<std::size_t>(i)].position_m);
      if (score > best_score + 1e-12) {
        best_score = score;
        best = i;
      }
    }
    corners.push_back(best);
  }
  const auto pos = [&](int k) {
    return layout.points[static_cast<std::size_t>(corners[k])].position_m;
  };
  const double tol = 1e-9 + 1e-6 * layout.size_m;
  const bool rectangle =
      std::abs(pos(0).y() - pos(1).y()) < tol && std::abs(pos(3).y() - pos(2).y()) < tol &&
      std::abs(pos(0).x() - pos(3).x()) < tol && std::abs(pos(1).x() - pos(2).x()) < tol &&
      pos(1).x() > pos(0).x() + tol && pos(3).y() > pos(0).y() + tol;
  if (!rectangle) return {};
  return corners;
}

MarkerFrameEstimate ThesisFrame(const MarkerLayout& layout,
                                const std::vector<std::optional<Eigen::Vector3d>>& points) {
  MarkerFrameEstimate out;
  const std::vector<int> c = AxisRectangle(layout);
  if (c.empty()) {
    out.failure = "layout has no axis-aligned rectangle of four points for the thesis frame";
    return out;
  }
  for (int k = 0; k < 4; ++k) {
    if (!points[static_cast<std::size_t>(c[k])]) {
      out.failure = layout.points[static_cast<std::size_t>(c[k])].name +
                    " missing (the thesis frame needs all four rectangle points)";
      return out;
    }
  }
  const auto P = [&](int k) { return *points[static_cast<std::size_t>(c[k])]; };
  // Eq. 67: unit vectors along the rectangle's sides; Eq. 68: z = x × y.
  const Eigen::Vector3d x1 = (P(1) - P(0)).normalized();
  const Eigen::Vector3d x2 = (P(2) - P(3)).normalized();
  const Eigen::Vector3d y1 = (P(3) - P(0)).normalized();
  const Eigen::Vector3d y2 = (P(2) - P(1)).normalized();
  const Eigen::Vector3d x = 0.5 * (x1 + x2);
  const Eigen::Vector3d y = 0.5 * (y1 + y2);
  const Eigen::Vector3d z_raw = x.cross(y);
  if (z_raw.norm() < 1e-9) {
    out.failure = "rectangle points are collinear";
    return out;
  }
  Eigen::Matrix3d axes;
  axes.col(0) = x;
  axes.col(1) = y;
  axes.col(2) = z_raw.normalized();
  // Eq. 69 puts x, y, z as they are; a Pose needs a rotation, so take the nearest one.
  const Eigen::Matrix3d rotation = NearestRotation(axes);
  // Eq. 66 / 73: t = mean of the points (corrected by the layout's own mean, zero for the
  // thesis's symmetric layouts).
  Eigen::Vector3d mean_camera = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_layout = Eigen::Vector3d::Zero();
  int n = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i]) continue;
    mean_camera += *points[i];
    mean_layout += OnPlane(layout.points[i]);
    ++n;
  }
  mean_camera /= n;
  mean_layout /= n;
  out.camera_from_marker = Pose(rotation, mean_camera - rotation * mean_layout);
  return out;
}

MarkerFrameEstimate RigidFrame(const MarkerLayout& layout,
                               const std::vector<std::optional<Eigen::Vector3d>>& points) {
  MarkerFrameEstimate out;
  std::vector<Eigen::Vector3d> source;
  std::vector<Eigen::Vector3d> target;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i]) continue;
    source.push_back(OnPlane(layout.points[i]));
    target.push_back(*points[i]);
  }
  if (source.size() < 3) {
    out.failure = std::to_string(source.size()) + " points (the rigid fit needs 3)";
    return out;
  }
  try {
    out.camera_from_marker = FitRigid(source, target).target_from_source;
  } catch (const std::invalid_argument& e) {
    out.failure = std::string("rigid fit failed: ") + e.what();
  }
  return out;
}

// Residual vector (2 per point) of raw pixels against the projection of the posed layout.
bool Residuals(const CameraModel& camera, const Eigen::Matrix3d& r, const Eigen::Vector3d& t,
               const std::vector<Eigen::Vector3d>& object,
               const std::vector<Eigen::Vector2d>& image, Eigen::VectorXd& residual) {
  residual.resize(static_cast<Eigen::Index>(2 * object.size()));
  for (std::size_t i = 0; i < object.size(); ++i) {
    const auto projected = camera.Project(r * object[i] + t);
    if (!projected) return false;
    residual.segment<2>(static_cast<Eigen::Index>(2 * i)) = image[i] - *projected;
  }
  return true;
}

}  // namespace

std::vector<std::string> StereoPoseOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(max_epipolar_px > 0.0, "max_epipolar_px", max_epipolar_px, "must be > 0");
  check(max_fit_rms_mm > 0.0, "max_fit_rms_mm", max_fit_rms_mm, "must be > 0");
  check(min_points >= 3, "min_points", min_points, "must be >= 3");
  if (method == FrameMethod::kPnp) {
    problems.push_back("method: kPnp is monocular (DetectMono), got kPnp");
  }
  return problems;
}

std::vector<std::string> MonoPoseOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(max_reprojection_rms_px > 0.0, "max_reprojection_rms_px", max_reprojection_rms_px,
        "must be > 0");
  return problems;
}

MarkerFrameEstimate EstimateMarkerFrame(const MarkerLayout& layout,
                                        const std::vector<std::optional<Eigen::Vector3d>>& points,
                                        FrameMethod method) {
  Require(points.size() == layout.points.size(),
          "EstimateMarkerFrame: " + std::to_string(points.size()) + " points for a layout of " +
              std::to_string(layout.points.size()));
  switch (method) {
    case FrameMethod::kThesisFrame:
      return ThesisFrame(layout, points);
    case FrameMethod::kRigidFit:
      return RigidFrame(layout, points);
    case FrameMethod::kPnp:
      break;
  }
  MarkerFrameEstimate out;
  out.failure = "kPnp needs image points (PoseFromImagePoints)";
  return out;
}

StereoDetections DetectStereo(const MarkerDetector& detector, const FramePair& frames,
                              const StereoRig& rig, const StereoPoseOptions& options) {
  ThrowIfProblems("StereoPoseOptions", options.Validate());
  StereoDetections out;
  out.left = detector.Detect(frames.left, rig.left());
  out.right = detector.Detect(frames.right, rig.right());

  std::map<int, const Detection2d*> right_by_id;
  for (const Detection2d& d : out.right.markers) right_by_id[d.id] = &d;
  std::map<int, bool> matched;
  for (const Detection2d& left : out.left.markers) {
    const auto it = right_by_id.find(left.id);
    if (it == right_by_id.end()) {
      out.rejected.push_back({Centre(left), left.outline_px,
                              "id " + std::to_string(left.id) + " seen only in the left image"});
      continue;
    }
    matched[left.id] = true;
    const Detection2d& right = *it->second;
    const MarkerLayout layout = detector.Layout(left.id);
    const std::size_t n = layout.points.size();
    MarkerPose3d pose;
    pose.type = left.type;
    pose.id = left.id;
    pose.method = options.method;
    pose.points_camera_m.assign(n, std::nullopt);
    pose.triangulation_rms_px.assign(n, kNaN);
    pose.fit_residual_m.assign(n, std::nullopt);
    std::vector<std::string> dropped;
    int present = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (i >= left.points_px.size() || i >= right.points_px.size()) break;
      const auto& l = left.points_px[i];
      const auto& r = right.points_px[i];
      if (!l || !r) continue;
      const double epipolar = rig.EpipolarDistancePx(*l, *r);
      if (!(epipolar <= options.max_epipolar_px)) {
        dropped.push_back(layout.points[i].name + " " + Fixed(epipolar, 2) +
                          " px off its epipolar line");
        continue;
      }
      const auto tri = rig.Triangulate(*l, *r);
      if (!tri) {
        dropped.push_back(layout.points[i].name + " not triangulable");
        continue;
      }
      pose.points_camera_m[i] = tri->p_in_left;
      pose.triangulation_rms_px[i] = tri->rms_px;
      ++present;
    }
    const std::string id_text = "id " + std::to_string(left.id);
    const std::string dropped_text = dropped.empty() ? "" : " (dropped: " + [&] {
      std::string s;
      for (const std::string& d : dropped) s += (s.empty() ? "" : ", ") + d;
      return s;
    }() + ")";
    if (present < options.min_points) {
      out.rejected.push_back({Centre(left), left.outline_px,
                              id_text + ": " + std::to_string(present) +
                                  " triangulated points, need " +
                                  std::to_string(options.min_points) + dropped_text});
      continue;
    }
    const MarkerFrameEstimate frame =
        EstimateMarkerFrame(layout, pose.points_camera_m, options.method);
    if (!frame.camera_from_marker) {
      out.rejected.push_back(
          {Centre(left), left.outline_px, id_text + ": " + frame.failure + dropped_text});
      continue;
    }
    pose.camera_from_marker =
        frame.camera_from_marker->WithFrames(Frame::Camera(), Frame::Marker(left.id));
    double sum2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!pose.points_camera_m[i]) continue;
      const double d =
          (*pose.points_camera_m[i] - pose.camera_from_marker * OnPlane(layout.points[i])).norm();
      pose.fit_residual_m[i] = d;
      sum2 += d * d;
    }
    pose.fit_rms_m = std::sqrt(sum2 / present);
    if (MmFromM(pose.fit_rms_m) > options.max_fit_rms_mm) {
      out.rejected.push_back({Centre(left), left.outline_px,
                              id_text + ": fit RMS " + Fixed(MmFromM(pose.fit_rms_m), 3) +
                                  " mm above " + Fixed(options.max_fit_rms_mm, 3) + dropped_text});
      continue;
    }
    out.markers.push_back(std::move(pose));
  }
  for (const Detection2d& right : out.right.markers) {
    if (!matched.count(right.id)) {
      out.rejected.push_back({Centre(right), right.outline_px,
                              "id " + std::to_string(right.id) + " seen only in the right image"});
    }
  }
  std::sort(out.markers.begin(), out.markers.end(),
            [](const MarkerPose3d& a, const MarkerPose3d& b) { return a.id < b.id; });
  return out;
}

std::optional<MarkerPose3d> PoseFromImagePoints(
    const MarkerLayout& layout, const std::vector<std::optional<Eigen::Vector2d>>& points_px,
    const CameraModel& camera) {
  Require(points_px.size() == layout.points.size(),
          "PoseFromImagePoints: " + std::to_string(points_px.size()) +
              " image points for a layout of " + std::to_string(layout.points.size()));
  std::vector<Eigen::Vector3d> object;
  std::vector<Eigen::Vector2d> image;
  std::vector<cv::Point3d> cv_object;
  std::vector<cv::Point2d> cv_normalized;
  for (std::size_t i = 0; i < points_px.size(); ++i) {
    if (!points_px[i]) continue;
    // Only the feature points are undistorted (the image never is).
    const auto normalized = camera.UndistortPixel(*points_px[i]);
    if (!normalized) continue;
    object.push_back(OnPlane(layout.points[i]));
    image.push_back(*points_px[i]);
    cv_object.emplace_back(object.back().x(), object.back().y(), 0.0);
    cv_normalized.emplace_back(normalized->x(), normalized->y());
  }
  if (object.size() < 4) return std::nullopt;

  // Initial pose: planar PnP (IPPE) on undistorted normalized coordinates.
  cv::Mat rvec;
  cv::Mat tvec;
  const cv::Matx33d identity = cv::Matx33d::eye();
  if (!cv::solvePnP(cv_object, cv_normalized, identity, cv::noArray(), rvec, tvec, false,
                    cv::SOLVEPNP_IPPE)) {
    return std::nullopt;
  }
  Eigen::Vector3d rv(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  Eigen::Vector3d t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));

  // Eq. 63: minimise the squared pixel distances between observed and projected points
  // (Gauss–Newton on rotation vector and translation, numeric Jacobian). Raw pixels against the
  // distorting projection: the same minimiser as undistorted points against the ideal
  // projection up to the (small) local scale of the distortion.
  const auto rotation_of = [](const Eigen::Vector3d& v) {
    const double angle = v.norm();
    if (angle < 1e-15) return Eigen::Matrix3d::Identity().eval();
    return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
  };
  Eigen::VectorXd residual;
  if (!Residuals(camera, rotation_of(rv), t, object, image, residual)) return std::nullopt;
  for (int iteration = 0; iteration < 30; ++iteration) {
    Eigen::MatrixXd jacobian(residual.size(), 6);
    for (int k = 0; k < 6; ++k) {
      const double h = k < 3 ? 1e-7 : 1e-7 * std::max(1.0, t.norm());
      Eigen::Vector3d rv2 = rv;
      Eigen::Vector3d t2 = t;
      if (k < 3)
        rv2[k] += h;
      else
        t2[k - 3] += h;
      Eigen::VectorXd r2;
      if (!Residuals(camera, rotation_of(rv2), t2, object, image, r2)) return std::nullopt;
      jacobian.col(k) = (r2 - residual) / h;
    }
    const Eigen::Matrix<double, 6, 1> step =
        (jacobian.transpose() * jacobian + 1e-9 * Eigen::Matrix<double, 6, 6>::Identity())
            .ldlt()
            .solve(-jacobian.transpose() * residual);
    Eigen::Vector3d rv_new = rv + step.head<3>();
    Eigen::Vector3d t_new = t + step.tail<3>();
    Eigen::VectorXd r_new;
    if (!Residuals(camera, rotation_of(rv_new), t_new, object, image, r_new)) break;
    if (r_new.squaredNorm() > residual.squaredNorm()) break;
    rv = rv_new;
    t = t_new;
    const bool small = step.norm() < 1e-12;
    residual = r_new;
    if (small) break;
  }

  MarkerPose3d pose;
  pose.type = layout.type;
  pose.id = layout.id;
  pose.method = FrameMethod::kPnp;
  pose.camera_from_marker = Pose(rotation_of(rv), t, Frame::Camera(), Frame::Marker(layout.id));
  const std::size_t n = layout.points.size();
  pose.points_camera_m.assign(n, std::nullopt);
  pose.triangulation_rms_px.assign(n, kNaN);
  pose.fit_residual_m.assign(n, std::nullopt);
  double sum2 = 0.0;
  int used = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = pose.camera_from_marker * OnPlane(layout.points[i]);
    pose.points_camera_m[i] = p;
    if (!points_px[i]) continue;
    const auto projected = camera.Project(p);
    if (!projected) continue;
    const double e = (*points_px[i] - *projected).norm();
    pose.triangulation_rms_px[i] = e;
    sum2 += e * e;
    ++used;
  }
  pose.reprojection_rms_px = used > 0 ? std::sqrt(sum2 / used) : 0.0;
  return pose;
}

std::vector<MarkerPose3d> DetectMono(const MarkerDetector& detector, const Image8& image,
                                     const CameraModel& camera, const MonoPoseOptions& options) {
  ThrowIfProblems("MonoPoseOptions", options.Validate());
  std::vector<MarkerPose3d> out;
  const ImageDetections detections = detector.Detect(image, camera);
  for (const Detection2d& d : detections.markers) {
    const MarkerLayout layout = detector.Layout(d.id);
    if (d.points_px.size() != layout.points.size()) continue;
    auto pose = PoseFromImagePoints(layout, d.points_px, camera);
    if (!pose || pose->reprojection_rms_px > options.max_reprojection_rms_px) continue;
    pose->type = d.type;
    out.push_back(std::move(*pose));
  }
  return out;
}

}  // namespace waymark::markers
