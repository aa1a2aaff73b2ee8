// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The 3D scene of the simulated demo workstation, built from its summary
// (resources/demo/workstation.json): table, part, markers, robot, camera frustums, frames.
//
// STAND-INS until the engine provides the real data (each is marked below):
//  - robot links come from the nominal UR10 DH parameters computed here, until engine/robot's
//    LinkFrames(joints) exists;
//  - the camera mounting (flange_from_camera) is the thesis's nominal geometry (114 mm baseline,
//    13.7 deg convergence), until a hand-eye calibration or the simulator scenario supplies it;
//  - the part is a box of the summary's size, until the CAD mesh is loaded;
//  - marker textures are generated placeholder patterns, until engine/markers draws the real ones.
// World frame = workstation (table) frame, z up, table top at z = 0. Metres.

#include <array>
#include <vector>

#include "app/common/demo_workstation.h"
#include "engine/geometry/pose.h"
#include "widgets/view3d/scene_snapshots.h"

namespace waymark::gui {

// base_from_link for the nominal UR10 (standard DH, Universal Robots' published values): the
// base, then the frame after each of the six joints (the last one is the flange). Radians.
std::vector<Pose> NominalUr10LinkFrames(const std::array<double, 6>& joints_rad);

// The demo cell: robot docked beside the table, looking down at the part.
widgets::view3d::CellSnapshot BuildDemoCellSnapshot(const app::DemoWorkstation& workstation);

// The part's centre in the world frame (where the 3D view test looks for its colour).
Eigen::Vector3d DemoPartCentreInWorld(const app::DemoWorkstation& workstation);

}  // namespace waymark::gui
