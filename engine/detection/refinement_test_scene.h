// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Test helper of the contour / edge / refinement tests: the demo part rendered by the simulator
// at a small resolution (same field of view as the thesis cameras), with its true pose.

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>

#include "engine/cad/mesh.h"
#include "engine/camera/camera_model.h"
#include "engine/camera/frame_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/geometry/pose.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace waymark::detection::testing {

struct TestSceneOptions {
  int width_px = 640;  // both cameras; the field of view of the 2560 x 2048 sensor
  int height_px = 512;
  bool draw_cad = true;   // draw the CAD model itself (exactness) or the "real part" (realism)
  bool noise = false;     // sensor noise
  bool defocus = false;   // thin-lens blur
  bool patterns = false;  // keep the scenario's markers and plate (clutter)
  bool draw_part = true;  // false: the workstation without the part
  // Left camera: tilt (deg) of the viewing direction from the part's -z axis, about the part's
  // y axis, and distance from the part's origin; tilt < 0 keeps the scenario's view.
  double tilt_deg = -1.0;
  double distance_m = 0.47;
  std::uint64_t seed = 7;
  int edge_samples_per_axis = 6;  // renderer scanlines per edge pixel (the scenario's 6 leaves
                                  // up to 1/12 px coverage error on near-axis edges)
};

struct TestScene {
  sim::Scenario scenario;
  CameraModel left_camera;
  CameraModel right_camera;
  StereoRig rig;
  Pose left_from_object;  // true pose of the part in the left camera
  Image8 left;
  Image8 right;
};

// world_from_camera looking from `eye` at `target` (camera z forward, y down).
inline Pose LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                   const Eigen::Vector3d& up_hint) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(up_hint).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return Pose(r, eye);
}

inline TestScene MakeTestScene(const TestSceneOptions& o = {}) {
  TestScene t;
  sim::Scenario& s = t.scenario;
  s = sim::DefaultScenario();
  sim::SetResolution(s, o.width_px, o.height_px);
  s.seed = o.seed;
  s.noise.enabled = o.noise;
  s.render.defocus = o.defocus;
  s.render.edge_samples_per_axis = o.edge_samples_per_axis;
  if (std::getenv("COARSE1")) s.render.coarse_step_px = 1;
  if (std::getenv("NOSHADOW")) s.render.shadows = false;
  if (!o.patterns) s.workstation.patterns.clear();
  if (o.draw_cad) s.workstation.parts[0].real_model = "builtin:demo_cad";
  const Pose world_from_object = s.workstation.parts[0].world_from_object;
  if (!o.draw_part) s.workstation.parts.clear();
  Pose world_from_left = s.world_from_camera_view;
  if (o.tilt_deg >= 0.0) {
    const double a = o.tilt_deg * M_PI / 180.0;
    const Eigen::Vector3d eye_in_object =
        o.distance_m * Eigen::Vector3d(std::sin(a), 0.0, std::cos(a));
    // Aim a little off the origin so that the whole part stays in view.
    const Eigen::Vector3d target_in_object(0.015, 0.005, -0.01);
    world_from_left =
        world_from_object * LookAt(eye_in_object, target_in_object, Eigen::Vector3d(0.0, 1.0, 0.0));
  }
  const sim::Scene scene = sim::BuildScene(s);
  const sim::Renderer renderer(scene, s.render);
  t.left_camera = s.rig.left.Model();
  t.right_camera = s.rig.right.Model();
  t.rig = StereoRig(t.left_camera, t.right_camera, s.right_from_left());
  t.left_from_object = world_from_left.inverse() * world_from_object;
  const Pose world_from_right = world_from_left * s.rig.left_from_right;
  const auto expose = [&](const CameraModel& camera, const sim::CameraOptions& optics,
                          const Pose& world_from_camera, std::uint64_t seed) {
    const sim::RadianceImage radiance = renderer.RenderOptics(camera, optics, world_from_camera);
    return sim::ExposeImage(radiance, s.noise, s.exposure.exposure_us, s.exposure.gain_db,
                            s.exposure.electrons_per_us, seed);
  };
  t.left = expose(t.left_camera, s.rig.left, world_from_left, o.seed * 2 + 1);
  t.right = expose(t.right_camera, s.rig.right, world_from_right, o.seed * 2 + 2);
  return t;
}

}  // namespace waymark::detection::testing
