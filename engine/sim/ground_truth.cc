// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/ground_truth.h"

#include <nlohmann/json.hpp>

#include "engine/core/units.h"

namespace waymark::sim {
namespace {

using Json = nlohmann::ordered_json;

Json PoseJson(const Pose& pose) {
  const Vector6d p = pose.ToXyzMmEulerDeg();
  return Json{{"xyz_mm", {p[0], p[1], p[2]}}, {"abg_deg", {p[3], p[4], p[5]}}};
}

Json CameraJson(const CameraModel& c) {
  const Intrinsics& k = c.intrinsics();
  const Distortion& d = c.distortion();
  return Json{{"width_px", c.width()},
              {"height_px", c.height()},
              {"fx_px", k.fx},
              {"fy_px", k.fy},
              {"cx_px", k.cx},
              {"cy_px", k.cy},
              {"skew_px", k.skew},
              {"k1", d.k1},
              {"k2", d.k2},
              {"k3", d.k3},
              {"p1", d.p1},
              {"p2", d.p2}};
}

Json PixelJson(const CameraModel& camera, const Pose& camera_from_world,
               const Eigen::Vector3d& p_world) {
  const auto px = camera.Project(camera_from_world * p_world);
  if (!px || !camera.Contains(*px)) return nullptr;
  return Json::array({px->x(), px->y()});
}

}  // namespace

GroundTruth ComputeGroundTruth(const Scenario& scenario, const Scene& scene,
                               const Pose& world_from_left) {
  GroundTruth t;
  t.left = scenario.rig.left.Model();
  t.right = scenario.rig.right.Model();
  t.right_from_left = scenario.right_from_left();
  t.flange_from_camera = scenario.rig.flange_from_camera;
  t.world_from_left = world_from_left;
  t.world_from_right = world_from_left * scenario.rig.left_from_right;
  for (const auto& plane : scene.planes) {
    PlaneTruth p;
    p.name = plane.name;
    p.world_from_plane = plane.world_from_plane;
    for (const auto& f : plane.pattern.feature_points()) {
      p.features.push_back(
          {f.name, f.nominal, f.truth,
           plane.world_from_plane * Eigen::Vector3d(f.truth.x(), f.truth.y(), 0.0)});
    }
    t.planes.push_back(std::move(p));
  }
  for (const auto& part : scene.parts) t.parts.push_back({part.name, part.world_from_object});
  return t;
}

std::string GroundTruthToJson(const GroundTruth& t) {
  const Pose left_from_world = t.world_from_left.inverse();
  const Pose right_from_world = t.world_from_right.inverse();
  Json j;
  j["cameras"] = {{"left", CameraJson(t.left)}, {"right", CameraJson(t.right)}};
  j["right_from_left"] = PoseJson(t.right_from_left);
  j["left_from_right"] = PoseJson(t.right_from_left.inverse());
  j["flange_from_camera"] = PoseJson(t.flange_from_camera);
  j["world_from_left"] = PoseJson(t.world_from_left);
  j["world_from_right"] = PoseJson(t.world_from_right);
  Json planes = Json::array();
  for (const auto& p : t.planes) {
    Json features = Json::array();
    for (const auto& f : p.features) {
      features.push_back(
          {{"name", f.name},
           {"nominal_in_plane_mm",
            {MmFromM(f.nominal_in_plane.x()), MmFromM(f.nominal_in_plane.y())}},
           {"true_in_plane_mm", {MmFromM(f.true_in_plane.x()), MmFromM(f.true_in_plane.y())}},
           {"true_in_world_mm",
            {MmFromM(f.true_in_world.x()), MmFromM(f.true_in_world.y()),
             MmFromM(f.true_in_world.z())}},
           {"left_px", PixelJson(t.left, left_from_world, f.true_in_world)},
           {"right_px", PixelJson(t.right, right_from_world, f.true_in_world)}});
    }
    planes.push_back({{"name", p.name},
                      {"world_from_plane", PoseJson(p.world_from_plane)},
                      {"left_from_plane", PoseJson(left_from_world * p.world_from_plane)},
                      {"features", features}});
  }
  j["planes"] = planes;
  Json parts = Json::array();
  for (const auto& p : t.parts) {
    parts.push_back({{"name", p.name},
                     {"world_from_object", PoseJson(p.world_from_object)},
                     {"left_from_object", PoseJson(left_from_world * p.world_from_object)}});
  }
  j["parts"] = parts;
  return j.dump(2) + "\n";
}

}  // namespace waymark::sim
