// SPDX-License-Identifier: GPL-3.0-or-later
// Test tool for the calibrate CLI contract: compares a calibration written by `waymark-cli
// calibrate ...` with the ground_truth.json that `waymark-cli sim capture` wrote beside the
// images, prints the errors and exits 1 when one exceeds its bound.
//   capture_truth_check stereo calib.json ground_truth.json MAX_F_REL MAX_C_PX MAX_T_MM MAX_R_DEG
//   capture_truth_check mono mono.json ground_truth.json left|right SIGMAS
//   capture_truth_check handeye handeye.json ground_truth.json MAX_T_MM MAX_R_DEG

#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/calibration/calibration_io.h"
#include "engine/core/units.h"

namespace {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout

using nlohmann::json;
using waymark::Pose;

json Read(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  json j;
  in >> j;
  return j;
}

Pose PoseOf(const json& p) {
  const Eigen::Vector3d t(p["xyz_mm"][0].get<double>(), p["xyz_mm"][1].get<double>(),
                          p["xyz_mm"][2].get<double>());
  const Eigen::Vector3d r(p["rotvec_rad"][0].get<double>(), p["rotvec_rad"][1].get<double>(),
                          p["rotvec_rad"][2].get<double>());
  return Pose::FromTranslationRotationVector(t / 1000.0, r);
}

bool Check(const std::string& what, double error, double bound) {
  const bool ok = std::isfinite(error) && error <= bound;
  std::cout << (ok ? "ok   " : "FAIL ") << what << ": " << error << " (bound " << bound << ")\n";
  return ok;
}

bool CheckCamera(const std::string& side, const waymark::CameraModel& c, const json& truth,
                 double max_f_rel, double max_c_px) {
  bool ok = true;
  ok &= Check(side + " fx relative error",
              std::abs(c.intrinsics().fx / truth["fx"].get<double>() - 1.0), max_f_rel);
  ok &= Check(side + " fy relative error",
              std::abs(c.intrinsics().fy / truth["fy"].get<double>() - 1.0), max_f_rel);
  ok &= Check(side + " cx error [px]", std::abs(c.intrinsics().cx - truth["cx"].get<double>()),
              max_c_px);
  ok &= Check(side + " cy error [px]", std::abs(c.intrinsics().cy - truth["cy"].get<double>()),
              max_c_px);
  return ok;
}

bool CheckPose(const std::string& what, const Pose& estimate, const Pose& truth, double max_t_mm,
               double max_r_deg) {
  const waymark::PoseDifference d = waymark::Difference(estimate, truth);
  bool ok = Check(what + " translation error [mm]", waymark::MmFromM(d.translation_m), max_t_mm);
  ok &= Check(what + " rotation error [deg]", waymark::DegFromRad(d.rotation_rad), max_r_deg);
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "stereo" && argc == 8) {
      const waymark::calibration::StereoCalibrationFile f =
          waymark::calibration::LoadStereoCalibration(argv[2]);
      const json truth = Read(argv[3]);
      const double max_f = std::stod(argv[4]);
      const double max_c = std::stod(argv[5]);
      bool ok = CheckCamera("left", f.rig.left(), truth["left"], max_f, max_c);
      ok &= CheckCamera("right", f.rig.right(), truth["right"], max_f, max_c);
      ok &= CheckPose("right_from_left", f.rig.right_from_left().WithFrames({}, {}),
                      PoseOf(truth["right_from_left"]), std::stod(argv[6]), std::stod(argv[7]));
      return ok ? 0 : 1;
    }
    if (mode == "mono" && argc == 6) {
      // Bound: SIGMAS times the solver's own standard deviation of each parameter.
      const json m = Read(argv[2]);
      const json truth = Read(argv[3])[std::string(argv[4])];
      const double sigmas = std::stod(argv[5]);
      const auto& std = m["parameter_std"];
      if (!std.is_array() || std.size() != 10)
        throw std::runtime_error("mono file lacks parameter_std");
      bool ok = true;
      const char* names[] = {"fx", "fy", "cx", "cy"};
      for (int k = 0; k < 4; ++k) {
        const double s = std[static_cast<std::size_t>(k)].get<double>();
        ok &=
            Check(std::string(names[k]) + " error [px]",
                  std::abs(m[names[k]].get<double>() - truth[names[k]].get<double>()), sigmas * s);
      }
      return ok ? 0 : 1;
    }
    if (mode == "handeye" && argc == 6) {
      const json h = Read(argv[2]);
      const json truth = Read(argv[3]);
      const bool ok =
          CheckPose("flange_from_camera", PoseOf(h["flange_from_camera"]),
                    PoseOf(truth["flange_from_camera"]), std::stod(argv[4]), std::stod(argv[5]));
      return ok ? 0 : 1;
    }
    std::cerr << "usage: capture_truth_check stereo|mono|handeye ... (see the source)\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "capture_truth_check: " << e.what() << "\n";
    return 2;
  }
}
