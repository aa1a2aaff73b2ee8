// SPDX-License-Identifier: GPL-3.0-or-later
// The scenario kinds apriltag, aruco and qrcm end to end: a scenario file places one marker of
// each kind on the table, the simulated camera pair renders it (noise, defocus, distortion), and
// the detectors of engine/markers (MakeDetector) find each with the right id, its points where
// the ground truth projects them, and DetectStereo gives the true camera_from_marker.
//
// Tolerances (derived, not fitted):
// - Noise: white paper ~175 DN, black ink ~14 DN (reflectance 0.85 / 0.05 under irradiance
//   ~1.05, 7500 e- per unit radiance, 255 DN per 10000 e-); σ ≈ 3 DN (2 DN read noise, ~2 DN
//   shot noise on white). An edge sample across a ~2 px wide edge (pixel footprint plus the
//   defocus, < 1 px inside the depth of field) is then located to σ·w/C ≈ 3·2/160 ≈ 0.04 px, a
//   line through ≥ 40 samples to 0.04/√40 ≈ 0.006 px, a corner of two lines to ≈ 0.01 px:
//   3σ ≈ 0.03 px.
// - Sub-pixel edge location itself (gradient peak or half-way crossing interpolated between
//   pixels, the renderer's 6 x 6 supersampling of the edge) is good to ~0.1 px per corner: the
//   kNoiseAndSamplingPx budget of 0.15 px holds both terms.
// - OpenCV's cornerSubPix (ArUco) rounds a blurred convex corner inwards: see
//   PointTolerancesPx.
// - Straight lines fitted in the raw (distorted) image (libapriltag's quad fit, OpenCV's ArUco
//   contour + cornerSubPix) cannot follow the distortion's bending of the marker's edges: each
//   corner can be off by up to the sagitta of its two edges, computed here from the true camera
//   model and pose (EdgeSagittaPx). The QRCM detector fits its lines on undistorted
//   coordinates, so it gets no such term.
// - Pose: the rig is the true one, so only the point errors count. At z ≈ 0.34 m, f = 1250 px and
//   a 114 mm baseline a disparity error of e px moves depth by z²·e/(f·b) ≈ 0.8·e mm; points
//   within 0.5 px (the largest tolerance above, ArUco's) are within 0.4 mm, and so is their
//   mean, the fitted origin: bound 0.4 mm. Two opposite corners off by 0.4 mm in opposite
//   directions tilt the fit by at most 2·0.4 mm over the 70 mm diagonal of a 50 mm marker: 0.65°.

#include <gtest/gtest.h>

#include <iostream>
#include <map>

#include "engine/core/units.h"
#include "engine/markers/detector_factory.h"
#include "engine/markers/stereo_pose.h"
#include "engine/sim/ground_truth.h"
#include "engine/sim/scenario.h"
#include "engine/sim/simulated_camera_pair.h"

namespace waymark {
namespace {

constexpr double kNoiseAndSamplingPx = 0.15;
constexpr double kMaxPoseErrorMm = 0.4;
constexpr double kMaxPoseErrorDeg = 0.65;

// One marker of each new kind, tilted and turned, in the view both cameras share at 350 mm.
constexpr const char* kScenario = R"({
  "seed": 5,
  "cameras": {"left": {"focus_distance_mm": 350}, "right": {"focus_distance_mm": 350}},
  "view_world_from_camera": {"xyz_mm": [-57, 0, 350], "abg_deg": [180, 0, 0]},
  "workstation": {
    "parts": [],
    "patterns": [
      {"name": "tag", "kind": "apriltag", "family": "tag36h11", "marker_id": 17,
       "marker_size_mm": 50, "marker_tolerance_mm": 0.1,
       "world_from_plane": {"xyz_mm": [-120, -55, 8], "abg_deg": [8, -6, 20]}},
      {"name": "aru", "kind": "aruco", "dictionary": "DICT_6X6_250", "marker_id": 42,
       "marker_size_mm": 50, "marker_tolerance_mm": 0.1,
       "world_from_plane": {"xyz_mm": [10, -55, 8], "abg_deg": [-7, 5, -35]}},
      {"name": "qr", "kind": "qrcm", "marker_id": 7, "marker_size_mm": 80,
       "marker_tolerance_mm": 0.1,
       "world_from_plane": {"xyz_mm": [-55, 55, 10], "abg_deg": [6, 8, 10]}}
    ]
  }
})";

struct Rendered {
  sim::Scenario scenario;
  FramePair frames;
  sim::GroundTruth truth;
};

const Rendered& Scene() {
  static const Rendered rendered = [] {
    Rendered r;
    r.scenario = sim::ParseScenario(kScenario, "marker_kinds.json", {});
    sim::SetResolution(r.scenario, 1280, 1024);  // 10 µm pixels: f = 1250 px
    sim::SimulatedCameraPair pair(r.scenario);
    pair.Open();
    r.frames = pair.Grab();
    r.truth = pair.Truth();
    return r;
  }();
  return rendered;
}

const sim::PlaneTruth& PlaneOf(const sim::GroundTruth& truth, const std::string& name) {
  for (const auto& p : truth.planes) {
    if (p.name == name) return p;
  }
  throw std::logic_error("no plane " + name);
}

Eigen::Vector2d TrueProjection(const CameraModel& camera, const Pose& camera_from_world,
                               const sim::PlaneTruth& plane, const std::string& point) {
  for (const auto& f : plane.features) {
    if (f.name == point) return *camera.Project(camera_from_world * f.true_in_world);
  }
  throw std::logic_error("no feature " + point + " on " + plane.name);
}

// Largest distance of the projection of the straight segment a-b (plane frame, metres) from
// the chord between its projected ends, px: how far the distortion bends the edge.
double EdgeSagittaPx(const CameraModel& camera, const Pose& camera_from_plane,
                     const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const auto project = [&](const Eigen::Vector2d& p) {
    return *camera.Project(camera_from_plane * Eigen::Vector3d(p.x(), p.y(), 0.0));
  };
  const Eigen::Vector2d pa = project(a);
  const Eigen::Vector2d pb = project(b);
  const Eigen::Vector2d dir = (pb - pa).normalized();
  double max = 0.0;
  for (int k = 1; k < 64; ++k) {
    const Eigen::Vector2d q = project(a + (b - a) * (k / 64.0)) - pa;
    max = std::max(max, std::abs(q.x() * dir.y() - q.y() * dir.x()));
  }
  return max;
}

// σ of the image's point spread at depth z_m, px: the pixel's box (1/√12) and the defocus disc
// of diameter d (σ = d/4).
double PointSpreadSigmaPx(const sim::CameraOptions& optics, double z_m) {
  const double d = optics.BlurDiameterPx(z_m);
  return std::sqrt(1.0 / 12.0 + d * d / 16.0);
}

// Tolerance of each layout point: noise and sampling; for square markers (lines fitted in the
// raw image) the larger sagitta of the corner's two edges; for ArUco, whose corners OpenCV
// refines with cornerSubPix (gradients around the corner, not lines along the edges), the
// rounding of a blurred convex corner: a 90° wedge blurred by a Gaussian of σ has its half-level
// contour 0.77 σ inside the tip on the bisector (Φ(t/(√2σ))² = 1/2), the most a gradient-based
// corner can be pulled in.
std::vector<double> PointTolerancesPx(markers::MarkerType type, const markers::MarkerLayout& layout,
                                      const CameraModel& camera, const sim::CameraOptions& optics,
                                      const Pose& camera_from_plane) {
  std::vector<double> tolerance(layout.points.size(), kNoiseAndSamplingPx);
  if (type == markers::MarkerType::kQrcm) return tolerance;
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& p = layout.points[k].position_m;
    const auto& next = layout.points[(k + 1) % 4].position_m;
    const auto& previous = layout.points[(k + 3) % 4].position_m;
    tolerance[k] += std::max(EdgeSagittaPx(camera, camera_from_plane, p, next),
                             EdgeSagittaPx(camera, camera_from_plane, previous, p));
    if (type == markers::MarkerType::kAruco) {
      const double z_m = (camera_from_plane * Eigen::Vector3d(p.x(), p.y(), 0.0)).z();
      tolerance[k] += 0.77 * PointSpreadSigmaPx(optics, z_m);
    }
  }
  return tolerance;
}

struct Case {
  markers::MarkerType type;
  double size_mm;
  int id;
  std::string plane;
};

const std::vector<Case>& Cases() {
  static const std::vector<Case> cases = {{markers::MarkerType::kAprilTag, 50.0, 17, "tag"},
                                          {markers::MarkerType::kAruco, 50.0, 42, "aru"},
                                          {markers::MarkerType::kQrcm, 80.0, 7, "qr"}};
  return cases;
}

std::unique_ptr<markers::MarkerDetector> Detector(const Case& c, int width_px) {
  markers::DetectorRequest request;
  request.type = c.type;
  request.size_mm = c.size_mm;
  request.image_width_px = width_px;
  markers::DetectorResult made = markers::MakeDetector(request);
  EXPECT_TRUE(made.detector) << made.failure;
  return std::move(made.detector);
}

TEST(MarkerScenarioSim, EachKindIsDetectedWithItsIdAndPointsAtTheTrueProjection) {
  const Rendered& r = Scene();
  for (const Case& c : Cases()) {
    SCOPED_TRACE(std::string(markers::MarkerTypeName(c.type)));
    const auto detector = Detector(c, r.frames.left.width);
    ASSERT_TRUE(detector);
    const sim::PlaneTruth& plane = PlaneOf(r.truth, c.plane);
    for (const bool left : {true, false}) {
      const CameraModel& camera = left ? r.truth.left : r.truth.right;
      const Pose camera_from_world =
          (left ? r.truth.world_from_left : r.truth.world_from_right).inverse();
      const Image8& image = left ? r.frames.left : r.frames.right;
      const markers::ImageDetections found = detector->Detect(image, camera);
      // Exactly the one marker of this kind (the other kinds' markers are not read as it).
      ASSERT_EQ(found.markers.size(), 1u) << (left ? "left" : "right");
      const markers::Detection2d& d = found.markers[0];
      EXPECT_EQ(d.id, c.id);
      const markers::MarkerLayout layout = detector->Layout(c.id);
      ASSERT_EQ(d.points_px.size(), layout.points.size());
      const std::vector<double> tolerance = PointTolerancesPx(
          c.type, layout, camera, left ? r.scenario.rig.left : r.scenario.rig.right,
          camera_from_world * plane.world_from_plane);
      for (std::size_t k = 0; k < layout.points.size(); ++k) {
        ASSERT_TRUE(d.points_px[k].has_value()) << layout.points[k].name;
        const Eigen::Vector2d truth =
            TrueProjection(camera, camera_from_world, plane, layout.points[k].name);
        const double error = (*d.points_px[k] - truth).norm();
        const Eigen::Vector2d centre =
            *camera.Project(camera_from_world * plane.world_from_plane.translation());
        const double inward = (*d.points_px[k] - truth).dot((centre - truth).normalized());
        std::cout << markers::MarkerTypeName(c.type) << (left ? " left " : " right ")
                  << layout.points[k].name << ": error " << error << " px (tolerance "
                  << tolerance[k] << "), inward " << inward << "\n";
        EXPECT_LT(error, tolerance[k]) << layout.points[k].name << (left ? " left" : " right");
      }
    }
  }
}

TEST(MarkerScenarioSim, StereoPoseOfEachKindIsTheTruePose) {
  const Rendered& r = Scene();
  const StereoRig rig(r.truth.left, r.truth.right, r.truth.right_from_left);
  for (const Case& c : Cases()) {
    SCOPED_TRACE(std::string(markers::MarkerTypeName(c.type)));
    const auto detector = Detector(c, r.frames.left.width);
    ASSERT_TRUE(detector);
    const markers::StereoDetections d = markers::DetectStereo(*detector, r.frames, rig);
    ASSERT_EQ(d.markers.size(), 1u);
    EXPECT_EQ(d.markers[0].id, c.id);
    // The marker frame of the truth is the plane frame (the print tolerance moves the printed
    // features by at most 0.05 mm, inside the bound).
    const Pose truth =
        r.truth.world_from_left.inverse() * PlaneOf(r.truth, c.plane).world_from_plane;
    const PoseDifference e = Difference(truth, d.markers[0].camera_from_marker);
    std::cout << markers::MarkerTypeName(c.type) << ": stereo pose error "
              << MmFromM(e.translation_m) << " mm, " << DegFromRad(e.rotation_rad) << " deg, fit "
              << MmFromM(d.markers[0].fit_rms_m) << " mm RMS\n";
    EXPECT_LT(MmFromM(e.translation_m), kMaxPoseErrorMm);
    EXPECT_LT(DegFromRad(e.rotation_rad), kMaxPoseErrorDeg);
  }
}

}  // namespace
}  // namespace waymark
