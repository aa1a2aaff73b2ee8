// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/plate.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::calibration {

std::vector<std::string> CirclePlate::Validate() const {
  std::vector<std::string> problems;
  auto add = [&](const std::string& field, double value, const std::string& rule) {
    std::ostringstream s;
    s << field << " = " << value << ": " << rule;
    problems.push_back(s.str());
  };
  if (rows < 2) add("rows", rows, "must be >= 2");
  if (cols < 2) add("cols", cols, "must be >= 2");
  if (!(pitch_m > 0.0)) add("pitch_mm", MmFromM(pitch_m), "must be > 0");
  if (!(mark_diameter_m > 0.0 && mark_diameter_m < pitch_m)) {
    add("mark_diameter_mm", MmFromM(mark_diameter_m), "must be > 0 and smaller than pitch_mm");
  }
  if (!(frame_width_m > 0.0)) add("frame_width_mm", MmFromM(frame_width_m), "must be > 0");
  const double extent = std::max(rows - 1, cols - 1) * pitch_m + mark_diameter_m;
  if (!(frame_size_m - 2.0 * frame_width_m > extent)) {
    add("frame_size_mm", MmFromM(frame_size_m), "must leave room for the marks inside the frame");
  }
  if (!(tolerance_m >= 0.0)) add("tolerance_mm", MmFromM(tolerance_m), "must be >= 0");
  return problems;
}

std::vector<Eigen::Vector3d> CirclePlate::MarkCentres() const {
  std::vector<Eigen::Vector3d> centres;
  centres.reserve(static_cast<std::size_t>(MarkCount()));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      centres.emplace_back((c - (cols - 1) / 2.0) * pitch_m, (r - (rows - 1) / 2.0) * pitch_m, 0.0);
    }
  }
  return centres;
}

std::array<Eigen::Vector3d, 4> CirclePlate::MeasurementPoints() const {
  const double h = frame_size_m / 2.0;
  return {Eigen::Vector3d(-h, -h, 0), Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(-h, h, 0),
          Eigen::Vector3d(h, h, 0)};
}

CirclePlate LoadCirclePlate(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot read " + path.string());
  nlohmann::json root;
  try {
    in >> root;
  } catch (const nlohmann::json::parse_error& e) {
    ThrowBadInput(path.string() + ": not valid JSON (" + e.what() + ")");
  }
  const std::string where = path.string();
  if (!root.is_object()) ThrowBadInput(where + ": expected a JSON object");
  static const std::set<std::string> kKnown = {
      "name",          "type",           "rows",        "cols", "pitch_mm", "mark_diameter_mm",
      "frame_size_mm", "frame_width_mm", "tolerance_mm"};
  for (const auto& [key, value] : root.items()) {
    if (kKnown.count(key) == 0) ThrowBadInput(where + ": unknown field '" + key + "'");
  }
  if (root.value("type", "") != "circle_marks") {
    ThrowBadInput(where + ".type: expected \"circle_marks\"");
  }
  auto number = [&](const char* key) {
    if (!root.contains(key) || !root[key].is_number()) {
      ThrowBadInput(where + "." + key + ": missing or not a number");
    }
    return root[key].get<double>();
  };
  CirclePlate plate;
  plate.name = root.value("name", "unnamed plate");
  plate.rows = static_cast<int>(number("rows"));
  plate.cols = static_cast<int>(number("cols"));
  plate.pitch_m = MFromMm(number("pitch_mm"));
  plate.mark_diameter_m = MFromMm(number("mark_diameter_mm"));
  plate.frame_size_m = MFromMm(number("frame_size_mm"));
  plate.frame_width_m = MFromMm(number("frame_width_mm"));
  plate.tolerance_m = MFromMm(number("tolerance_mm"));
  ThrowIfProblems(where, plate.Validate());
  return plate;
}

std::string ToJson(const CirclePlate& p) {
  const nlohmann::json root = {{"name", p.name},
                               {"type", "circle_marks"},
                               {"rows", p.rows},
                               {"cols", p.cols},
                               {"pitch_mm", MmFromM(p.pitch_m)},
                               {"mark_diameter_mm", MmFromM(p.mark_diameter_m)},
                               {"frame_size_mm", MmFromM(p.frame_size_m)},
                               {"frame_width_mm", MmFromM(p.frame_width_m)},
                               {"tolerance_mm", MmFromM(p.tolerance_m)}};
  return root.dump(2) + "\n";
}

}  // namespace waymark::calibration
