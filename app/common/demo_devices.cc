// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/common/demo_devices.h"

#include <string>

#include "engine/core/validation.h"
#include "engine/sim/scenario.h"
#include "engine/sim/simulated_camera_pair.h"

namespace waymark::app {

std::vector<std::string> DemoCameraOptions::Validate() const {
  std::vector<std::string> problems;
  if (render_threads < 0 || render_threads > 256) {
    problems.push_back("render_threads: must be in [0, 256], got " +
                       std::to_string(render_threads));
  }
  if ((width_px == 0) != (height_px == 0)) {
    problems.push_back("width_px, height_px: give both or neither, got " +
                       std::to_string(width_px) + " x " + std::to_string(height_px));
  } else if (width_px != 0 && (width_px < 16 || height_px < 16)) {
    problems.push_back("width_px, height_px: must be at least 16 px, got " +
                       std::to_string(width_px) + " x " + std::to_string(height_px));
  }
  return problems;
}

std::shared_ptr<CameraPair> MakeDemoCameraPair(const DemoWorkstation& workstation,
                                               const DemoCameraOptions& options) {
  ThrowIfProblems("demo camera options", options.Validate());
  sim::Scenario scenario = sim::LoadScenario(workstation.scenario_file);
  scenario.render.threads = options.render_threads;
  if (options.width_px != 0) sim::SetResolution(scenario, options.width_px, options.height_px);
  return std::make_shared<sim::SimulatedCameraPair>(std::move(scenario));
}

}  // namespace waymark::app
