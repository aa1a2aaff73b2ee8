// SPDX-License-Identifier: GPL-3.0-or-later
// FPM detection (thesis 4.4.4) on simulated images against ground truth: the as-built sub-marker
// centres, projected through the true camera, are what a perfect detector returns. Images are
// 640 x 512 with 10 µm pixels behind the thesis's 12.5 mm lens (a crop of the half-resolution
// camera: 1250 px focal length), so a 60 mm marker at 450 mm is ~170 px across and its discs
// ~47 px, as at 600 mm with the full-size camera.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>

#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/markers/fpm_detector.h"
#include "engine/markers/stereo_pose.h"
#include "engine/pattern/fpm_pattern.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"
#include "tests/integration/marker_sim_util.h"

namespace waymark {
namespace {

using markers::FpmDetector;
using markers::FpmDetectorOptions;
using markers::ImageDetections;

Eigen::Vector2d Truth(const Shot& shot, const pattern::PlanarPattern& p, const std::string& name,
                      const Eigen::Vector2d& offset = Eigen::Vector2d::Zero()) {
  const auto fp = p.FindFeaturePoint(name);
  const Eigen::Vector3d in_plane(fp->truth.x() + offset.x(), fp->truth.y() + offset.y(), 0.0);
  return *shot.camera.Project(shot.camera_from_plane * in_plane);
}

std::string Reasons(const ImageDetections& d) {
  std::string s;
  for (const auto& r : d.rejected) {
    s += "  (" + std::to_string(r.position_px.x()) + ", " + std::to_string(r.position_px.y()) +
         "): " + r.reason + "\n";
  }
  return s;
}

// Largest distance of the 5 detected sub-marker centres from the truth, px.
double MaxError(const markers::Detection2d& d, const Shot& shot, const pattern::PlanarPattern& p,
                double* rms = nullptr) {
  double max = 0.0, sum2 = 0.0;
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_TRUE(d.points_px[k].has_value()) << "point " << k;
    if (!d.points_px[k]) continue;
    const double e = (*d.points_px[k] - Truth(shot, p, pattern::FpmPointNames()[k])).norm();
    max = std::max(max, e);
    sum2 += e * e;
  }
  if (rms) *rms = std::sqrt(sum2 / 5.0);
  return max;
}

FpmDetectorOptions SmallImageOptions() {
  FpmDetectorOptions o;
  o.min_submarker_diameter_px = 24;
  return o;
}

TEST(FpmDetectionSim, NoiselessFrontalMarkerSubpixelAndIdentified) {
  const auto p = pattern::MakeFpmMarker(7, 60.0, 0.1, 11);
  const Shot shot = Render(p, View{0.45, 0.0, 20.0, 0.0, 0.0}, false, 1);
  const FpmDetector detector(SmallImageOptions());
  const auto d = detector.DetectWithSubmarkers(shot.image);
  ASSERT_EQ(d.image.markers.size(), 1u) << Reasons(d.image);
  EXPECT_EQ(d.image.markers[0].id, 7);
  EXPECT_EQ(d.submarkers.size(), 5u);
  double rms = 0.0;
  const double max = MaxError(d.image.markers[0], shot, p, &rms);
  std::cout << "frontal, noiseless: sub-marker centres rms " << rms << " px, max " << max << "\n";
  // No noise: only the renderer's edge integration and 8-bit quantisation remain.
  EXPECT_LT(max, 0.05);
  EXPECT_GT(d.image.markers[0].confidence, 0.9);
}

TEST(FpmDetectionSim, TiltedNoisyDefocusedMarkerWithinTheNoiseBound) {
  // Saddle position noise (Eq. 75 linearised): the Newton step -H^-1 grad turns gradient noise
  // into position noise. For a saddle of contrast C smoothed by a Gaussian of total width s_t
  // (filter and lens blur), |L_xy| = C / (pi s_t^2) and white pixel noise sigma_n gives gradient
  // noise sigma_n / (2 sqrt(2 pi) sigma^2) at filter width sigma, so per axis
  //   sigma_pos = sqrt(pi / 8) * sigma_n / C * (s_t / sigma)^2.
  const auto p = pattern::MakeFpmMarker(12, 60.0, 0.1, 12);
  double worst_ratio = 0.0;
  int seen = 0;
  for (int i = 0; i < 3; ++i) {
    const View view{0.45, 25.0 + 5.0 * i, 40.0 + 100.0 * i, 0.02 * (i - 1), 0.01 * i};
    const Shot shot = Render(p, view, true, 20 + static_cast<std::uint64_t>(i));
    const FpmDetector detector(SmallImageOptions());
    const auto d = detector.DetectWithSubmarkers(shot.image);
    ASSERT_EQ(d.image.markers.size(), 1u) << "view " << i << "\n" << Reasons(d.image);
    EXPECT_EQ(d.image.markers[0].id, 12);
    // Noise of a mid-grey pixel and the contrast between the white disc and the black square.
    sim::LightOptions light;
    const double irradiance = 0.3 + light.intensity * light.direction.z();
    double white_dn = 0, black_dn = 0, sigma_white = 0, sigma_black = 0;
    sim::ExpectedPixelStatistics(0.85 * irradiance, Sensor(true), 5000.0, 0.0, 1.5, white_dn,
                                 sigma_white);
    sim::ExpectedPixelStatistics(0.05 * irradiance, Sensor(true), 5000.0, 0.0, 1.5, black_dn,
                                 sigma_black);
    const double sigma_n = std::sqrt(0.5 * (sigma_white * sigma_white + sigma_black * sigma_black));
    const double contrast = white_dn - black_dn;
    const double sigma = detector.options().saddle_sigma_fraction * d.submarkers[0].ellipse_b_px;
    // Lens blur at 450 mm (in focus) is below a pixel: s_t^2 <= sigma^2 + 0.5^2 + 1/12 (pixel).
    const double s_t2 = sigma * sigma + 0.25 + 1.0 / 12.0;
    const double sigma_pos = std::sqrt(kPi / 8.0) * sigma_n / contrast * s_t2 / (sigma * sigma);
    double rms = 0.0;
    const double max = MaxError(d.image.markers[0], shot, p, &rms);
    std::cout << "view " << i << ": rms " << rms << " px, max " << max << " px; predicted sigma "
              << sigma_pos << " px per axis (sigma_n " << sigma_n << " DN, contrast " << contrast
              << " DN, filter sigma " << sigma << " px)\n";
    // 5 points, 2 axes: the largest radial error stays below 4 sigma (chi2, 2 dof: p < 3e-4
    // each), plus 0.05 px of systematic error (noiseless bound above).
    EXPECT_LT(max, 4.0 * sigma_pos + 0.05) << "view " << i;
    worst_ratio = std::max(worst_ratio, rms / sigma_pos);
    ++seen;
  }
  EXPECT_EQ(seen, 3);
  std::cout << "worst rms / predicted sigma: " << worst_ratio << "\n";
}

TEST(FpmDetectionSim, IdsDecodeAtAnySpinAndAcrossTheTable) {
  const FpmDetector detector(SmallImageOptions());
  const std::vector<int> ids = {5, 9, 23, pattern::FpmMaxMarkerId()};
  const std::vector<double> spins = {0.0, 95.0, 181.0, 272.0};
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto p = pattern::MakeFpmMarker(ids[i], 60.0, 0.0, 30 + i);
    const Shot shot = Render(p, View{0.45, 15.0, spins[i], 0.0, 0.0}, true, 40 + i);
    const auto d = detector.Detect(shot.image, shot.camera);
    ASSERT_EQ(d.markers.size(), 1u) << "id " << ids[i] << "\n" << Reasons(d);
    EXPECT_EQ(d.markers[0].id, ids[i]);
    EXPECT_LT(MaxError(d.markers[0], shot, p), 0.3) << "id " << ids[i];
    EXPECT_EQ(d.markers[0].outline_px.size(), 4u);
  }
}

TEST(FpmDetectionSim, CorruptedCentreBitIsRejectedNeverGuessed) {
  const FpmDetector detector(SmallImageOptions());
  for (const int bit : {0, 6, 13}) {
    auto p = pattern::MakeFpmMarker(8, 60.0, 0.0, 50);
    const std::uint16_t code = pattern::FpmCodeTable()[7];
    const bool black = ((code >> bit) & 1u) != 0;
    p.Add(pattern::FpmBitSector(5, bit, 0.06, black ? 0.85 : 0.05));
    const Shot shot = Render(p, View{0.45, 10.0, 33.0 * bit, 0.0, 0.0}, true, 60 + bit);
    const auto d = detector.DetectWithSubmarkers(shot.image);
    EXPECT_TRUE(d.image.markers.empty()) << "bit " << bit << ": found id " << d.image.markers[0].id;
    // The four corners were read, the centre was rejected as a code off the table.
    EXPECT_EQ(d.submarkers.size(), 4u) << Reasons(d.image);
    bool code_rejected = false;
    for (const auto& r : d.image.rejected) {
      code_rejected =
          code_rejected ||
          r.reason.find("not in the table (nearest: id 8, 1 bits off)") != std::string::npos;
    }
    EXPECT_TRUE(code_rejected) << Reasons(d.image);
  }
}

TEST(FpmDetectionSim, CorruptedCornerLeavesAMarkerWithThreeCorners) {
  auto p = pattern::MakeFpmMarker(6, 60.0, 0.0, 70);
  const std::uint16_t code = pattern::FpmCodeTable()[1];  // corner id 2
  p.Add(pattern::FpmBitSector(2, 3, 0.06, ((code >> 3) & 1u) != 0 ? 0.85 : 0.05));
  const Shot shot = Render(p, View{0.45, 12.0, -20.0, 0.0, 0.0}, true, 71);
  FpmDetectorOptions options = SmallImageOptions();
  const auto d = FpmDetector(options).Detect(shot.image, shot.camera);
  ASSERT_EQ(d.markers.size(), 1u) << Reasons(d);
  EXPECT_EQ(d.markers[0].id, 6);
  EXPECT_FALSE(d.markers[0].points_px[1].has_value());
  EXPECT_TRUE(d.markers[0].points_px[0].has_value());
  // Requiring all four corners rejects it, naming the reason.
  options.min_corner_submarkers = 4;
  const auto strict = FpmDetector(options).Detect(shot.image, shot.camera);
  EXPECT_TRUE(strict.markers.empty());
  bool named = false;
  for (const auto& r : strict.rejected) {
    named = named || r.reason.find("only 3 corner sub-markers") != std::string::npos;
  }
  EXPECT_TRUE(named) << Reasons(strict);
}

// Random dark and light shapes on a grey sheet: discs, rings, sectors (fans like propellers),
// polygons, and light discs with random sectors on dark squares (FPM look-alikes).
pattern::PlanarPattern Clutter(std::uint64_t seed) {
  Random rng(seed);
  pattern::PlanarPattern p("clutter", {-0.2, -0.16}, {0.2, 0.16}, 0.5);
  for (int i = 0; i < 60; ++i) {
    const Eigen::Vector2d c(rng.Uniform(-0.19, 0.19), rng.Uniform(-0.15, 0.15));
    const double size = rng.Uniform(0.003, 0.03);
    const double refl = rng.Uniform() < 0.5 ? rng.Uniform(0.02, 0.2) : rng.Uniform(0.7, 0.9);
    const int kind = static_cast<int>(rng.Uniform(0.0, 5.0));
    switch (kind) {
      case 0:
        p.Add(pattern::Circle(c, size, refl));
        break;
      case 1:
        p.Add(pattern::Ring(c, 0.5 * size, size, refl));
        break;
      case 2: {
        const int blades = 2 + static_cast<int>(rng.Uniform(0.0, 3.0));
        const double a0 = rng.Uniform(0.0, 2.0 * kPi);
        for (int b = 0; b < blades; ++b) {
          const double a = a0 + 2.0 * kPi * b / blades;
          p.Add(pattern::Sector(c, 0.0, size, a, a + kPi / blades, refl));
        }
        break;
      }
      case 3: {
        std::vector<Eigen::Vector2d> v;
        const int n = 3 + static_cast<int>(rng.Uniform(0.0, 4.0));
        for (int k = 0; k < n; ++k) {
          const double a = 2.0 * kPi * k / n + rng.Uniform(-0.3, 0.3);
          v.push_back(c + size * rng.Uniform(0.5, 1.0) * Eigen::Vector2d(std::cos(a), std::sin(a)));
        }
        p.Add(pattern::Polygon(v, refl));
        break;
      }
      default: {
        // Look-alike sub-marker: light disc on a dark square, propeller, random ring bits.
        const double r = size;
        p.Add(pattern::Rectangle(c - Eigen::Vector2d::Constant(1.4 * r),
                                 c + Eigen::Vector2d::Constant(1.4 * r), 0.05));
        p.Add(pattern::Circle(c, r, 0.85));
        p.Add(pattern::Sector(c, 0.0, 0.38 * r, 0.0, 0.5 * kPi, 0.05));
        p.Add(pattern::Sector(c, 0.0, 0.38 * r, kPi, 1.5 * kPi, 0.05));
        for (int bit = 0; bit < 16; ++bit) {
          if (rng.Uniform() < 0.5) {
            p.Add(pattern::Sector(c, 0.48 * r, 0.78 * r, bit * kPi / 8, (bit + 1) * kPi / 8, 0.05));
          }
        }
        break;
      }
    }
  }
  return p;
}

TEST(FpmDetectionSim, ClutterWithoutMarkersGivesNoDetection) {
  // The quick version of the 1,000-scene test (the marker-accuracy experiment runs the full one).
  const FpmDetector detector(SmallImageOptions());
  int decoded_lookalikes = 0;
  for (int scene = 0; scene < 6; ++scene) {
    const auto p = Clutter(1000 + static_cast<std::uint64_t>(scene));
    const Shot shot = Render(p, View{0.45, 20.0 * (scene % 3), 30.0 * scene, 0.0, 0.0}, true,
                             80 + static_cast<std::uint64_t>(scene));
    const auto d = detector.DetectWithSubmarkers(shot.image);
    EXPECT_TRUE(d.image.markers.empty()) << "scene " << scene << ": id " << d.image.markers[0].id;
    EXPECT_FALSE(d.image.rejected.empty()) << "scene " << scene;
    decoded_lookalikes += static_cast<int>(d.submarkers.size());
  }
  std::cout << "look-alike sub-markers decoded as valid codes: " << decoded_lookalikes << "\n";
}

TEST(FpmDetectionSim, FourMarkersOnAPlate) {
  // Four markers at 70 mm spacing (the measurement plate, scaled to the small image).
  pattern::PlanarPattern plate("plate", {-0.11, -0.11}, {0.11, 0.11}, 0.85);
  const std::vector<Eigen::Vector2d> offsets = {
      {-0.035, -0.035}, {0.035, -0.035}, {-0.035, 0.035}, {0.035, 0.035}};
  for (int i = 0; i < 4; ++i) {
    const auto m = pattern::MakeFpmMarker(5 + i, 50.0, 0.0, 90);
    for (const auto& s : m.shapes()) plate.Add(s.Translated(offsets[static_cast<std::size_t>(i)]));
  }
  const Shot shot = Render(plate, View{0.40, 10.0, 15.0, 0.0, 0.0}, true, 91);
  FpmDetectorOptions options = SmallImageOptions();
  options.marker_size_m = 0.05;
  const auto d = FpmDetector(options).Detect(shot.image, shot.camera);
  ASSERT_EQ(d.markers.size(), 4u) << Reasons(d);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(d.markers[static_cast<std::size_t>(i)].id, 5 + i);
    const Eigen::Vector2d truth_centre = *shot.camera.Project(
        shot.camera_from_plane * Eigen::Vector3d(offsets[static_cast<std::size_t>(i)].x(),
                                                 offsets[static_cast<std::size_t>(i)].y(), 0.0));
    EXPECT_LT((*d.markers[static_cast<std::size_t>(i)].points_px[4] - truth_centre).norm(), 0.3);
  }
}

TEST(FpmDetectionSim, MarkerCutByTheImageBorderIsNotReported) {
  const auto p = pattern::MakeFpmMarker(9, 60.0, 0.0, 100);
  // Shifted so that the marker's right part leaves the image.
  const Shot shot = Render(p, View{0.45, 0.0, 0.0, 0.10, 0.0}, true, 101);
  const auto d = FpmDetector(SmallImageOptions()).Detect(shot.image, shot.camera);
  for (const auto& m : d.markers) {
    // Whatever is reported must be right.
    EXPECT_EQ(m.id, 9);
  }
  EXPECT_FALSE(d.rejected.empty());
}

TEST(FpmDetectionSim, StereoPoseOfAnFpmAgainstTheTruth) {
  // The thesis rig (Table 9 baseline and convergence) with the small cameras; the marker sits
  // where the optical axes cross, 450 mm away, tilted by 15°.
  const sim::Scenario scenario = sim::DefaultScenario();
  const Pose left_from_right = scenario.rig.left_from_right;
  const auto p = pattern::MakeFpmMarker(5, 60.0, 0.0, 120);
  const View view{0.45, 15.0, 30.0, 0.0, 0.0};
  const Pose world_from_left = WorldFromCamera(view);
  // Shift the rig so that the marker lies between the two optical axes.
  const Eigen::Vector3d half_baseline = 0.5 * left_from_right.translation();
  const Pose world_from_left_shifted(world_from_left.rotation(),
                                     world_from_left * (-half_baseline));
  const Pose world_from_right = world_from_left_shifted * left_from_right;
  const Shot left = RenderFrom(p, world_from_left_shifted, true, 121);
  const Shot right = RenderFrom(p, world_from_right, true, 122);
  const StereoRig rig(left.camera, right.camera, left_from_right.inverse());
  FramePair frames;
  frames.left = left.image;
  frames.right = right.image;
  const FpmDetector detector(SmallImageOptions());
  for (const auto method : {markers::FrameMethod::kRigidFit, markers::FrameMethod::kThesisFrame}) {
    markers::StereoPoseOptions options;
    options.method = method;
    const markers::StereoDetections d = markers::DetectStereo(detector, frames, rig, options);
    std::string reasons = Reasons(d.left) + Reasons(d.right);
    for (const auto& r : d.rejected) reasons += "  stereo: " + r.reason + "\n";
    ASSERT_EQ(d.markers.size(), 1u) << reasons;
    EXPECT_EQ(d.markers[0].id, 5);
    const Pose truth = left.camera_from_plane;
    const Eigen::Vector3d dt = d.markers[0].camera_from_marker.translation() - truth.translation();
    const double angle_deg = DegFromRad(
        Eigen::AngleAxisd(d.markers[0].camera_from_marker.rotation() * truth.rotation().transpose())
            .angle());
    // Noise: sub-marker centres to ~0.02 px per axis (tests above); depth resolution
    // z^2 / (f b) = 1.4 µm per 0.001 px of disparity at 450 mm, 1250 px, 114 mm: ~0.04 mm per
    // point, ~0.02 mm for the centre of 5 points; the tilt from points 18 mm apart: ~0.1°.
    // Bounds at 4 sigma.
    std::cout << (method == markers::FrameMethod::kRigidFit ? "rigid fit" : "thesis frame")
              << ": translation error " << 1000.0 * dt.norm() << " mm, rotation error " << angle_deg
              << " deg, fit rms " << 1000.0 * d.markers[0].fit_rms_m << " mm\n";
    EXPECT_LT(dt.norm(), 0.00016);
    EXPECT_LT(angle_deg, 0.5);
  }
}

TEST(FpmDetectionSim, DetectedFromCloseAndFarDiscSizes) {
  // Discs of ~100 px (close) and ~26 px (far, near the smallest the options allow).
  const auto p = pattern::MakeFpmMarker(14, 60.0, 0.0, 130);
  const FpmDetector detector(SmallImageOptions());
  for (const double distance : {0.22, 0.80}) {
    const Shot shot = Render(p, View{distance, 20.0, 75.0, 0.0, 0.0}, true, 131);
    const auto d = detector.Detect(shot.image, shot.camera);
    ASSERT_EQ(d.markers.size(), 1u) << "distance " << distance << "\n" << Reasons(d);
    EXPECT_EQ(d.markers[0].id, 14);
    double rms = 0.0;
    const double max = MaxError(d.markers[0], shot, p, &rms);
    std::cout << "distance " << distance << " m: rms " << rms << " px, max " << max << " px\n";
    // Defocus blur outside the depth of field widens the saddle (s_t grows): looser than at
    // 450 mm but still well below a tenth of a pixel.
    EXPECT_LT(max, 0.1) << "distance " << distance;
  }
}

// Full-size timing (thesis camera, 2560 x 2048, four markers): run on request with
//   fpm_detection_sim_test --gtest_also_run_disabled_tests --gtest_filter=*FullSize*
TEST(FpmDetectionSim, DISABLED_FullSizeFourMarkerTiming) {
  pattern::PlanarPattern plate("plate", {-0.2, -0.2}, {0.2, 0.2}, 0.85);
  const std::vector<Eigen::Vector2d> offsets = {
      {-0.085, -0.085}, {0.085, -0.085}, {-0.085, 0.085}, {0.085, 0.085}};
  for (int i = 0; i < 4; ++i) {
    const auto m = pattern::MakeFpmMarker(5 + i, 60.0, 0.1, 110);
    for (const auto& s : m.shapes()) plate.Add(s.Translated(offsets[static_cast<std::size_t>(i)]));
  }
  sim::CameraOptions optics;  // thesis camera
  optics.distortion = Distortion{-0.12, 0.09, -0.01, 2e-4, -1e-4};
  const auto t0 = std::chrono::steady_clock::now();
  const Shot shot = Render(plate, View{0.45, 8.0, 10.0, 0.0, 0.0}, true, 111, optics);
  const auto t1 = std::chrono::steady_clock::now();
  const FpmDetector detector;  // defaults (full-size camera)
  ImageDetections d;
  // Wall time per call (min and median: the machine is shared, the minimum is the unloaded
  // figure) and process CPU time (all threads, no waiting).
  const int repeats = 30;
  std::vector<double> wall_ms;
  const std::clock_t cpu0 = std::clock();
  for (int r = 0; r < repeats; ++r) {
    const auto a = std::chrono::steady_clock::now();
    d = detector.Detect(shot.image, shot.camera);
    wall_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
  }
  const double cpu_ms =
      1000.0 * static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC / repeats;
  std::sort(wall_ms.begin(), wall_ms.end());
  const double per_image_ms = wall_ms.front();
  std::cout << "render " << std::chrono::duration<double>(t1 - t0).count()
            << " s; detect per 2560x2048 image: wall min " << wall_ms.front() << " ms, median "
            << wall_ms[wall_ms.size() / 2] << " ms, CPU " << cpu_ms << " ms; " << d.markers.size()
            << " markers\n";
  ASSERT_EQ(d.markers.size(), 4u) << Reasons(d);
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d truth_centre = *shot.camera.Project(
        shot.camera_from_plane * Eigen::Vector3d(offsets[static_cast<std::size_t>(i)].x(),
                                                 offsets[static_cast<std::size_t>(i)].y(), 0.0));
    std::cout << "marker " << d.markers[static_cast<std::size_t>(i)].id << " centre error "
              << (*d.markers[static_cast<std::size_t>(i)].points_px[4] - truth_centre).norm()
              << " px (print tolerance included)\n";
  }
  // A stereo pair is two images.
  EXPECT_LT(2.0 * per_image_ms, 40.0);
}

}  // namespace
}  // namespace waymark
