// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/gui/demo_cell_scene.h"

#include <cmath>
#include <numbers>

#include "engine/core/units.h"

namespace waymark::gui {
namespace {

using widgets::view3d::CameraFrustum;
using widgets::view3d::CellSnapshot;
using widgets::view3d::LabelledFrame;
using widgets::view3d::MarkerQuad;

// Nominal UR10 DH parameters (Universal Robots, "DH parameters for calculations of kinematics").
constexpr std::array<double, 6> kUr10D = {0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922};
constexpr std::array<double, 6> kUr10A = {0.0, -0.612, -0.5723, 0.0, 0.0, 0.0};
constexpr std::array<double, 6> kUr10Alpha = {std::numbers::pi / 2,  0.0, 0.0, std::numbers::pi / 2,
                                              -std::numbers::pi / 2, 0.0};

// Joint angles of the demo pose: flange pointing down, 0.59 m above the base plane, 0.79 m in
// front of the base (nominal kinematics), which puts it right above the part.
constexpr std::array<double, 6> kDemoJointsDeg = {180.0, -80.0, 85.0, -95.0, -90.0, 0.0};

// Robot base on the mobile platform beside the table's -x edge, platform top at table height.
const Eigen::Vector3d kBaseInWorld(-0.792, -0.164, 0.0);

Pose DhTransform(double theta, double d, double a, double alpha) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
  t.translate(Eigen::Vector3d(0.0, 0.0, d));
  t.translate(Eigen::Vector3d(a, 0.0, 0.0));
  t.rotate(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
  return Pose(t);
}

// Placeholder marker texture: a ring, a centre dot and the id in 4 x 2 bit cells. NOT the real
// fiducial pattern (engine/markers will render those).
Image8 PlaceholderMarkerPattern(int id) {
  constexpr int kSize = 64;
  Image8 image(kSize, kSize, 255);
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const double r = std::hypot(x - 31.5, y - 31.5);
      if ((r > 24.0 && r < 30.0) || r < 5.0) image.at(x, y) = 0;
    }
  }
  for (int bit = 0; bit < 8; ++bit) {
    if (((id >> bit) & 1) == 0) continue;
    const int cx = 14 + (bit % 4) * 10;
    const int cy = bit < 4 ? 16 : 44;
    for (int y = cy - 3; y <= cy + 3; ++y) {
      for (int x = cx - 3; x <= cx + 3; ++x) image.at(x, y) = 0;
    }
  }
  return image;
}

}  // namespace

std::vector<Pose> NominalUr10LinkFrames(const std::array<double, 6>& joints_rad) {
  std::vector<Pose> frames;
  Pose base_from_link = Pose::Identity(Frame::Base(), Frame::Base());
  frames.push_back(base_from_link);
  for (std::size_t i = 0; i < 6; ++i) {
    base_from_link =
        Pose(base_from_link.isometry() *
             DhTransform(joints_rad[i], kUr10D[i], kUr10A[i], kUr10Alpha[i]).isometry());
    frames.push_back(base_from_link);
  }
  return frames;
}

Eigen::Vector3d DemoPartCentreInWorld(const app::DemoWorkstation& workstation) {
  return Eigen::Vector3d(0.0, 0.0, 0.5 * workstation.part_size_mm[2] / 1000.0);
}

CellSnapshot BuildDemoCellSnapshot(const app::DemoWorkstation& workstation) {
  CellSnapshot cell;
  cell.workstation.world_from_table = Pose::Identity();
  cell.workstation.length_m = 1.2;
  cell.workstation.width_m = 0.8;
  cell.workstation.height_m = 0.75;

  // Part: a box of the summary's size standing on the table, object frame at its bottom centre.
  const double lx = workstation.part_size_mm[0] / 1000.0;
  const double ly = workstation.part_size_mm[1] / 1000.0;
  const double lz = workstation.part_size_mm[2] / 1000.0;
  cell.part.world_from_object = Pose::Identity();
  for (int i = 0; i < 8; ++i) {
    cell.part.vertices_in_object.emplace_back((i & 1) ? 0.5 * lx : -0.5 * lx,
                                              (i & 2) ? 0.5 * ly : -0.5 * ly, (i & 4) ? lz : 0.0);
  }
  // Two outward-facing triangles per face (counter-clockwise seen from outside).
  cell.part.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                         {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};

  for (const app::DemoMarker& marker : workstation.markers) {
    MarkerQuad quad;
    quad.id = marker.id;
    quad.size_m = marker.size_mm / 1000.0;
    // 0.5 mm above the table top so the quad does not fight with the table's face.
    quad.world_from_marker =
        Pose(Eigen::Matrix3d::Identity(),
             Eigen::Vector3d(marker.x_mm / 1000.0, marker.y_mm / 1000.0, 0.0005));
    quad.pattern = PlaceholderMarkerPattern(marker.id);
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

  // Nominal stereo mounting: cameras 57 mm either side of the flange axis, 80 mm in front of the
  // flange face, each turned 6.85 deg towards the other (13.7 deg convergence), looking along the
  // flange's z axis. Thesis camera: 2560 x 2048 px, 5 um pixels, 12.5 mm lens -> f = 2500 px.
  const double half_convergence = RadFromDeg(13.7 / 2.0);
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? -1.0 : 1.0;
    Eigen::Isometry3d flange_from_camera = Eigen::Isometry3d::Identity();
    flange_from_camera.translate(Eigen::Vector3d(sign * 0.057, 0.0, 0.08));
    flange_from_camera.rotate(
        Eigen::AngleAxisd(-sign * half_convergence, Eigen::Vector3d::UnitY()));
    CameraFrustum camera;
    camera.world_from_camera = Pose(world_from_flange.isometry() * flange_from_camera);
    camera.far_m = 0.45;                               // the focus distance
    if (side == 1) camera.color = {0.95, 0.45, 0.85};  // left yellow, right pink
    cell.cameras.cameras.push_back(camera);
  }

  // An example approach of the TCP from its current position to 100 mm above the part.
  const Eigen::Vector3d tcp = world_from_flange.translation();
  const Eigen::Vector3d above_part(0.0, 0.0, lz + 0.1);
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
      LabelledFrame{"object", Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, lz)), 0.08},
  };
  return cell;
}

}  // namespace waymark::gui
