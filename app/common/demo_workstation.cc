// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/common/demo_workstation.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/core/errors.h"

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
  if (!value.is_string()) ThrowBadInput(where + ": field '" + name + "' must be a string");
  return value.get<std::string>();
}

double NumberField(const json& object, const std::string& name, const std::string& where) {
  const json& value = Field(object, name, where);
  if (!value.is_number()) ThrowBadInput(where + ": field '" + name + "' must be a number");
  return value.get<double>();
}

}  // namespace

DemoWorkstation LoadDemoWorkstation(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "cannot read the demo workstation file " + file.string());
  }
  json root;
  try {
    in >> root;
  } catch (const json::parse_error& error) {
    ThrowBadInput(file.string() + ": not valid JSON (" + error.what() + ")");
  }
  const std::string where = file.string();
  DemoWorkstation ws;
  ws.name = StringField(root, "name", where);
  ws.description = StringField(root, "description", where);
  const json& part = Field(root, "part", where);
  ws.part_name = StringField(part, "name", where + ": part");
  const json& size = Field(part, "size_mm", where + ": part");
  if (!size.is_array() || size.size() != 3) {
    ThrowBadInput(where + ": part.size_mm must be an array of 3 numbers");
  }
  for (int i = 0; i < 3; ++i) {
    if (!size[i].is_number() || size[i].get<double>() <= 0.0) {
      ThrowBadInput(where + ": part.size_mm[" + std::to_string(i) +
                           "] must be a positive number");
    }
    ws.part_size_mm[i] = size[i].get<double>();
  }
  ws.calibration_plate = StringField(root, "calibration_plate", where);
  const json& markers = Field(root, "markers", where);
  if (!markers.is_array()) ThrowBadInput(where + ": markers must be an array");
  for (std::size_t i = 0; i < markers.size(); ++i) {
    const std::string mwhere = where + ": markers[" + std::to_string(i) + "]";
    DemoMarker m;
    m.type = StringField(markers[i], "type", mwhere);
    m.id = static_cast<int>(NumberField(markers[i], "id", mwhere));
    m.size_mm = NumberField(markers[i], "size_mm", mwhere);
    if (m.size_mm <= 0.0) ThrowBadInput(mwhere + ": size_mm must be positive");
    m.x_mm = NumberField(markers[i], "x_mm", mwhere);
    m.y_mm = NumberField(markers[i], "y_mm", mwhere);
    ws.markers.push_back(m);
  }
  return ws;
}

std::string Summarize(const DemoWorkstation& ws) {
  std::ostringstream out;
  out << "Demo workstation: " << ws.name << "\n";
  out << "  " << ws.description << "\n";
  out << "  Workpiece: " << ws.part_name << " (" << ws.part_size_mm[0] << " x "
      << ws.part_size_mm[1] << " x " << ws.part_size_mm[2] << " mm)\n";
  out << "  Calibration plate: " << ws.calibration_plate << "\n";
  out << "  Markers (" << ws.markers.size() << "):\n";
  for (const DemoMarker& m : ws.markers) {
    out << "    " << m.type << " #" << m.id << ", " << m.size_mm << " mm, at (" << m.x_mm << ", "
        << m.y_mm << ") mm\n";
  }
  return out.str();
}

}  // namespace waymark::app
