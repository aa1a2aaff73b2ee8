// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The 3D scene of the simulated demo workstation, built from its summary
// (resources/demo/workstation.json): table, part, markers, robot, camera frustums, frames.
//
// Robot links come from engine/robot's nominal UR10 kinematics, the part is the demo part's CAD
// mesh, the camera mounting is the simulator's demo rig (Table 34 hand-eye, Table 9 stereo), and
// the markers show the simulator's marker patterns (placeholders until engine/markers defines
// the real 3D markers).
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

}  // namespace waymark::gui
