// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The one place where the demo cell's devices are built: the simulated stereo pair that renders
// the demo workstation's scenario (engine/sim). Callers (the GUI, the headless demo) get it behind
// the engine's device interface (CameraPair), so no widgets/ or app/gui/ file includes engine/sim
// (tests/gui/check_gui_includes.cmake enforces that).

#include <memory>
#include <string>
#include <vector>

#include "app/common/demo_workstation.h"
#include "engine/camera/camera_pair.h"

namespace waymark::app {

struct DemoCameraOptions {
  int render_threads = 0;  // renderer threads; 0: all hardware threads
  int width_px = 0;        // image size; 0: the scenario's (thesis: 2560 x 2048)
  int height_px = 0;       // 0 together with width_px; aspect ratio within 1 % of the scenario's

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// The simulated stereo pair of the demo workstation: the scenario `workstation` was loaded from
// (workstation.scenario_file), looking from the scenario's view pose. Throws like
// LoadDemoWorkstation for a scenario file that cannot be read, std::invalid_argument for invalid
// options.
std::shared_ptr<CameraPair> MakeDemoCameraPair(const DemoWorkstation& workstation,
                                               const DemoCameraOptions& options = {});

}  // namespace waymark::app
