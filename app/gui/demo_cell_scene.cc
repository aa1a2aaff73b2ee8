// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/gui/demo_cell_scene.h"

#include <cmath>
#include <numbers>

#include "engine/cad/mesh.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/pattern/fpm_pattern.h"
#include "engine/pattern/planar_pattern.h"
#include "engine/robot/kinematics.h"

namespace waymark::gui {
namespace {

using widgets::view3d::CameraFrustum;
using widgets::view3d::CellSnapshot;
using widgets::view3d::LabelledFrame;
using widgets::view3d::MarkerQuad;

// Joint angles of the demo pose: flange pointing down, 0.59 m above the base plane, 0.79 m in
// front of the base (nominal kinematics), which puts it right above the part.
constexpr std::array<double, 6> kDemoJointsDeg = {180.0, -80.0, 85.0, -95.0, -90.0, 0.0};

// Robot base on the mobile platform beside the table's -x edge, platform top at table height.
// Not yet from the scenario: its docking pose (world_from_base) and view pose would need the
// joints that reach that view, and engine/robot has no inverse kinematics yet; the live camera
// view renders from the scenario's view pose (view_world_from_camera).
const Eigen::Vector3d kBaseInWorld(-0.792, -0.164, 0.0);

}  // namespace

Image8 DemoMarkerTexture(const app::DemoMarker& marker) {
  // The pattern the renderer draws for this marker (nominal geometry, no print tolerance).
  const pattern::PlanarPattern pattern =
      marker.type == "fpm" ? pattern::MakeFpmMarker(marker.id, marker.size_mm, 0.0, 0)
                           : pattern::MakeSquareMarker(marker.id, marker.size_mm, 0.0, 0);
  const double half = MFromMm(marker.size_mm) / 2.0;
  const double step = 2.0 * half / kMarkerTexturePx;
  Image8 image(kMarkerTexturePx, kMarkerTexturePx, 255);
  for (int row = 0; row < kMarkerTexturePx; ++row) {
    for (int col = 0; col < kMarkerTexturePx; ++col) {
      const Eigen::Vector2d p(-half + (col + 0.5) * step, half - (row + 0.5) * step);
      const auto reflectance = pattern.Reflectance(p);
      image.at(col, row) =
          static_cast<std::uint8_t>(std::lround(255.0 * reflectance.value_or(1.0)));
    }
  }
  return image;
}

std::vector<Pose> NominalUr10LinkFrames(const std::array<double, 6>& joints_rad) {
  const robot::Ur10Kinematics kinematics;  // nominal UR10, as the controller reports it
  const std::array<Pose, 7> frames = kinematics.LinkFrames(joints_rad);
  return std::vector<Pose>(frames.begin(), frames.end());
}

Eigen::Vector3d DemoPartCentreInWorld(const app::DemoWorkstation& workstation) {
  Require(workstation.part_cad_mesh != nullptr, "DemoWorkstation.part_cad_mesh must not be null");
  const cad::Mesh& mesh = *workstation.part_cad_mesh;
  return workstation.world_from_part * Eigen::Vector3d(0.5 * (mesh.BoundsMin() + mesh.BoundsMax()));
}

CellSnapshot BuildDemoCellSnapshot(const app::DemoWorkstation& workstation) {
  CellSnapshot cell;
  cell.workstation.world_from_table = Pose::Identity();
  cell.workstation.length_m = MFromMm(workstation.table_size_mm[0]);
  cell.workstation.width_m = MFromMm(workstation.table_size_mm[1]);
  cell.workstation.height_m = 0.75;

  // Part: the scenario part's CAD mesh at its true pose (the thesis's asymmetric part, chamfered
  // hole at its origin on the top face).
  Require(workstation.part_cad_mesh != nullptr, "DemoWorkstation.part_cad_mesh must not be null");
  const cad::Mesh& mesh = *workstation.part_cad_mesh;
  cell.part.world_from_object = workstation.world_from_part;
  cell.part.vertices_in_object = mesh.vertices();
  for (const cad::Triangle& t : mesh.triangles()) {
    cell.part.triangles.push_back(
        {static_cast<int>(t.a), static_cast<int>(t.b), static_cast<int>(t.c)});
  }

  for (const app::DemoMarker& marker : workstation.markers) {
    MarkerQuad quad;
    quad.id = marker.id;
    quad.size_m = MFromMm(marker.size_mm);
    // Where the scenario puts it (the demo's sheets lie 1 mm above the table top, so the quad
    // does not fight with the table's face).
    quad.world_from_marker = marker.world_from_marker;
    quad.pattern = DemoMarkerTexture(marker);
    cell.markers.markers.push_back(std::move(quad));
  }

  std::array<double, 6> joints{};
  for (std::size_t i = 0; i < 6; ++i) joints[i] = RadFromDeg(kDemoJointsDeg[i]);
  const std::vector<Pose> base_from_link = NominalUr10LinkFrames(joints);
  const Pose world_from_base(Eigen::Matrix3d::Identity(), kBaseInWorld);
  for (const Pose& link : base_from_link) {
    cell.robot.world_from_link.push_back(Pose(world_from_base.isometry() * link.isometry()));
  }
  const Pose world_from_flange = cell.robot.world_from_link.back();

  // The stereo pair mounted as the demo scenario's rig: flange_from_camera (Table 34) and
  // left_from_right (Table 9). Thesis camera: 2560 x 2048 px, 5 um pixels, 12.5 mm lens.
  const Eigen::Isometry3d flange_from_left = workstation.rig.flange_from_left.isometry();
  const Eigen::Isometry3d left_from_right = workstation.rig.left_from_right.isometry();
  for (int side = 0; side < 2; ++side) {
    const Eigen::Isometry3d flange_from_camera =
        side == 0 ? flange_from_left : Eigen::Isometry3d(flange_from_left * left_from_right);
    CameraFrustum camera;
    camera.world_from_camera = Pose(world_from_flange.isometry() * flange_from_camera);
    camera.far_m = 0.45;                               // the focus distance
    if (side == 1) camera.color = {0.95, 0.45, 0.85};  // left yellow, right pink
    cell.cameras.cameras.push_back(camera);
  }

  // An example approach of the TCP from its current position to 100 mm above the part.
  const Eigen::Vector3d tcp = world_from_flange.translation();
  const Eigen::Vector3d above_part =
      workstation.world_from_part.translation() + Eigen::Vector3d(0.0, 0.0, 0.1);
  for (int i = 0; i <= 10; ++i) {
    const double s = i / 10.0;
    Eigen::Vector3d p = (1.0 - s) * tcp + s * above_part;
    p.z() += 0.05 * std::sin(std::numbers::pi * s);  // a gentle arc
    cell.tcp_path.points_in_world.push_back(p);
  }

  cell.frames.frames = {
      LabelledFrame{"workstation", Pose::Identity(), 0.15},
      LabelledFrame{"base", world_from_base, 0.15},
      LabelledFrame{"flange", world_from_flange, 0.08},
      LabelledFrame{"camera", cell.cameras.cameras.front().world_from_camera, 0.06},
      LabelledFrame{"object", workstation.world_from_part, 0.08},
  };
  return cell;
}

}  // namespace waymark::gui
