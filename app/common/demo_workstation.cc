// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/common/demo_workstation.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/sim/scenario.h"

namespace waymark::app {
namespace {

using nlohmann::json;

const json& Field(const json& object, const std::string& name, const std::string& where) {
  if (!object.is_object() || !object.contains(name)) {
    ThrowBadInput(where + ": missing field '" + name + "'");
  }
  return object.at(name);
}

std::string StringField(const json& object, const std::string& name, const std::string& where) {
  const json& value = Field(object, name, where);
  if (!value.is_string() || value.get<std::string>().empty()) {
    ThrowBadInput(where + ": field '" + name + "' must be a non-empty string");
  }
  return value.get<std::string>();
}

// Every field of `object` must be one of `known`. The layout fields of the old format get a
// hint: they moved to the scenario, so the description cannot contradict what is rendered.
void RejectUnknownFields(const json& object, const std::vector<std::string>& known,
                         const std::string& where) {
  std::vector<std::string> problems;
  for (const auto& item : object.items()) {
    const std::string& key = item.key();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string problem = "unknown field '" + key + "' (expected " + Join(known) + ")";
    if (key == "markers" || key == "calibration_plate" || key == "size_mm") {
      problem +=
          "; the layout (markers, plate, part pose and size) is read from the scenario "
          "file named by 'scenario', remove '" +
          key + "' here";
    }
    problems.push_back(problem);
  }
  if (!problems.empty()) ThrowBadInput(where + ": " + Join(problems, "; "));
}

json ReadJson(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "cannot read the demo workstation file " + file.string());
  }
  try {
    json root;
    in >> root;
    return root;
  } catch (const json::parse_error& error) {
    ThrowBadInput(file.string() + ": not valid JSON (" + error.what() + ")");
  }
}

std::shared_ptr<const cad::Mesh> LoadCadMesh(const sim::Scenario& scenario,
                                             const sim::PartPlacement& part) {
  // The same models the simulator's scene loads (engine/sim/scene.cc).
  if (part.cad_model == "builtin:demo_cad") {
    return std::make_shared<cad::Mesh>(cad::MakeDemoPart(cad::DemoCadPartOptions()));
  }
  if (part.cad_model == "builtin:demo_real") {
    return std::make_shared<cad::Mesh>(cad::MakeDemoPart(cad::DemoRealPartOptions()));
  }
  return std::make_shared<cad::Mesh>(
      cad::LoadMesh(scenario.ResolvePath(part.cad_model), part.metres_per_unit));
}

std::string Number(double value) {
  std::ostringstream out;
  const double rounded = std::round(value * 100.0) / 100.0;
  out << (rounded == 0.0 ? 0.0 : rounded);  // no "-0"
  return out.str();
}

std::string PlateSummary(const sim::PatternPlacement& plate) {
  std::ostringstream out;
  switch (plate.kind) {
    case sim::PatternKind::kCalibrationPlate:
      out << "HALCON-style " << plate.plate.rows << " x " << plate.plate.cols
          << " circle-mark plate, " << Number(plate.plate.frame_size_mm) << " mm between P0-P3";
      break;
    case sim::PatternKind::kChessboard:
      out << "chessboard, " << plate.chessboard.squares_x << " x " << plate.chessboard.squares_y
          << " squares of " << Number(plate.chessboard.square_mm) << " mm";
      break;
    case sim::PatternKind::kCharuco:
      out << "ChArUco board, " << plate.charuco.squares_x << " x " << plate.charuco.squares_y
          << " squares of " << Number(plate.charuco.square_mm) << " mm, "
          << plate.charuco.dictionary;
      break;
    default:
      break;
  }
  const Eigen::Vector3d at = plate.world_from_plane.translation() * 1000.0;
  out << ", at (" << Number(at.x()) << ", " << Number(at.y()) << ", " << Number(at.z()) << ") mm";
  return out.str();
}

}  // namespace

DemoWorkstation LoadDemoWorkstation(const std::filesystem::path& file) {
  const json root = ReadJson(file);
  const std::string where = file.string();
  if (!root.is_object()) ThrowBadInput(where + ": must be a JSON object");
  RejectUnknownFields(root, {"name", "description", "part", "scenario"}, where);
  DemoWorkstation ws;
  ws.name = StringField(root, "name", where);
  ws.description = StringField(root, "description", where);
  const json& part = Field(root, "part", where);
  if (!part.is_object()) ThrowBadInput(where + ": part must be an object");
  RejectUnknownFields(part, {"name", "scenario_part"}, where + ": part");
  ws.part_name = StringField(part, "name", where + ": part");
  const std::string scenario_part = StringField(part, "scenario_part", where + ": part");
  const std::filesystem::path scenario_name = StringField(root, "scenario", where);

  ws.scenario_file = std::filesystem::absolute(file).parent_path() / scenario_name;
  const sim::Scenario scenario = sim::LoadScenario(ws.scenario_file);

  const sim::PartPlacement* placement = nullptr;
  std::vector<std::string> part_names;
  for (const sim::PartPlacement& p : scenario.workstation.parts) {
    part_names.push_back("'" + p.name + "'");
    if (p.name == scenario_part) placement = &p;
  }
  if (placement == nullptr) {
    ThrowBadInput(where + ": part.scenario_part: no part named '" + scenario_part + "' in " +
                  ws.scenario_file.string() + " (its parts: " +
                  (part_names.empty() ? std::string("none") : Join(part_names)) + ")");
  }
  ws.part_cad_mesh = LoadCadMesh(scenario, *placement);
  ws.world_from_part = placement->world_from_object;
  const Eigen::Vector3d extent = ws.part_cad_mesh->BoundsMax() - ws.part_cad_mesh->BoundsMin();
  for (int i = 0; i < 3; ++i) ws.part_size_mm[i] = MmFromM(extent[i]);

  ws.table_size_mm[0] = scenario.workstation.table_size_x_mm;
  ws.table_size_mm[1] = scenario.workstation.table_size_y_mm;
  for (const sim::PatternPlacement& pattern : scenario.workstation.patterns) {
    const bool fpm = pattern.kind == sim::PatternKind::kFpm;
    const bool artm = pattern.kind == sim::PatternKind::kSquareMarker;
    const bool plate = pattern.kind == sim::PatternKind::kCalibrationPlate ||
                       pattern.kind == sim::PatternKind::kChessboard ||
                       pattern.kind == sim::PatternKind::kCharuco;
    if (fpm || artm) {
      ws.markers.push_back(DemoMarker{pattern.name, fpm ? "fpm" : "artm", pattern.marker_id,
                                      pattern.marker_size_mm, pattern.world_from_plane});
    } else if (plate && ws.calibration_plate.empty()) {
      ws.calibration_plate = PlateSummary(pattern);
    }
  }
  if (ws.calibration_plate.empty()) ws.calibration_plate = "none";
  ws.rig.flange_from_left = scenario.rig.flange_from_camera;
  ws.rig.left_from_right = scenario.rig.left_from_right;
  return ws;
}

double MarkerYawDeg(const DemoMarker& marker) {
  const Eigen::Matrix3d r = marker.world_from_marker.rotation();
  return DegFromRad(std::atan2(r(1, 0), r(0, 0)));
}

std::string Summarize(const DemoWorkstation& ws) {
  std::ostringstream out;
  out << "Demo workstation: " << ws.name << "\n";
  out << "  " << ws.description << "\n";
  const Eigen::Vector3d part_at = ws.world_from_part.translation() * 1000.0;
  const Eigen::Matrix3d part_r = ws.world_from_part.rotation();
  out << "  Workpiece: " << ws.part_name << " (" << Number(ws.part_size_mm[0]) << " x "
      << Number(ws.part_size_mm[1]) << " x " << Number(ws.part_size_mm[2]) << " mm), at ("
      << Number(part_at.x()) << ", " << Number(part_at.y()) << ", " << Number(part_at.z())
      << ") mm, turned " << Number(DegFromRad(std::atan2(part_r(1, 0), part_r(0, 0)))) << " deg\n";
  out << "  Calibration plate: " << ws.calibration_plate << "\n";
  out << "  Markers (" << ws.markers.size() << "):\n";
  for (const DemoMarker& m : ws.markers) {
    const Eigen::Vector3d at = m.world_from_marker.translation() * 1000.0;
    out << "    " << m.type << " #" << m.id << ", " << Number(m.size_mm) << " mm, at ("
        << Number(at.x()) << ", " << Number(at.y()) << ") mm, turned " << Number(MarkerYawDeg(m))
        << " deg\n";
  }
  out << "  Layout read from: " << ws.scenario_file.filename().string()
      << " (the scenario the simulated cameras render)\n";
  return out.str();
}

}  // namespace waymark::app
