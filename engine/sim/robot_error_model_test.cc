// SPDX-License-Identifier: GPL-3.0-or-later
// The simulated robot's true-vs-nominal error field.

#include "engine/sim/robot_error_model.h"

#include <gtest/gtest.h>

#include <cstdio>

namespace waymark::sim {
namespace {

TEST(RobotErrorModel, PrintFieldOverSeeds) {
  const auto grid = GridOfFlangePoses();
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const RobotErrorModel model(RobotErrorOptions{}, seed);
    const ErrorFieldStats s = MeasureErrorField(model, grid, 10, 10);
    std::printf("seed %2d pos mean %.2f max %.2f range %.2f | rot mean %.2f max %.2f range %.2f | comps rot %.2f %.2f %.2f | step %.3f mm %.3f deg | nonlin %.3f %.3f\n",
                int(seed), s.position_error_mm.mean, s.position_error_mm.max, s.position_range_mm,
                s.rotation_error_deg.mean, s.rotation_error_deg.max, s.rotation_range_deg,
                s.rotation_component_deg[0].range, s.rotation_component_deg[1].range,
                s.rotation_component_deg[2].range, s.max_neighbour_position_step_mm,
                s.max_neighbour_rotation_step_deg, s.position_nonlinearity, s.rotation_nonlinearity);
  }
  const RobotErrorModel model(RobotErrorOptions{}, 1);
  const auto t = model.GravityTorqueNm(HomeJoints());
  std::printf("torque %.1f %.1f %.1f %.1f %.1f %.1f\n", t[0], t[1], t[2], t[3], t[4], t[5]);
  auto p = model.nominal().BaseFromFlange(HomeJoints());
  std::printf("home %s\n", p.ToString().c_str());
}

}  // namespace
}  // namespace waymark::sim
