// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Rendering of one planar marker pattern for the marker detection tests: the pattern on a plane
// 2 mm above a grey table, seen by a small camera from a given distance, tilt and spin.

#include <cstdint>
#include <cstdlib>
#include <fstream>

#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scene.h"

namespace waymark {

struct View {
  double distance_m = 0.45;
  double tilt_deg = 0.0;  // about the pattern's x axis
  double spin_deg = 0.0;  // about the pattern's normal
  double offset_x_m = 0.0;
  double offset_y_m = 0.0;
};

struct Shot {
  Image8 image;
  CameraModel camera;
  Pose camera_from_plane;
};

inline sim::CameraOptions SmallCamera(int width = 640, int height = 512) {
  sim::CameraOptions optics;
  optics.width_px = width;
  optics.height_px = height;
  optics.pixel_size_um = 10.0;
  optics.distortion = Distortion{-0.12, 0.09, -0.01, 2e-4, -1e-4};
  return optics;
}

inline sim::NoiseOptions Sensor(bool noise) {
  sim::NoiseOptions sensor;
  sensor.enabled = noise;
  return sensor;
}

// The pattern (plane frame = world) seen from `world_from_camera`.
inline Shot RenderFrom(const pattern::PlanarPattern& pattern, const Pose& world_from_camera,
                       bool noise, std::uint64_t seed,
                       const sim::CameraOptions& optics = SmallCamera()) {
  sim::Scene scene;
  sim::ScenePlane plane;
  plane.name = "marker";
  plane.world_from_plane = Pose::Identity();
  plane.pattern = pattern;
  plane.pattern.Prepare();
  scene.planes.push_back(plane);
  sim::ScenePlane table;
  table.name = "table";
  table.world_from_plane = Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.002));
  table.pattern = pattern::MakeUniformPlane("table", 2000, 2000, 0.35);
  scene.planes.push_back(table);
  scene.lights.push_back(sim::LightOptions{});
  sim::RenderOptions render;
  render.defocus = noise;
  sim::Renderer renderer(scene, render);
  Shot shot;
  shot.camera = optics.Model();
  shot.camera_from_plane = world_from_camera.inverse();
  const sim::RadianceImage radiance = renderer.RenderOptics(shot.camera, optics, world_from_camera);
  shot.image = sim::ExposeImage(radiance, Sensor(noise), 5000.0, 0.0, 1.5, seed);
  if (const char* dump = std::getenv("WAYMARK_DUMP_PGM")) {
    std::ofstream out(dump, std::ios::binary);
    out << "P5\n" << shot.image.width << " " << shot.image.height << "\n255\n";
    out.write(reinterpret_cast<const char*>(shot.image.pixels.data()),
              static_cast<std::streamsize>(shot.image.pixels.size()));
  }
  return shot;
}

// Camera pose of a view: looking down the pattern's -z from `distance_m`, tilted about the
// pattern's x axis and spun about its normal, shifted by the offsets in the pattern plane.
inline Pose WorldFromCamera(const View& view) {
  const Eigen::Matrix3d plane_from_camera_r =
      RotationFromEuler({RadFromDeg(view.tilt_deg), 0.0, RadFromDeg(view.spin_deg)}) *
      Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d position = Eigen::Vector3d(view.offset_x_m, view.offset_y_m, 0.0) +
                                   plane_from_camera_r * Eigen::Vector3d(0, 0, -view.distance_m);
  return Pose(plane_from_camera_r, position);
}

inline Shot Render(const pattern::PlanarPattern& pattern, const View& view, bool noise,
                   std::uint64_t seed, const sim::CameraOptions& optics = SmallCamera()) {
  return RenderFrom(pattern, WorldFromCamera(view), noise, seed, optics);
}

}  // namespace waymark
