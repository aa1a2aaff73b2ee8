// SPDX-License-Identifier: GPL-3.0-or-later
// Test tool for the `waymark-cli markers detect` contract: renders one marker of any type with
// the simulator's renderer as a converging stereo pair (640 x 512, noise and defocus on) and
// checks the command's JSON against the true pose.
//   marker_pair_tool render TYPE ID DIR   writes DIR/left.png, right.png, calib.json (the true
//                                         rig) and truth.json (camera_from_marker)
//   marker_pair_tool check DIR OUT.json MAX_MM MAX_DEG
//                                         exit 0 when OUT.json has exactly the one marker of
//                                         truth.json, within MAX_MM and MAX_DEG of the truth

#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/calibration/calibration_io.h"
#include "engine/camera/image_io.h"
#include "engine/core/units.h"
#include "engine/markers/marker_sheet.h"
#include "tests/integration/marker_sim_util.h"

namespace {

using nlohmann::json;
using namespace waymark;

// Camera at `position` (world = marker plane frame, metres) looking at the marker centre, its
// x axis along the world's x (image x along the marker's x, image y down the marker's y).
Pose WorldFromCameraLookingAtOrigin(const Eigen::Vector3d& position) {
  const Eigen::Vector3d z = (-position).normalized();
  const Eigen::Vector3d x =
      (Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z) * z).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return Pose(r, position);
}

sim::CameraOptions Optics() {
  sim::CameraOptions optics = SmallCamera(640, 512);  // 10 µm pixels, 12.5 mm lens: 1250 px
  optics.focus_distance_mm = 320.0;
  return optics;
}

int Render(const std::string& type_name, int id, const std::filesystem::path& dir) {
  const auto type = markers::ParseMarkerType(type_name);
  if (!type) throw std::runtime_error("unknown marker type " + type_name);
  const markers::MarkerPatternResult pattern = markers::MarkerPattern(*type, id, 60.0);
  if (!pattern.pattern) throw std::runtime_error(pattern.failure);
  // 80 mm baseline, 0.3 m from the marker, looking down at ~20° from its normal: the 60 mm
  // marker spans ~250 px in both images.
  const Pose world_from_left = WorldFromCameraLookingAtOrigin({-0.04, -0.10, 0.28});
  const Pose world_from_right = WorldFromCameraLookingAtOrigin({0.04, -0.10, 0.28});
  const Shot left = RenderFrom(*pattern.pattern, world_from_left, true, 11, Optics());
  const Shot right = RenderFrom(*pattern.pattern, world_from_right, true, 12, Optics());
  std::filesystem::create_directories(dir);
  SaveGreyImage(dir / "left.png", left.image);
  SaveGreyImage(dir / "right.png", right.image);
  calibration::StereoCalibrationFile calib;
  calib.rig = StereoRig(left.camera, right.camera, world_from_right.inverse() * world_from_left);
  calib.rig_serial = "simulator (true rig)";
  calibration::SaveStereoCalibration(dir / "calib.json", calib);
  const Vector6d truth = left.camera_from_plane.ToXyzMmEulerDeg();
  std::ofstream(dir / "truth.json") << json{
      {"type", type_name},
      {"id", id},
      {"camera_from_marker_xyz_mm_abg_deg",
       {truth[0], truth[1], truth[2], truth[3], truth[4],
        truth[5]}}}.dump(2);
  return 0;
}

json Read(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  json j;
  in >> j;
  return j;
}

Pose PoseOf(const json& xyz_abg) {
  Vector6d p;
  for (int k = 0; k < 6; ++k) p[k] = xyz_abg.at(k).get<double>();
  return Pose::FromXyzMmEulerDeg(p);
}

int Check(const std::filesystem::path& dir, const std::filesystem::path& out, double max_mm,
          double max_deg) {
  const json truth = Read(dir / "truth.json");
  const json found = Read(out);
  const json& list = found.at("markers");
  if (list.size() != 1) {
    std::cerr << "expected one marker, found " << list.size() << ": " << found.dump() << "\n";
    return 1;
  }
  const json& m = list[0];
  if (m.at("type") != truth.at("type") || m.at("id") != truth.at("id")) {
    std::cerr << "expected " << truth.at("type") << " id " << truth.at("id") << ", found "
              << m.at("type") << " id " << m.at("id") << "\n";
    return 1;
  }
  const PoseDifference e = Difference(PoseOf(truth.at("camera_from_marker_xyz_mm_abg_deg")),
                                      PoseOf(m.at("camera_from_marker_xyz_mm_abg_deg")));
  std::cout << truth.at("type").get<std::string>() << ": pose error " << MmFromM(e.translation_m)
            << " mm, " << DegFromRad(e.rotation_rad) << " deg\n";
  if (MmFromM(e.translation_m) > max_mm || DegFromRad(e.rotation_rad) > max_deg) {
    std::cerr << "pose error above " << max_mm << " mm / " << max_deg << " deg\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "render" && argc == 5) return Render(argv[2], std::stoi(argv[3]), argv[4]);
    if (mode == "check" && argc == 6) {
      return Check(argv[2], argv[3], std::stod(argv[4]), std::stod(argv[5]));
    }
    std::cerr << "usage: marker_pair_tool render TYPE ID DIR | check DIR OUT.json MAX_MM MAX_DEG\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "marker_pair_tool: " << e.what() << "\n";
    return 1;
  }
}
