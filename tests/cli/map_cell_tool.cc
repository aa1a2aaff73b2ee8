// SPDX-License-Identifier: GPL-3.0-or-later
// Test tool for the `waymark-cli map` contract: the calibration files a finished set-up would
// have, here the scenario's true ones (the contract test is about the command, not about the
// calibrations; the experiments calibrate from rendered captures).
//   map_cell_tool calibrations SCENARIO.json WIDTH HEIGHT RIG.json HANDEYE.json
//       RIG.json as `calibrate stereo --out` writes it (the true rig at WIDTH x HEIGHT) and
//       HANDEYE.json with "flange_from_camera" as `calibrate handeye --out` writes it.

#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/calibration/calibration_io.h"
#include "engine/sim/scenario.h"

namespace {

using namespace waymark;

int WriteCalibrations(const std::filesystem::path& scenario_file, int width, int height,
                      const std::filesystem::path& rig_out,
                      const std::filesystem::path& handeye_out) {
  sim::Scenario scenario = sim::LoadScenario(scenario_file);
  sim::SetResolution(scenario, width, height);
  calibration::StereoCalibrationFile calib;
  calib.rig =
      StereoRig(scenario.rig.left.Model(), scenario.rig.right.Model(), scenario.right_from_left());
  calib.rig_serial = "simulator (true rig)";
  calibration::SaveStereoCalibration(rig_out, calib);
  const Pose x = scenario.rig.flange_from_camera;
  const Eigen::Vector3d t = x.translation() * 1000.0;
  const Eigen::Vector3d r = x.RotationVector();
  const nlohmann::json handeye = {
      {"kind", "handeye"},
      {"note", "the simulator's true hand-eye, for the map contract test"},
      {"flange_from_camera",
       {{"xyz_mm", {t.x(), t.y(), t.z()}}, {"rotvec_rad", {r.x(), r.y(), r.z()}}}}};
  std::ofstream(handeye_out) << handeye.dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "calibrations" && argc == 7) {
      return WriteCalibrations(argv[2], std::stoi(argv[3]), std::stoi(argv[4]), argv[5], argv[6]);
    }
    std::cerr << "usage: map_cell_tool calibrations SCENARIO.json WIDTH HEIGHT RIG.json "
                 "HANDEYE.json\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "map_cell_tool: " << e.what() << "\n";
    return 1;
  }
}
