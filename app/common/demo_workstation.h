// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The demo workstation that Waymark starts on when no hardware is configured: its name, the
// workpiece, the 3D markers around it and the calibration plate, as the headless demo, the GUI's
// start page and its 3D view show them.
//
// One source: the layout (where the part, the markers and the plate are, which marker ids,
// which sizes, the camera mounting) is the simulator's scenario (resources/demo/scenario.json),
// the same file the simulated cameras render. resources/demo/workstation.json only adds the
// words (name, description, the part's name) and names the scenario file and the scenario part
// it describes; it holds no coordinates. LoadDemoWorkstation() reads both, so what is described
// is what is rendered (resources/demo/README.md).
//
// Frames and units: world = workstation frame (table top z = 0, z up), metres in poses; the
// *_mm fields are millimetres as in the files.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "engine/cad/mesh.h"
#include "engine/geometry/pose.h"

namespace waymark::app {

struct DemoMarker {
  std::string name;        // the scenario pattern's name ("marker_5", its ground-truth key)
  std::string type;        // "fpm" (scenario kind fpm) or "artm" (scenario kind square_marker)
  int id = 0;              // marker id (FPM: the centre sub-marker's id, >= 5)
  double size_mm = 0.0;    // side of the marker's black square
  Pose world_from_marker;  // marker frame: centre, x right, y up, z out of the sheet
};

// The camera pair on the robot, as the simulator mounts it.
struct DemoRig {
  Pose flange_from_left;  // hand-eye (inverse of thesis Table 34's ^cT_f)
  Pose left_from_right;   // stereo (thesis Table 9, ^{c1}T_{c2})
};

struct DemoWorkstation {
  std::string name;
  std::string description;
  std::string part_name;
  double part_size_mm[3] = {0.0, 0.0, 0.0};        // CAD mesh bounding box (x, y, z)
  std::shared_ptr<const cad::Mesh> part_cad_mesh;  // the CAD model algorithms get (never null)
  Pose world_from_part;                            // the part's true pose in the scenario
  std::string calibration_plate;                   // plate summary, e.g. "7 x 7 circle marks..."
  double table_size_mm[2] = {0.0, 0.0};            // table top, centred on the origin (x, y)
  std::vector<DemoMarker> markers;                 // scenario order
  DemoRig rig;
  std::filesystem::path scenario_file;  // the scenario the layout was read from (absolute)
};

// Reads workstation.json and the scenario it names (relative to the file). Throws
// std::invalid_argument (through ThrowBadInput) naming the file and field when either file is
// malformed, an unknown field is present or the named part is not in the scenario;
// waymark::EnvironmentError when a file cannot be read.
DemoWorkstation LoadDemoWorkstation(const std::filesystem::path& file);

// The marker's angle about the table normal (z), degrees, in (-180, 180].
double MarkerYawDeg(const DemoMarker& marker);

// Multi-line plain-text summary for `waymark-cli demo`.
std::string Summarize(const DemoWorkstation& workstation);

}  // namespace waymark::app
