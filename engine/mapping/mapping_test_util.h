// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Synthetic observations for the mapping tests and the bench (no rendering): the thesis's
// stereo pair (2560 x 2048, f = 12.5 mm / 5 µm = 2500 px, baseline 114 mm, 13.7° convergence,
// mild distortion), FPM markers (60 mm) fixed around an object, views around it at about 465 mm.
// Marker points are projected into both raw images with Gaussian pixel noise of the FPM's
// measured sub-pixel noise (docs/results/marker_experiments.md: 0.026 px at 450 mm, full size),
// triangulated and fitted exactly as markers::DetectStereo does. The object detection is the
// true pose with a per-view systematic error (about the object, camera axes; grabs of one view
// share it, as the real detector's chamfer bias) and a small per-grab noise; its reported
// covariance is the error's true covariance.

#include <cmath>
#include <map>
#include <vector>

#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/mapping/map_build.h"
#include "engine/markers/fpm_detector.h"

namespace waymark::mapping::testing {

inline constexpr double kFpmSigmaPx = 0.026;

inline StereoRig ThesisRig() {
  const Intrinsics k{2500.0, 2500.0, 1279.5, 1023.5, 0.0};
  const CameraModel left(2560, 2048, k, {-0.05, 0.02, 0.0, 1e-4, -5e-5});
  const CameraModel right(2560, 2048, {2502.0, 2501.0, 1282.0, 1020.0, 0.0},
                          {-0.048, 0.018, 0.0, -5e-5, 1e-4});
  // Right camera 114 mm to the right, turned 13.7° towards the left camera's axis.
  const Pose left_from_right(
      Eigen::Matrix3d(Eigen::AngleAxisd(RadFromDeg(-13.7), Eigen::Vector3d::UnitY())),
      Eigen::Vector3d(0.114, 0.0, 0.0));
  return StereoRig(left, right, left_from_right.inverse());
}

inline Pose Xyz(double x_mm, double y_mm, double z_mm, double a_deg, double b_deg, double g_deg) {
  Vector6d v;
  v << x_mm, y_mm, z_mm, a_deg, b_deg, g_deg;
  return Pose::FromXyzMmEulerDeg(v);
}

// The object error, 1 sigma: a rotation about the object's origin and a translation, both
// along the camera axes (rotation in deg, translation in mm; depth is the worst, as for the
// real detector). The detector reports it left-multiplied (about the camera centre), so the
// reported covariance carries the rotation-translation coupling of a lever arm t.
struct ObjectNoise {
  double rot_deg_xy = 0.04, rot_deg_z = 0.03;
  double lateral_mm = 0.03, depth_mm = 0.10;
  double grab_fraction = 0.25;  // per-grab noise as a fraction of the per-view one
  // Covariance of the centred error [w; v] (rotation about the object origin, camera axes).
  Matrix6d CentredCovariance() const {
    Vector6d d;
    d << RadFromDeg(rot_deg_xy), RadFromDeg(rot_deg_xy), RadFromDeg(rot_deg_z), MFromMm(lateral_mm),
        MFromMm(lateral_mm), MFromMm(depth_mm);
    d = d.cwiseProduct(d) * (1.0 + grab_fraction * grab_fraction);
    return d.asDiagonal();
  }
  // The same error as a left perturbation of camera_from_object: Exp(w) (R, t) + v_L with
  // v_L = v - w x t.
  Matrix6d Covariance(const Pose& camera_from_object) const {
    const Eigen::Vector3d t = camera_from_object.translation();
    Eigen::Matrix3d skew;
    skew << 0.0, -t.z(), t.y(), t.z(), 0.0, -t.x(), -t.y(), t.x(), 0.0;
    Matrix6d b = Matrix6d::Identity();
    b.bottomLeftCorner<3, 3>() = skew;
    // v_L = v - w x t = v + t x w = v + [t]x w.
    return b * CentredCovariance() * b.transpose();
  }
};

class SyntheticScene {
 public:
  // M2O: object at the origin, markers `ids` around it (object_from_marker below).
  explicit SyntheticScene(std::vector<int> ids = {5, 6, 7, 8}, std::uint64_t seed = 1)
      : rig_(ThesisRig()), ids_(std::move(ids)), random_(seed) {
    const double yaw[] = {0.0, 90.0, 180.0, 270.0, 45.0, 135.0};
    for (std::size_t k = 0; k < ids_.size(); ++k) {
      const double a = RadFromDeg(yaw[k % 6] + 10.0);
      const double radius = 95.0 + 5.0 * static_cast<double>(k % 3);
      object_from_marker_[ids_[k]] = Xyz(radius * std::cos(a), radius * std::sin(a), 3.5 + 0.1 * k,
                                         0.2 * (k % 2), -0.15 * (k % 3), yaw[k % 6]);
    }
  }

  const StereoRig& rig() const { return rig_; }
  const std::vector<int>& ids() const { return ids_; }
  Random& random() { return random_; }
  markers::MarkerLayout Layout(int id) const { return detector_.Layout(id); }
  std::vector<markers::MarkerLayout> Layouts() const {
    std::vector<markers::MarkerLayout> out;
    for (const int id : ids_) out.push_back(Layout(id));
    return out;
  }
  // True object_from_marker (change it to move a marker after the map was built).
  Pose& object_from_marker(int id) { return object_from_marker_.at(id); }
  Pose TrueMarkerFromObject(int id) const {
    return object_from_marker_.at(id).inverse().WithFrames(Frame::Marker(id), Frame::Object());
  }

  // camera_from_object of view j of n: tilted up to ~25° from straight above, varied azimuth
  // and roll; the object origin near the pair's convergence point.
  static Pose ViewPose(int j, int n) {
    const double tilt = RadFromDeg(n <= 1 ? 0.0 : 8.0 + 17.0 * (j % 3) / 2.0);
    const double azimuth = 2.0 * kPi * j / std::max(1, n);
    const Eigen::Vector3d towards_camera(std::sin(tilt) * std::cos(azimuth),
                                         std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
    const Eigen::Vector3d z_c = -towards_camera;  // camera axis, object frame
    Eigen::Vector3d x_c = Eigen::Vector3d::UnitX() - z_c * z_c.x();
    x_c = Eigen::AngleAxisd(RadFromDeg(20.0 * std::sin(1.3 * j)), z_c) * x_c.normalized();
    Eigen::Matrix3d object_from_camera_r;
    object_from_camera_r << x_c, z_c.cross(x_c), z_c;
    return Pose(object_from_camera_r.transpose(), Eigen::Vector3d(0.050, 0.002, 0.465),
                Frame::Camera(), Frame::Object());
  }

  // One marker's detections in both images and its stereo pose, as DetectStereo makes them.
  std::optional<markers::MarkerPose3d> SeeMarker(const Pose& camera_from_object, int id,
                                                 markers::StereoDetections& out,
                                                 double sigma_px = kFpmSigmaPx) {
    const markers::MarkerLayout layout = Layout(id);
    const Pose camera_from_marker = camera_from_object * object_from_marker_.at(id);
    markers::Detection2d left, right;
    left.type = right.type = markers::MarkerType::kFpm;
    left.id = right.id = id;
    left.confidence = right.confidence = 1.0;
    markers::MarkerPose3d pose;
    pose.type = markers::MarkerType::kFpm;
    pose.id = id;
    const std::size_t n = layout.points.size();
    pose.points_camera_m.assign(n, std::nullopt);
    pose.triangulation_rms_px.assign(n, std::nan(""));
    pose.fit_residual_m.assign(n, std::nullopt);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p(layout.points[i].position_m.x(), layout.points[i].position_m.y(),
                              0.0);
      const Eigen::Vector3d x = camera_from_marker * p;
      auto l = rig_.left().Project(x);
      auto r = rig_.right().Project(rig_.right_from_left() * x);
      if (!l || !r || !rig_.left().Contains(*l) || !rig_.right().Contains(*r)) {
        left.points_px.push_back(std::nullopt);
        right.points_px.push_back(std::nullopt);
        continue;
      }
      *l += Eigen::Vector2d(random_.Normal(), random_.Normal()) * sigma_px;
      *r += Eigen::Vector2d(random_.Normal(), random_.Normal()) * sigma_px;
      left.points_px.push_back(*l);
      right.points_px.push_back(*r);
      const auto tri = rig_.Triangulate(*l, *r);
      if (!tri) continue;
      pose.points_camera_m[i] = tri->p_in_left;
      pose.triangulation_rms_px[i] = tri->rms_px;
    }
    out.left.markers.push_back(left);
    out.right.markers.push_back(right);
    const markers::MarkerFrameEstimate frame =
        markers::EstimateMarkerFrame(layout, pose.points_camera_m, markers::FrameMethod::kRigidFit);
    if (!frame.camera_from_marker) return std::nullopt;
    pose.camera_from_marker =
        frame.camera_from_marker->WithFrames(Frame::Camera(), Frame::Marker(id));
    out.markers.push_back(pose);
    return pose;
  }

  // Every marker of the scene (or `only`) seen from camera_from_object.
  markers::StereoDetections SeeMarkers(const Pose& camera_from_object,
                                       const std::vector<int>& only = {},
                                       double sigma_px = kFpmSigmaPx) {
    markers::StereoDetections out;
    for (const int id : only.empty() ? ids_ : only)
      SeeMarker(camera_from_object, id, out, sigma_px);
    return out;
  }

  // A centred error (rotation about the object origin along the camera axes, translation).
  static Pose CentredError(const Pose& pose, const Vector6d& xi) {
    const Eigen::Matrix3d r = Eigen::Matrix3d(
        xi.head<3>().norm() > 0 ? Eigen::AngleAxisd(xi.head<3>().norm(), xi.head<3>().normalized())
                                : Eigen::AngleAxisd::Identity());
    return Pose(r * pose.rotation(), pose.translation() + xi.tail<3>(), pose.target(),
                pose.source());
  }

  Vector6d Draw(const ObjectNoise& noise, double scale) {
    Vector6d xi;
    xi << RadFromDeg(noise.rot_deg_xy) * random_.Normal(),
        RadFromDeg(noise.rot_deg_xy) * random_.Normal(),
        RadFromDeg(noise.rot_deg_z) * random_.Normal(),
        MFromMm(noise.lateral_mm) * random_.Normal(), MFromMm(noise.lateral_mm) * random_.Normal(),
        MFromMm(noise.depth_mm) * random_.Normal();
    return xi * scale;
  }

  // A view of K grabs. `object_offset` (centred, as ObjectNoise) is added to the view's
  // object detections (a wrong detection); `with_object` false for M2M.
  ViewObservation View(const Pose& camera_from_object, int grabs, const ObjectNoise& noise,
                       bool with_object = true, const Vector6d& object_offset = Vector6d::Zero(),
                       const std::vector<int>& only = {}) {
    ViewObservation view;
    const Vector6d systematic = Draw(noise, 1.0) + object_offset;
    for (int k = 0; k < grabs; ++k) {
      GrabObservation grab;
      grab.markers = SeeMarkers(camera_from_object, only);
      if (with_object) {
        detection::StereoObjectDetection d;
        d.camera_from_object =
            CentredError(camera_from_object, systematic + Draw(noise, noise.grab_fraction));
        d.covariance = noise.Covariance(camera_from_object);
        grab.object = d;
      }
      view.grabs.push_back(std::move(grab));
    }
    return view;
  }

  MapBuildInput M2oInput(int views, int grabs, const ObjectNoise& noise) {
    MapBuildInput input;
    input.kind = MapKind::kMarkerToObject;
    input.rig = rig_;
    input.layouts = Layouts();
    for (int j = 0; j < views; ++j) input.views.push_back(View(ViewPose(j, views), grabs, noise));
    return input;
  }

 private:
  StereoRig rig_;
  std::vector<int> ids_;
  Random random_;
  markers::FpmDetector detector_;
  std::map<int, Pose> object_from_marker_;
};

inline MarkerKey Fpm(int id) { return {markers::MarkerType::kFpm, id}; }

}  // namespace waymark::mapping::testing
