// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A simulated cell for experiments and integration tests: the simulated UR10 carrying the
// simulated stereo pair above a calibration plate on the table, the robot started where the left
// camera looks down at the plate from 450 mm. Ground truth stays in here (scenario, true robot).

#include <memory>
#include <optional>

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
  // Rig, noise, robot errors of the cell (its workstation is replaced by the flat plate, its
  // seed and resolution by the fields above); nullopt: sim::DefaultScenario().
  std::optional<sim::Scenario> scenario;
};

struct SimCell {
  sim::Scenario scenario;
  std::unique_ptr<sim::SimulatedRobot> robot;
  std::unique_ptr<sim::SimulatedCameraPair> cameras;
  StereoRig rig;  // the true rig (stands in for a finished stereo calibration)
};

SimCell MakePlateCell(const SimCellOptions& options);

// A cell of any scenario (its resolution, rig, robot errors and seed as they are): the robot
// started where the left camera is at `world_from_left_start` (the elbow-up IK solution), the
// cameras rendering the scenario from the robot's true pose. Two cells of one scenario seed have
// the same robot (its error model derives from the seed), so a hand-eye calibrated in a plate
// cell serves a cell of another workstation. Throws std::invalid_argument when the start pose is
// not reachable.
SimCell MakeRobotCell(const sim::Scenario& scenario, const Pose& world_from_left_start,
                      bool perfect_robot);

}  // namespace waymark::experiments
