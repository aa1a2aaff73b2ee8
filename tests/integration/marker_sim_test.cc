// SPDX-License-Identifier: GPL-3.0-or-later
// ARTM-M / ARTM-B and QRCM on simulated stereo images against ground truth: the thesis rig and
// lenses at a quarter of the resolution for ARTM (640 x 512 with 20 µm pixels, same field of
// view; a 60 mm marker at about 450 mm is ~80 px across) and at half of it for QRCM (1280 x 1024:
// its QR modules need >= 2.5 px), sensor noise and defocus on. The true feature points are the
// as-built points of the rendered pattern projected through the true cameras.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <iostream>

#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/markers/artm_detector.h"
#include "engine/markers/qrcm_detector.h"
#include "engine/markers/stereo_pose.h"
#include "engine/pattern/artm_marker.h"
#include "engine/pattern/qrcm_marker.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace waymark::markers {
namespace {

struct StereoShot {
  FramePair frames;
  StereoRig rig;
  Pose camera_from_marker;  // truth, left camera
  pattern::PlanarPattern marker;
};

sim::Scenario Resolution(int width) {
  sim::Scenario s = sim::DefaultScenario();
  sim::SetResolution(s, width, width * 4 / 5);
  return s;
}

// The marker lies in the world's z = 0 plane; the left camera looks at a point half a baseline
// beside it (so both cameras see it), tilted by tilt_deg about x and spun by spin_deg.
StereoShot Render(pattern::PlanarPattern marker, double tilt_deg, double spin_deg,
                  std::uint64_t seed, int width = 640) {
  const sim::Scenario s = Resolution(width);
  sim::Scene scene;
  scene.planes.push_back({"marker", Pose::Identity(), marker});
  scene.planes.push_back({"table", Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.001)),
                          pattern::MakeUniformPlane("table", 800, 800, 0.35)});
  scene.lights = s.lights;
  scene.ambient = s.ambient;
  const Pose left_from_right = s.rig.left_from_right;
  const Eigen::Matrix3d world_from_left_r =
      RotationFromEuler({RadFromDeg(tilt_deg), 0.0, RadFromDeg(spin_deg)}) *
      Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  // Aim between the two cameras: shift the left camera by half the baseline to its own -x side.
  const Eigen::Vector3d half_baseline = 0.5 * left_from_right.translation();
  const Eigen::Vector3d position =
      world_from_left_r *
      (Eigen::Vector3d(0, 0, -0.45) - Eigen::Vector3d(half_baseline.x(), half_baseline.y(), 0));
  const Pose world_from_left(world_from_left_r, position);
  const Pose world_from_right = world_from_left * left_from_right;
  StereoShot shot;
  shot.rig = StereoRig(s.rig.left.Model(), s.rig.right.Model(), left_from_right.inverse());
  shot.camera_from_marker = world_from_left.inverse();
  shot.marker = marker;
  const sim::Renderer renderer(scene, s.render);
  const auto expose = [&](const sim::CameraOptions& optics, const Pose& world_from_camera,
                          std::uint64_t k) {
    const sim::RadianceImage radiance =
        renderer.RenderOptics(optics.Model(), optics, world_from_camera);
    return sim::ExposeImage(radiance, s.noise, s.exposure.exposure_us, s.exposure.gain_db, 1.5,
                            MixSeed(seed, k));
  };
  shot.frames.left = expose(s.rig.left, world_from_left, 1);
  shot.frames.right = expose(s.rig.right, world_from_right, 2);
  return shot;
}

pattern::PlanarPattern Marker(int id, std::uint64_t seed) {
  pattern::ArtmMarkerOptions o;
  o.size_mm = 60.0;
  o.tolerance_mm = 0.1;
  return pattern::MakeArtmMarker(id, o, seed);
}

ArtmDetector Detector(MarkerType type) {
  ArtmDetectorOptions o = ArtmDetectorOptions::ForType(type);
  o.ids = {5, 6, 7, 8};
  return ArtmDetector(o);
}

// Corner errors (px) of a detection against the projected as-built corners.
std::vector<double> CornerErrors(const Detection2d& d, const StereoShot& shot, bool left) {
  std::vector<double> e;
  for (int k = 0; k < 4; ++k) {
    const auto truth2d = shot.marker.FindFeaturePoint("corner_" + std::to_string(k));
    const Eigen::Vector3d p_marker(truth2d->truth.x(), truth2d->truth.y(), 0.0);
    Eigen::Vector3d p_left = shot.camera_from_marker * p_marker;
    const Eigen::Vector2d px = left
                                   ? *shot.rig.left().Project(p_left)
                                   : *shot.rig.right().Project(shot.rig.right_from_left() * p_left);
    e.push_back((*d.points_px[static_cast<std::size_t>(k)] - px).norm());
  }
  return e;
}

double Rms(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

struct Case {
  double tilt_deg;
  double spin_deg;
};
const Case kCases[] = {{0.0, 10.0}, {25.0, -35.0}, {-35.0, 120.0}};

// Corner accuracy. Noise alone moves an Eq. 65 corner by ~0.01 px here (σ ≈ 2–3 DN against a
// contrast of ~150 DN over ~10 px of edge); what is left is the bias of the method at a blurred,
// pixel-integrated corner. Bound: 0.25 px RMS refined, 0.5 px RMS for ARToolKit's line-fit
// corners (threshold-contour half-pixel quantisation).
TEST(ArtmSim, CornersAreSubpixelAndIdsAndOrientationAreRight) {
  for (const bool refine : {true, false}) {
    const ArtmDetector detector =
        Detector(refine ? MarkerType::kArtmBinocular : MarkerType::kArtmMono);
    std::vector<double> all;
    for (int c = 0; c < 3; ++c) {
      const StereoShot shot =
          Render(Marker(6, 3 + c), kCases[c].tilt_deg, kCases[c].spin_deg, 10 + c);
      for (const bool left : {true, false}) {
        const ImageDetections d = detector.Detect(left ? shot.frames.left : shot.frames.right,
                                                  left ? shot.rig.left() : shot.rig.right());
        ASSERT_EQ(d.markers.size(), 1u) << "case " << c << (left ? " left" : " right");
        EXPECT_EQ(d.markers[0].id, 6);
        EXPECT_GT(d.markers[0].confidence, 0.9);
        const std::vector<double> e = CornerErrors(d.markers[0], shot, left);
        for (const double x : e) {
          all.push_back(x);
          EXPECT_LT(x, refine ? 0.6 : 1.2)
              << "case " << c;  // orientation: a wrong corner is ~80 px off
        }
      }
    }
    std::cout << (refine ? "Eq. 65 refined" : "line-fit") << " corners: RMS " << Rms(all)
              << " px, max " << *std::max_element(all.begin(), all.end()) << " px over "
              << all.size() << "\n";
    EXPECT_LT(Rms(all), refine ? 0.25 : 0.5);
  }
}

// Pose accuracy against the truth. Bound: a corner error ε (RMS, measured above ≤ 0.25 px) gives
// a depth error per point of z²/(f b)·ε√2 (Eq. 42); the marker origin averages four points. The
// as-built marker differs from the nominal layout by up to ±0.1 mm (print tolerance). Bound:
// depth-resolution term + 0.1 mm, times 2; rotation: twice that over the 60 mm side.
TEST(ArtmSim, StereoPoseMatchesTheTruthWithBothFrameMethods) {
  const ArtmDetector detector = Detector(MarkerType::kArtmBinocular);
  for (int c = 0; c < 3; ++c) {
    const StereoShot shot =
        Render(Marker(5, 20 + c), kCases[c].tilt_deg, kCases[c].spin_deg, 30 + c);
    const double z = shot.camera_from_marker.translation().z();
    const double bound_m = 2.0 * (shot.rig.DepthResolutionM(z, 0.25 * std::sqrt(2.0)) / 2.0 + 1e-4);
    for (const FrameMethod method : {FrameMethod::kRigidFit, FrameMethod::kThesisFrame}) {
      StereoPoseOptions options;
      options.method = method;
      const StereoDetections d = DetectStereo(detector, shot.frames, shot.rig, options);
      ASSERT_EQ(d.markers.size(), 1u) << (d.rejected.empty() ? "" : d.rejected[0].reason);
      EXPECT_EQ(d.markers[0].id, 5);
      const PoseDifference e = Difference(shot.camera_from_marker, d.markers[0].camera_from_marker);
      std::cout << "ARTM-B case " << c
                << (method == FrameMethod::kRigidFit ? " rigid fit" : " thesis frame") << ": "
                << MmFromM(e.translation_m) << " mm, " << DegFromRad(e.rotation_rad)
                << " deg (bound " << MmFromM(bound_m) << " mm), fit RMS "
                << MmFromM(d.markers[0].fit_rms_m) << " mm\n";
      EXPECT_LT(e.translation_m, bound_m);
      EXPECT_LT(e.rotation_rad, 2.0 * bound_m / 0.06);
    }
  }
}

// Monocular depth from the apparent size: z = f s / w; a side of w ≈ 80 px with corner errors
// ε ≈ 0.5 px RMS (line-fit corners) gives dz ≈ z ε √2 / w / 2 over four sides ≈ 2 mm; bound 3x.
TEST(ArtmSim, MonocularPoseIsCoarserButBounded) {
  const ArtmDetector detector = Detector(MarkerType::kArtmMono);
  for (int c = 0; c < 3; ++c) {
    const StereoShot shot =
        Render(Marker(7, 40 + c), kCases[c].tilt_deg, kCases[c].spin_deg, 50 + c);
    const std::vector<MarkerPose3d> poses = DetectMono(detector, shot.frames.left, shot.rig.left());
    ASSERT_EQ(poses.size(), 1u);
    EXPECT_EQ(poses[0].id, 7);
    EXPECT_EQ(poses[0].type, MarkerType::kArtmMono);
    const PoseDifference e = Difference(shot.camera_from_marker, poses[0].camera_from_marker);
    const double z = shot.camera_from_marker.translation().z();
    const double side_px = shot.rig.left().intrinsics().fx * 0.06 / z;
    const double bound_m = 3.0 * z * 0.5 * std::sqrt(2.0) / side_px / 2.0;
    std::cout << "ARTM-M case " << c << ": " << MmFromM(e.translation_m) << " mm, "
              << DegFromRad(e.rotation_rad) << " deg (bound " << MmFromM(bound_m)
              << " mm), reprojection " << poses[0].reprojection_rms_px << " px\n";
    EXPECT_LT(e.translation_m, bound_m);
    EXPECT_LT(DegFromRad(e.rotation_rad), 5.0);
  }
}

TEST(ArtmSim, UntrainedIdIsRejectedNotGuessed) {
  const ArtmDetector detector = Detector(MarkerType::kArtmBinocular);  // trained 5..8
  const StereoShot shot = Render(Marker(9, 1), 15.0, 30.0, 60);
  const ImageDetections d = detector.Detect(shot.frames.left, shot.rig.left());
  EXPECT_TRUE(d.markers.empty());
  bool named = false;
  for (const RejectedCandidate& r : d.rejected)
    named = named || r.reason.find("not trained") != std::string::npos;
  EXPECT_TRUE(named);
  const StereoDetections s = DetectStereo(detector, shot.frames, shot.rig);
  EXPECT_TRUE(s.markers.empty());
}

TEST(ArtmSim, PartlyCoveredCodeIsRejectedNotGuessed) {
  // A light label over two fifths of the code area (cells of rows 3 and 4 hidden), on the
  // trained marker with the most dark cells there (at least three hidden cells: the score of
  // the true id falls below 0.8 and every other code is >= 5 cells away).
  int id = 5;
  int hidden = -1;
  for (int candidate = 5; candidate <= 8; ++candidate) {
    const int dark = std::popcount(pattern::ArtmCode(candidate) >> 15);
    if (dark > hidden) {
      hidden = dark;
      id = candidate;
    }
  }
  ASSERT_GE(hidden, 3);
  pattern::PlanarPattern covered = Marker(id, 2);
  covered.Add(pattern::Rectangle({-0.015, 0.003}, {0.015, 0.015}, 0.85));
  covered.Prepare();
  const StereoShot shot = Render(covered, 10.0, 0.0, 61);
  const ImageDetections d =
      Detector(MarkerType::kArtmBinocular).Detect(shot.frames.left, shot.rig.left());
  EXPECT_TRUE(d.markers.empty());
  ASSERT_FALSE(d.rejected.empty());
}

TEST(ArtmSim, NoDetectionInClutterWithoutMarkers) {
  // Every ARTM id is trained here, so any dark quadrilateral with a code-like interior could match.
  ArtmDetectorOptions o = ArtmDetectorOptions::ForType(MarkerType::kArtmBinocular);
  const ArtmDetector detector(o);
  for (int k = 0; k < 3; ++k) {
    const StereoShot shot = Render(pattern::MakeTestPattern(120.0), 10.0 * k, 40.0 * k, 70 + k);
    EXPECT_TRUE(detector.Detect(shot.frames.left, shot.rig.left()).markers.empty());
    EXPECT_TRUE(detector.Detect(shot.frames.right, shot.rig.right()).markers.empty());
  }
}

// QRCM: tile centres from fitted tile outlines. Bound 0.3 px per centre (the drawn-image unit test
// gets ~0.1 px; blur and noise add a little); the pose bound follows as for ARTM-B with the
// five centres at ±24 mm.
TEST(QrcmSim, CentresAndStereoPoseMatchTheTruth) {
  QrcmDetectorOptions o;
  o.marker_size_mm = 80.0;
  o.ids = {5, 6};
  const QrcmDetector detector(o);
  const MarkerLayout layout = detector.Layout(6);
  for (int c = 0; c < 2; ++c) {
    pattern::QrcmMarkerOptions mo;
    mo.size_mm = 80.0;
    mo.tolerance_mm = 0.1;
    const pattern::PlanarPattern marker = pattern::MakeQrcmMarker(6, mo, 80 + c);
    const StereoShot shot = Render(marker, kCases[c].tilt_deg, kCases[c].spin_deg, 90 + c, 1280);
    const ImageDetections left = detector.Detect(shot.frames.left, shot.rig.left());
    ASSERT_EQ(left.markers.size(), 1u) << (left.rejected.empty() ? "" : left.rejected[0].reason);
    EXPECT_EQ(left.markers[0].id, 6);
    std::vector<double> errors;
    for (std::size_t k = 0; k < 5; ++k) {
      if (!left.markers[0].points_px[k]) continue;
      const auto truth2d = marker.FindFeaturePoint(layout.points[k].name);
      const Eigen::Vector2d px = *shot.rig.left().Project(
          shot.camera_from_marker * Eigen::Vector3d(truth2d->truth.x(), truth2d->truth.y(), 0.0));
      errors.push_back((*left.markers[0].points_px[k] - px).norm());
      EXPECT_LT(errors.back(), 0.3) << layout.points[k].name;
    }
    EXPECT_GE(errors.size(), 4u);
    const StereoDetections d = DetectStereo(detector, shot.frames, shot.rig);
    ASSERT_EQ(d.markers.size(), 1u) << (d.rejected.empty() ? "" : d.rejected[0].reason);
    const PoseDifference e = Difference(shot.camera_from_marker, d.markers[0].camera_from_marker);
    const double z = shot.camera_from_marker.translation().z();
    const double bound_m = 2.0 * (shot.rig.DepthResolutionM(z, 0.3 * std::sqrt(2.0)) / 2.0 + 1e-4);
    std::cout << "QRCM case " << c << ": centres RMS " << Rms(errors) << " px, pose "
              << MmFromM(e.translation_m) << " mm, " << DegFromRad(e.rotation_rad) << " deg (bound "
              << MmFromM(bound_m) << " mm)\n";
    EXPECT_LT(e.translation_m, bound_m);
    EXPECT_LT(e.rotation_rad, 2.0 * bound_m / 0.048);
  }
}

}  // namespace
}  // namespace waymark::markers
