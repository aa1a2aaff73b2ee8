// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The demo workstation that Waymark starts on when no hardware is configured: its name, the
// workpiece and the 3D markers around it, read from resources/demo/workstation.json.
// The full simulated scene (scenario) is described by engine/sim; this is the summary that the
// headless demo and the GUI's start page show.

#include <filesystem>
#include <string>
#include <vector>

namespace waymark::app {

struct DemoMarker {
  std::string type;  // "fpm", "artm", "qrcm", "apriltag"
  int id = 0;
  double size_mm = 0.0;
  double x_mm = 0.0;  // position on the table, workstation frame
  double y_mm = 0.0;
};

struct DemoWorkstation {
  std::string name;
  std::string description;
  std::string part_name;
  double part_size_mm[3] = {0.0, 0.0, 0.0};
  std::string calibration_plate;
  std::vector<DemoMarker> markers;
};

// Throws std::invalid_argument naming the file and field when the file is malformed, and
// waymark::EnvironmentError when it cannot be read.
DemoWorkstation LoadDemoWorkstation(const std::filesystem::path& file);

// Multi-line plain-text summary for `waymark-cli demo`.
std::string Summarize(const DemoWorkstation& workstation);

}  // namespace waymark::app
