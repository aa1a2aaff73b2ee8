// SPDX-License-Identifier: GPL-3.0-or-later
// Test tool for the `waymark-cli markers detect` contract: renders one marker of any type with
// the simulator's renderer as a converging stereo pair (640 x 512, noise and defocus on) and
// checks the command's JSON against the true pose.
//   marker_pair_tool render TYPE ID DIR   writes DIR/left.png, right.png, calib.json (the true
//                                         rig) and truth.json (camera_from_marker)
//   marker_pair_tool check DIR OUT.json MAX_MM MAX_DEG
//                                         exit 0 when OUT.json has exactly the one marker of
//                                         truth.json, within MAX_MM and MAX_DEG of the truth
//   marker_pair_tool rig SCENARIO.json OUT.json
//                                         writes the true rig of a scenario (as `sim render`
//                                         writes it beside the images) as a calibration file
//   marker_pair_tool check-capture DIR OUT.json MAX_PX MAX_MM MAX_DEG
//                                         `markers detect --images DIR [--calibration] --json`
//                                         output against view_NNN_truth.json (ground_truth.json
//                                         of `sim render`) of each view of DIR/capture.json: in
//                                         every image exactly the markers of the scenario's
//                                         planes named TYPE_ID, each point within MAX_PX of its
//                                         true projection; every pose within MAX_MM / MAX_DEG

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>

#include "engine/calibration/calibration_io.h"
#include "engine/calibration/capture.h"
#include "engine/camera/image_io.h"
#include "engine/core/units.h"
#include "engine/markers/marker_sheet.h"
#include "engine/sim/scenario.h"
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

int WriteTrueRig(const std::filesystem::path& scenario_file, const std::filesystem::path& out) {
  const sim::Scenario scenario = sim::LoadScenario(scenario_file);
  calibration::StereoCalibrationFile calib;
  calib.rig =
      StereoRig(scenario.rig.left.Model(), scenario.rig.right.Model(), scenario.right_from_left());
  calib.rig_serial = "simulator (true rig)";
  calibration::SaveStereoCalibration(out, calib);
  return 0;
}

// "apriltag_17" -> ("apriltag", 17); nullopt for planes that are not markers ("table").
std::optional<std::pair<std::string, int>> MarkerOfPlane(const std::string& name) {
  const auto cut = name.rfind('_');
  if (cut == std::string::npos) return std::nullopt;
  const std::string type = name.substr(0, cut);
  if (!markers::ParseMarkerType(type)) return std::nullopt;
  return std::make_pair(type, std::stoi(name.substr(cut + 1)));
}

// The markers of one image of the detect output against the truth of its camera ("left_px"
// or "right_px" of the ground truth's features); prints each error.
int CheckImage(const json& found, const json& truth, const std::string& camera,
               const std::string& what, double max_px) {
  int failures = 0;
  std::map<std::pair<std::string, int>, const json*> expected;
  for (const json& plane : truth.at("planes")) {
    if (const auto marker = MarkerOfPlane(plane.at("name").get<std::string>())) {
      expected[*marker] = &plane;
    }
  }
  std::set<std::pair<std::string, int>> seen;
  for (const json& m : found) {
    const std::pair<std::string, int> key(m.at("type").get<std::string>(), m.at("id").get<int>());
    const auto it = expected.find(key);
    if (it == expected.end() || !seen.insert(key).second) {
      std::cerr << what << ": unexpected " << key.first << " " << key.second << "\n";
      ++failures;
      continue;
    }
    for (const json& point : m.at("points")) {
      const json* feature = nullptr;
      for (const json& f : it->second->at("features")) {
        if (f.at("name") == point.at("name")) feature = &f;
      }
      if (!feature || point.at("u").is_null()) {
        std::cerr << what << ": " << key.first << " " << key.second << " point " << point.at("name")
                  << " missing\n";
        ++failures;
        continue;
      }
      const Eigen::Vector2d truth_px(feature->at(camera).at(0).get<double>(),
                                     feature->at(camera).at(1).get<double>());
      const Eigen::Vector2d found_px(point.at("u").get<double>(), point.at("v").get<double>());
      const double error = (found_px - truth_px).norm();
      if (error > max_px) {
        std::cerr << what << ": " << key.first << " " << key.second << " "
                  << point.at("name").get<std::string>() << " is " << error << " px off (max "
                  << max_px << ")\n";
        ++failures;
      }
    }
  }
  for (const auto& [key, plane] : expected) {
    if (!seen.count(key)) {
      std::cerr << what << ": " << key.first << " " << key.second << " not found\n";
      ++failures;
    }
  }
  return failures;
}

Pose PoseOfTruth(const json& pose) {
  Vector6d p;
  for (int k = 0; k < 3; ++k) p[k] = pose.at("xyz_mm").at(k).get<double>();
  for (int k = 0; k < 3; ++k) p[3 + k] = pose.at("abg_deg").at(k).get<double>();
  return Pose::FromXyzMmEulerDeg(p);
}

int CheckCapture(const std::filesystem::path& dir, const std::filesystem::path& out, double max_px,
                 double max_mm, double max_deg) {
  const calibration::CaptureManifest manifest = calibration::LoadCaptureManifest(dir);
  const json found = Read(out);
  int failures = 0;
  for (std::size_t i = 0; i < manifest.views.size(); ++i) {
    char name[48];
    std::snprintf(name, sizeof(name), "view_%03zu_truth.json", i);
    const json truth = Read(dir / name);
    const auto& view = manifest.views[i];
    if (found.contains("images")) {  // monocular output: one entry per image file
      for (const auto& [file, camera] : {std::pair(view.left, std::string("left_px")),
                                         std::pair(view.right, std::string("right_px"))}) {
        const json* image = nullptr;
        for (const json& entry : found.at("images")) {
          if (entry.at("file") == file) image = &entry;
        }
        if (!image) {
          std::cerr << file << ": not in the output\n";
          ++failures;
          continue;
        }
        failures += CheckImage(image->at("markers"), truth, camera, file, max_px);
      }
      continue;
    }
    const json& entry = found.at("views").at(i);
    failures += CheckImage(entry.at("left_markers"), truth, "left_px", view.left, max_px);
    failures += CheckImage(entry.at("right_markers"), truth, "right_px", view.right, max_px);
    std::size_t expected = 0;
    for (const json& plane : truth.at("planes")) {
      const auto marker = MarkerOfPlane(plane.at("name").get<std::string>());
      if (!marker) continue;
      ++expected;
      const json* pose = nullptr;
      for (const json& p : entry.at("poses")) {
        if (p.at("type") == marker->first && p.at("id") == marker->second) pose = &p;
      }
      if (!pose) {
        std::cerr << "view " << i << ": no pose of " << plane.at("name") << "\n";
        ++failures;
        continue;
      }
      const PoseDifference e = Difference(PoseOfTruth(plane.at("left_from_plane")),
                                          PoseOf(pose->at("camera_from_marker_xyz_mm_abg_deg")));
      std::cout << "view " << i << " " << plane.at("name").get<std::string>() << ": pose error "
                << MmFromM(e.translation_m) << " mm, " << DegFromRad(e.rotation_rad) << " deg\n";
      if (MmFromM(e.translation_m) > max_mm || DegFromRad(e.rotation_rad) > max_deg) {
        std::cerr << "view " << i << " " << plane.at("name") << ": pose error above " << max_mm
                  << " mm / " << max_deg << " deg\n";
        ++failures;
      }
    }
    if (entry.at("poses").size() != expected) {
      std::cerr << "view " << i << ": " << entry.at("poses").size() << " poses, expected "
                << expected << "\n";
      ++failures;
    }
  }
  if (failures) std::cerr << failures << " problems\n";
  return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "render" && argc == 5) return Render(argv[2], std::stoi(argv[3]), argv[4]);
    if (mode == "check" && argc == 6) {
      return Check(argv[2], argv[3], std::stod(argv[4]), std::stod(argv[5]));
    }
    if (mode == "rig" && argc == 4) return WriteTrueRig(argv[2], argv[3]);
    if (mode == "check-capture" && argc == 7) {
      return CheckCapture(argv[2], argv[3], std::stod(argv[4]), std::stod(argv[5]),
                          std::stod(argv[6]));
    }
    std::cerr << "usage: marker_pair_tool render TYPE ID DIR | check DIR OUT.json MAX_MM MAX_DEG"
                 " | rig SCENARIO.json OUT.json | check-capture DIR OUT.json MAX_PX MAX_MM"
                 " MAX_DEG\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "marker_pair_tool: " << e.what() << "\n";
    return 1;
  }
}
