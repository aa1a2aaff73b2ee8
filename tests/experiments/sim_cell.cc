// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/sim_cell.h"

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/robot/kinematics.h"

namespace waymark::experiments {

SimCell MakePlateCell(const SimCellOptions& options) {
  sim::Scenario s = options.scenario.value_or(sim::DefaultScenario());
  s.seed = options.seed;
  if (options.width_px != s.rig.left.width_px || options.height_px != s.rig.left.height_px) {
    sim::SetResolution(s, options.width_px, options.height_px);
  }
  s.workstation.parts.clear();
  std::vector<sim::PatternPlacement> plates;
  for (const auto& p : s.workstation.patterns) {
    if (p.kind == sim::PatternKind::kCalibrationPlate) plates.push_back(p);
  }
  Require(!plates.empty(), "the plate cell's scenario has no calibration plate");
  plates.front().world_from_plane =
      Pose(RotationFromEuler({0, 0, RadFromDeg(10)}), Eigen::Vector3d(0.0, -0.05, 0.001));
  s.workstation.patterns = {plates.front()};

  const Pose world_from_camera =
      plates.front().world_from_plane *
      Pose(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix(),
           Eigen::Vector3d(-0.057, 0.0, 0.45));
  return MakeRobotCell(s, world_from_camera, options.perfect_robot);
}

SimCell MakeRobotCell(const sim::Scenario& scenario, const Pose& world_from_left_start,
                      bool perfect_robot) {
  SimCell cell;
  cell.scenario = scenario;
  const sim::Scenario& s = cell.scenario;
  const Pose x_true = s.rig.flange_from_camera;
  const Pose base_from_flange =
      s.world_from_base.inverse() * world_from_left_start.WithFrames({}, {}) * x_true.inverse();
  const robot::Ur10Kinematics kinematics;
  const auto ik = kinematics.Solve(base_from_flange.WithFrames(Frame::Base(), Frame::Flange()));
  Require(!ik.solutions.empty(), "the start pose of the cell is not reachable");
  robot::JointVector start = ik.solutions.front().joints;
  for (const auto& solution : ik.solutions) {
    if (solution.shoulder == robot::ShoulderBranch::kPlus &&
        solution.elbow == robot::ElbowBranch::kPlus &&
        solution.wrist == robot::WristBranch::kPlus) {
      start = solution.joints;
    }
  }
  sim::RobotErrorOptions errors = s.robot;
  errors.perfect = perfect_robot;
  cell.robot = std::make_unique<sim::SimulatedRobot>(errors, s.seed, start);
  sim::SimulatedRobot* robot = cell.robot.get();
  const Pose world_from_base = s.world_from_base.WithFrames({}, {});
  const Pose flange_from_camera = x_true.WithFrames({}, {});
  cell.cameras = std::make_unique<sim::SimulatedCameraPair>(s, [=] {
    return world_from_base * robot->TrueBaseFromFlange().WithFrames({}, {}) * flange_from_camera;
  });
  cell.cameras->Open();
  cell.rig = StereoRig(s.rig.left.Model(), s.rig.right.Model(), s.right_from_left());
  return cell;
}

}  // namespace waymark::experiments
