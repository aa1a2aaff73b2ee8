// SPDX-License-Identifier: GPL-3.0-or-later
// Plate detection on simulated images against ground truth: the as-built mark centres of the
// rendered plate, projected through the true camera, are what a perfect detector would return.
// Images are rendered at 1280 x 1024 with 10 µm pixels (the thesis camera's field of view at half
// the resolution) to keep the test fast; marks are then ~17 px across at 450 mm.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iostream>

#include "engine/calibration/plate_detection.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scene.h"

namespace waymark {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
namespace {

struct Shot {
  Image8 image;
  CameraModel camera;
  Pose camera_from_plate;
  pattern::PlanarPattern plate;
};

sim::CameraOptions HalfResolutionCamera() {
  sim::CameraOptions optics;
  optics.width_px = 1280;
  optics.height_px = 1024;
  optics.pixel_size_um = 10.0;
  optics.distortion = Distortion{-0.12, 0.09, -0.01, 2e-4, -1e-4};
  return optics;
}

// The plate seen from `tilt_deg` about its x axis and `spin_deg` about its normal, 450 mm away.
Shot Render(double tilt_deg, double spin_deg, double offset_x_m, bool noise, std::uint64_t seed) {
  pattern::CalibrationPlateOptions plate_options;
  sim::Scene scene;
  sim::ScenePlane plane;
  plane.name = "plate";
  plane.world_from_plane = Pose::Identity();
  plane.pattern = pattern::MakeCalibrationPlate(plate_options, seed);
  scene.planes.push_back(plane);
  sim::ScenePlane table;
  table.name = "table";
  table.world_from_plane = Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.002));
  table.pattern = pattern::MakeUniformPlane("table", 1000, 1000, 0.35);
  scene.planes.push_back(table);
  scene.lights.push_back(sim::LightOptions{});
  const sim::CameraOptions optics = HalfResolutionCamera();
  sim::RenderOptions render;
  render.defocus = noise;
  sim::Renderer renderer(scene, render);
  // Camera above the plate looking down its -z, tilted and spun.
  const Eigen::Matrix3d plate_from_camera_r =
      RotationFromEuler({RadFromDeg(tilt_deg), 0.0, RadFromDeg(spin_deg)}) *
      Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d position = plate_from_camera_r * Eigen::Vector3d(-offset_x_m, 0, -0.45);
  const Pose world_from_camera(plate_from_camera_r, position);
  Shot shot;
  shot.camera = optics.Model();
  shot.camera_from_plate = world_from_camera.inverse();
  shot.plate = scene.planes[0].pattern;
  const sim::RadianceImage radiance = renderer.RenderOptics(shot.camera, optics, world_from_camera);
  sim::NoiseOptions sensor;
  sensor.enabled = noise;
  shot.image = sim::ExposeImage(radiance, sensor, 5000.0, 0.0, 1.5, seed);
  return shot;
}

struct Errors {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  double rms = 0.0;
  double max = 0.0;
};

Errors Compare(const PlateDetection& d, const Shot& shot, bool corrected) {
  Errors e;
  double sum2 = 0.0;
  for (const DetectedMark& m : d.marks) {
    const int row = m.id / 7;
    const int col = m.id % 7;
    const auto truth2d =
        shot.plate.FindFeaturePoint("mark_" + std::to_string(row) + "_" + std::to_string(col));
    const Eigen::Vector3d truth(truth2d->truth.x(), truth2d->truth.y(), 0.0);
    const Eigen::Vector2d projected = *shot.camera.Project(shot.camera_from_plate * truth);
    const Eigen::Vector2d error = (corrected ? m.centre_px : m.ellipse_centre_px) - projected;
    e.mean += error;
    sum2 += error.squaredNorm();
    e.max = std::max(e.max, error.norm());
  }
  e.mean /= static_cast<double>(d.marks.size());
  e.rms = std::sqrt(sum2 / d.marks.size());
  return e;
}

TEST(PlateDetectionSim, FrontalPlateAllMarksSubpixel) {
  const Shot shot = Render(0.0, 10.0, 0.0, false, 1);
  const PlateDetection d = DetectCirclePlate(shot.image, CirclePlate{});
  if (const char* dump = std::getenv("WAYMARK_DUMP_PGM")) {
    std::ofstream out(dump, std::ios::binary);
    out << "P5\n" << shot.image.width << " " << shot.image.height << "\n255\n";
    out.write(reinterpret_cast<const char*>(shot.image.pixels.data()), shot.image.pixels.size());
  }
  ASSERT_TRUE(d.found) << d.message;
  EXPECT_EQ(d.marks.size(), 49u);
  const Errors raw = Compare(d, shot, false);
  std::cout << "frontal, noiseless: ellipse centres rms " << raw.rms << " px, max " << raw.max
            << "\n";
  EXPECT_LT(raw.rms, 0.05);
}

TEST(PlateDetectionSim, TiltedPlatePerspectiveCorrectionRemovesTheBias) {
  const Shot shot = Render(35.0, -25.0, 0.05, false, 2);
  PlateDetection d = DetectCirclePlate(shot.image, CirclePlate{});
  ASSERT_TRUE(d.found) << d.message;
  EXPECT_EQ(d.marks.size(), 49u);
  const Errors raw = Compare(d, shot, false);
  // The correction is given the true camera and pose here (calibration iterates to them).
  CorrectMarkCentres(d, CirclePlate{}, shot.camera, shot.camera_from_plate);
  const Errors corrected = Compare(d, shot, true);
  std::cout << "tilted 35 deg, noiseless: raw rms " << raw.rms << " px (bias " << raw.mean.norm()
            << "), corrected rms " << corrected.rms << " px (bias " << corrected.mean.norm()
            << "), max " << corrected.max << "\n";
  EXPECT_LT(corrected.rms, raw.rms);
  EXPECT_LT(corrected.rms, 0.05);
  EXPECT_LT(corrected.mean.norm(), 0.02);
}

TEST(PlateDetectionSim, NoisyDefocusedImageStaysSubpixel) {
  const Shot shot = Render(20.0, 70.0, -0.03, true, 3);
  PlateDetection d = DetectCirclePlate(shot.image, CirclePlate{});
  ASSERT_TRUE(d.found) << d.message;
  EXPECT_GE(d.marks.size(), 45u);
  CorrectMarkCentres(d, CirclePlate{}, shot.camera, shot.camera_from_plate);
  const Errors e = Compare(d, shot, true);
  std::cout << "tilted 20 deg, noise + defocus: rms " << e.rms << " px, max " << e.max << "\n";
  EXPECT_LT(e.rms, 0.1);
}

TEST(PlateDetectionSim, OrientationIsFoundWhateverTheSpin) {
  for (const double spin : {0.0, 90.0, 180.0, 270.0, 135.0}) {
    const Shot shot = Render(10.0, spin, 0.0, false, 4);
    const PlateDetection d = DetectCirclePlate(shot.image, CirclePlate{});
    ASSERT_TRUE(d.found) << "spin " << spin << ": " << d.message;
    // Identification is right when every mark lies on its own truth (within a pixel).
    EXPECT_LT(Compare(d, shot, false).max, 1.0) << "spin " << spin;
  }
}

bool HasReason(const PlateDetection& d, const std::string& text) {
  for (const auto& r : d.rejected) {
    if (r.reason.find(text) != std::string::npos) return true;
  }
  return false;
}

// Partial visibility: the plate shifted 200 mm to the right of the optical axis at 450 mm, so its
// right third (frame side and marks) lies outside the 1280-px image.
TEST(PlateDetectionSim, PlateCutByTheImageBorderIsIdentifiedFromFrameAndTriangle) {
  const Shot shot = Render(0.0, 0.0, 0.20, false, 5);  // P0 (triangle) at the visible bottom-left
  PlateDetection d = DetectCirclePlate(shot.image, CirclePlate{});
  ASSERT_TRUE(d.found) << d.message;
  EXPECT_TRUE(d.partial);
  EXPECT_LT(d.marks.size(), 49u);
  EXPECT_GE(d.marks.size(), 21u);  // at least three full columns
  const Errors raw = Compare(d, shot, false);
  EXPECT_LT(raw.max, 1.0);  // every mark is the one it claims to be
  CorrectMarkCentres(d, CirclePlate{}, shot.camera, shot.camera_from_plate);
  const Errors corrected = Compare(d, shot, true);
  std::cout << "cut by the border: " << d.marks.size() << " marks, corrected rms " << corrected.rms
            << " px, " << d.rejected.size() << " rejected\n";
  EXPECT_LT(corrected.rms, 0.05);
  EXPECT_TRUE(HasReason(d, "cut by the image border")) << d.rejected.size();
}

TEST(PlateDetectionSim, CutPlateIsNeverMisidentifiedWhateverTheSpin) {
  int found = 0;
  for (const double spin : {0.0, 90.0, 180.0, 270.0, 30.0}) {
    // Half the plate (frame side and three mark columns) outside the image.
    const Shot shot = Render(15.0, spin, 0.23, false, 6);
    const PlateDetection d = DetectCirclePlate(shot.image, CirclePlate{});
    std::cout << "cut plate, spin " << spin << ": "
              << (d.found ? std::to_string(d.marks.size()) + " marks identified" : d.message)
              << "\n";
    if (d.found) {
      ++found;
      EXPECT_LT(Compare(d, shot, false).max, 1.0) << "spin " << spin;
    } else {
      // Only an honest "cannot tell" is acceptable: the triangle's corner is out of view.
      EXPECT_NE(d.message.find("not identified"), std::string::npos)
          << "spin " << spin << ": " << d.message;
      EXPECT_TRUE(HasReason(d, "ambiguous")) << "spin " << spin;
    }
    if (spin == 0.0) {
      EXPECT_TRUE(d.found) << d.message;
    }
  }
  EXPECT_GE(found, 2);
}

TEST(PlateDetectionSim, SymmetricPlateWithoutItsTriangleInViewIsAmbiguous) {
  const Shot shot = Render(0.0, 180.0, 0.20, false, 7);  // P0 in the cut-off top-right corner
  const PlateDetection d = DetectCirclePlate(shot.image, CirclePlate{});
  EXPECT_FALSE(d.found);
  EXPECT_NE(d.message.find("not identified"), std::string::npos) << d.message;
  EXPECT_TRUE(d.marks.empty());
}

TEST(PlateDetectionSim, PlateMostlyOutsideTheImageIsReported) {
  const Shot shot = Render(0.0, 0.0, 0.29, false, 8);  // only a sliver of the plate in view
  const PlateDetection d = DetectCirclePlate(shot.image, CirclePlate{});
  EXPECT_FALSE(d.found);
  EXPECT_FALSE(d.message.empty());
  EXPECT_TRUE(d.marks.empty());
}

}  // namespace
}  // namespace waymark
