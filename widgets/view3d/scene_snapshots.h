// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Snapshots of what the 3D cell view shows: plain value types, one per kind of data, that the
// scene adapters (view3d internals) turn into VTK actors. No VTK here, so pages and tests can
// build scenes without VTK headers.
//
// Frames and units: every pose is world_from_<thing> in metres, where "world" is the frame the
// scene is drawn in (the workstation/simulator world frame, z up). Colours are linear RGB in
// [0, 1].

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/camera/frame_pair.h"
#include "engine/geometry/pose.h"

namespace waymark::widgets::view3d {

struct Rgb {
  double r = 0.8;
  double g = 0.8;
  double b = 0.8;
};

// The workstation table: a box whose top face lies at z = 0 of world_from_table's frame,
// centred on its origin.
struct WorkstationSnapshot {
  Pose world_from_table;
  double length_m = 1.2;   // along x of the table frame
  double width_m = 0.8;    // along y
  double height_m = 0.75;  // below the top face
  Rgb color{0.55, 0.57, 0.6};
};

// The robot: one pose per link frame, base first (the UR10's base, shoulder, upper arm ... flange),
// as the kinematics returns them. Consecutive link origins are joined by cylinders.
struct RobotSnapshot {
  std::vector<Pose> world_from_link;  // base first, flange last; empty = robot hidden
  double link_radius_m = 0.045;       // radius of the drawn links
  Rgb color{0.3, 0.55, 0.8};
};

// One camera's viewing pyramid from its pinhole parameters.
struct CameraFrustum {
  Pose world_from_camera;  // camera frame: z along the optical axis, x right, y down
  int width_px = 2560;
  int height_px = 2048;
  double fx_px = 2500.0;  // focal length, pixels
  double fy_px = 2500.0;
  double cx_px = 1279.5;  // principal point, pixels
  double cy_px = 1023.5;
  double far_m = 0.45;  // the pyramid is drawn up to this depth (e.g. the focus distance)
  Rgb color{1.0, 0.85, 0.2};
};

struct CameraFrustumsSnapshot {
  std::vector<CameraFrustum> cameras;  // left then right; empty = hidden
};

// A planar marker: a square of side size_m centred on its frame's origin in the frame's x-y
// plane, textured with `pattern` (row 0 at +y, i.e. the image's top edge points along +y).
struct MarkerQuad {
  int id = 0;
  Pose world_from_marker;
  double size_m = 0.06;
  Image8 pattern;  // grey pattern; empty = plain white square
};

struct MarkersSnapshot {
  std::vector<MarkerQuad> markers;
};

// A triangle mesh (the CAD part) at its pose.
struct PartSnapshot {
  Pose world_from_object;
  std::vector<Eigen::Vector3d> vertices_in_object;  // metres
  std::vector<std::array<int, 3>> triangles;        // indices into vertices_in_object
  Rgb color{0.95, 0.5, 0.1};
};

// The tool centre point's path, a polyline in world coordinates.
struct TcpPathSnapshot {
  std::vector<Eigen::Vector3d> points_in_world;  // metres; fewer than 2 = hidden
  Rgb color{0.2, 0.9, 0.4};
  double line_width_px = 2.0;
};

// Coordinate frames drawn as x (red), y (green), z (blue) axes with a label.
struct LabelledFrame {
  std::string label;  // shown at the tip of the x axis; may be empty
  Pose world_from_frame;
  double axis_length_m = 0.1;
};

struct FramesSnapshot {
  std::vector<LabelledFrame> frames;
};

// A whole cell at once (what a page usually sets).
struct CellSnapshot {
  WorkstationSnapshot workstation;
  RobotSnapshot robot;
  CameraFrustumsSnapshot cameras;
  MarkersSnapshot markers;
  PartSnapshot part;
  TcpPathSnapshot tcp_path;
  FramesSnapshot frames;
};

}  // namespace waymark::widgets::view3d
