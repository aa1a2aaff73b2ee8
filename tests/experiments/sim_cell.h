// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A simulated cell for experiments and integration tests: the simulated UR10 carrying the
// simulated stereo pair above a calibration plate on the table, the robot started where the left
// camera looks down at the plate from 450 mm. Ground truth stays in here (scenario, true robot).

#include <memory>

#include "engine/camera/stereo_rig.h"
#include "engine/sim/scenario.h"
#include "engine/sim/sim_robot.h"
#include "engine/sim/simulated_camera_pair.h"

namespace waymark::experiments {

struct SimCellOptions {
  int width_px = 2560;  // camera resolution; the field of view is kept when smaller
  int height_px = 2048;
  bool perfect_robot = false;
  std::uint64_t seed = 1;
};

struct SimCell {
  sim::Scenario scenario;
  std::unique_ptr<sim::SimulatedRobot> robot;
  std::unique_ptr<sim::SimulatedCameraPair> cameras;
  StereoRig rig;  // the true rig (stands in for a finished stereo calibration)
};

SimCell MakePlateCell(const SimCellOptions& options);

}  // namespace waymark::experiments
