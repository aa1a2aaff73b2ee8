// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The 3D scene of the simulated demo workstation, built from its summary (app::DemoWorkstation,
// read from resources/demo/scenario.json, the file the simulated cameras render): table, part,
// markers, robot, camera frustums, frames.
//
// The table size, the part (its CAD mesh at its true pose), the markers (ids, sizes, poses;
// textured with the FPM pattern of engine/pattern/fpm_pattern.h) and the camera mounting
// (Table 34 hand-eye, Table 9 stereo) all come from the summary; robot links come from
// engine/robot's nominal UR10 kinematics at a fixed demo pose.
// World frame = workstation (table) frame, z up, table top at z = 0. Metres.

#include <array>
#include <vector>

#include "app/common/demo_workstation.h"
#include "engine/geometry/pose.h"
#include "widgets/view3d/scene_snapshots.h"

namespace waymark::gui {

// base_from_link for the nominal UR10 (engine/robot): the base, then the frame after each of the
// six joints (the last one is the flange). Radians.
std::vector<Pose> NominalUr10LinkFrames(const std::array<double, 6>& joints_rad);

// The demo cell: robot docked beside the table, looking down at the part.
widgets::view3d::CellSnapshot BuildDemoCellSnapshot(const app::DemoWorkstation& workstation);

// The part's centre in the world frame (where the 3D view test looks for its colour).
Eigen::Vector3d DemoPartCentreInWorld(const app::DemoWorkstation& workstation);

// Side of a marker's texture in the 3D view, px (a sub-marker disc spans 0.28 of it).
inline constexpr int kMarkerTexturePx = 256;

// The texture the 3D view puts on a marker quad: the marker's printed pattern over its black
// square, kMarkerTexturePx square. Row 0 is the marker's +y edge, column 0 its -x edge (the view's
// texture convention: the marker as seen from the front). FPM markers get the FPM pattern,
// ARTM markers the square marker pattern.
Image8 DemoMarkerTexture(const app::DemoMarker& marker);

}  // namespace waymark::gui
