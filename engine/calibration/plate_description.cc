// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/plate_description.h"

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/pattern/boards.h"

namespace waymark::calibration {
namespace {

pattern::ChessboardOptions ToPattern(const ChessboardPlate& p) {
  pattern::ChessboardOptions o;
  o.squares_x = p.squares_x;
  o.squares_y = p.squares_y;
  o.square_mm = MmFromM(p.square_m);
  o.tolerance_mm = MmFromM(p.tolerance_m);
  return o;
}

pattern::CharucoOptions ToPattern(const CharucoPlate& p) {
  pattern::CharucoOptions o;
  o.squares_x = p.squares_x;
  o.squares_y = p.squares_y;
  o.square_mm = MmFromM(p.square_m);
  o.marker_mm = MmFromM(p.marker_m);
  o.dictionary = p.dictionary;
  o.tolerance_mm = MmFromM(p.tolerance_m);
  return o;
}

// Reads the fields of one JSON object, collecting every problem with its field name.
class FieldReader {
 public:
  FieldReader(const nlohmann::json& root, std::vector<std::string>& problems)
      : root_(root), problems_(problems) {}

  double Number(const std::string& key) {
    used_.insert(key);
    if (!root_.contains(key)) {
      problems_.push_back(key + ": missing (expected a number)");
      return 0.0;
    }
    if (!root_[key].is_number()) {
      problems_.push_back(key + ": expected a number, got " + root_[key].dump());
      return 0.0;
    }
    return root_[key].get<double>();
  }
  int Integer(const std::string& key) {
    used_.insert(key);
    if (!root_.contains(key)) {
      problems_.push_back(key + ": missing (expected an integer)");
      return 0;
    }
    if (!root_[key].is_number_integer()) {
      problems_.push_back(key + ": expected an integer, got " + root_[key].dump());
      return 0;
    }
    return root_[key].get<int>();
  }
  std::string String(const std::string& key, const std::string& fallback, bool required) {
    used_.insert(key);
    if (!root_.contains(key)) {
      if (required) problems_.push_back(key + ": missing (expected a string)");
      return fallback;
    }
    if (!root_[key].is_string()) {
      problems_.push_back(key + ": expected a string, got " + root_[key].dump());
      return fallback;
    }
    return root_[key].get<std::string>();
  }
  void RejectUnknown() {
    for (const auto& [key, value] : root_.items()) {
      if (used_.count(key) == 0) problems_.push_back(key + ": unknown field");
    }
  }

 private:
  const nlohmann::json& root_;
  std::vector<std::string>& problems_;
  std::set<std::string> used_;
};

}  // namespace

std::string ToString(PlateKind kind) {
  switch (kind) {
    case PlateKind::kCircleMarks:
      return "circle_marks";
    case PlateKind::kChessboard:
      return "chessboard";
    case PlateKind::kCharuco:
      return "charuco";
  }
  return "unknown";
}

std::string ToString(ChessboardOrientation orientation) {
  switch (orientation) {
    case ChessboardOrientation::kAutomatic:
      return "automatic";
    case ChessboardOrientation::kFirstView:
      return "first_view";
    case ChessboardOrientation::kXRight:
      return "x_right";
    case ChessboardOrientation::kXLeft:
      return "x_left";
    case ChessboardOrientation::kXUp:
      return "x_up";
    case ChessboardOrientation::kXDown:
      return "x_down";
  }
  return "unknown";
}

namespace {

const ChessboardOrientation kAllOrientations[] = {
    ChessboardOrientation::kAutomatic, ChessboardOrientation::kFirstView,
    ChessboardOrientation::kXRight,    ChessboardOrientation::kXLeft,
    ChessboardOrientation::kXUp,       ChessboardOrientation::kXDown};

std::string OrientationNames() {
  std::vector<std::string> names;
  for (const auto o : kAllOrientations) names.push_back("\"" + ToString(o) + "\"");
  return Join(names, ", ");
}

std::string Squares(const ChessboardPlate& p) {
  return std::to_string(p.squares_x) + " x " + std::to_string(p.squares_y) + " squares";
}

}  // namespace

std::vector<std::string> ChessboardPlate::Validate() const {
  std::vector<std::string> problems = ToPattern(*this).Validate();
  if (SymmetryDeg() == 360 && orientation != ChessboardOrientation::kAutomatic) {
    problems.push_back("orientation: a board of " + Squares(*this) +
                       " (one count even, one odd) is oriented by its printed dark corner "
                       "square; remove the field, got \"" +
                       ToString(orientation) + "\"");
  }
  return problems;
}

int ChessboardPlate::SymmetryDeg() const {
  if (!pattern::ChessboardSymmetric(squares_x, squares_y)) return 360;
  return squares_x == squares_y && squares_x % 2 == 1 ? 90 : 180;
}

ChessboardOrientation ChessboardPlate::EffectiveOrientation() const {
  if (SymmetryDeg() == 360) return ChessboardOrientation::kAutomatic;
  return orientation == ChessboardOrientation::kAutomatic ? ChessboardOrientation::kFirstView
                                                          : orientation;
}

std::string ChessboardPlate::OrientationText() const {
  const ChessboardOrientation o = EffectiveOrientation();
  if (o == ChessboardOrientation::kAutomatic) {
    return "the dark corner square printed beside the first corner orients the board (" +
           Squares(*this) + ")";
  }
  const int symmetry = SymmetryDeg();
  const std::string looks = "the board looks the same turned by " + std::to_string(symmetry) +
                            " degrees (" + Squares(*this) + "), so the squares cannot orient it";
  if (o == ChessboardOrientation::kFirstView) {
    return looks +
           "; its orientation comes from the first view where it is found (x axis, along the " +
           std::to_string(squares_x) +
           " squares, towards the image's right) and every later view keeps the orientation "
           "closest to the view before: turn the board by well under " +
           std::to_string(symmetry / 2) +
           " degrees between views (a view turned by nearly that much is left out), or state "
           "\"orientation\" in the plate file";
  }
  const char* direction = o == ChessboardOrientation::kXRight  ? "right"
                          : o == ChessboardOrientation::kXLeft ? "left"
                          : o == ChessboardOrientation::kXUp   ? "up"
                                                               : "down";
  return looks + "; as the plate file states, its x axis (along the " + std::to_string(squares_x) +
         " squares, away from the first corner) points " + direction + " in every image";
}

std::vector<Eigen::Vector3d> ChessboardPlate::CornerPoints() const {
  return pattern::ChessboardCornerPoints(squares_x, squares_y, square_m);
}

std::vector<std::string> CharucoPlate::Validate() const { return ToPattern(*this).Validate(); }

std::vector<Eigen::Vector3d> CharucoPlate::CornerPoints() const {
  return pattern::ChessboardCornerPoints(squares_x, squares_y, square_m);
}

const std::string& PlateDescription::name() const {
  switch (kind) {
    case PlateKind::kChessboard:
      return chessboard.name;
    case PlateKind::kCharuco:
      return charuco.name;
    case PlateKind::kCircleMarks:
      break;
  }
  return circle.name;
}

std::vector<Eigen::Vector3d> PlateDescription::Points() const {
  switch (kind) {
    case PlateKind::kChessboard:
      return chessboard.CornerPoints();
    case PlateKind::kCharuco:
      return charuco.CornerPoints();
    case PlateKind::kCircleMarks:
      break;
  }
  return circle.MarkCentres();
}

double PlateDescription::tolerance_m() const {
  switch (kind) {
    case PlateKind::kChessboard:
      return chessboard.tolerance_m;
    case PlateKind::kCharuco:
      return charuco.tolerance_m;
    case PlateKind::kCircleMarks:
      break;
  }
  return circle.tolerance_m;
}

PlateDescription ParsePlateDescription(const std::string& json_text, const std::string& source) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    ThrowBadInput(source + ": not valid JSON (" + e.what() + ")");
  }
  if (!root.is_object()) ThrowBadInput(source + ": expected a JSON object");
  std::vector<std::string> problems;
  FieldReader read(root, problems);
  const std::string type = read.String("type", "", true);
  PlateDescription plate;
  if (type == "circle_marks") {
    plate.kind = PlateKind::kCircleMarks;
    CirclePlate& c = plate.circle;
    c.name = read.String("name", "unnamed plate", false);
    c.rows = read.Integer("rows");
    c.cols = read.Integer("cols");
    c.pitch_m = MFromMm(read.Number("pitch_mm"));
    c.mark_diameter_m = MFromMm(read.Number("mark_diameter_mm"));
    c.frame_size_m = MFromMm(read.Number("frame_size_mm"));
    c.frame_width_m = MFromMm(read.Number("frame_width_mm"));
    c.tolerance_m = MFromMm(read.Number("tolerance_mm"));
    read.RejectUnknown();
    if (problems.empty()) problems = c.Validate();
  } else if (type == "chessboard") {
    plate.kind = PlateKind::kChessboard;
    ChessboardPlate& b = plate.chessboard;
    b.name = read.String("name", "unnamed chessboard", false);
    b.squares_x = read.Integer("squares_x");
    b.squares_y = read.Integer("squares_y");
    b.square_m = MFromMm(read.Number("square_mm"));
    b.tolerance_m = MFromMm(read.Number("tolerance_mm"));
    const std::string orientation = read.String("orientation", "automatic", false);
    bool known = false;
    for (const auto o : kAllOrientations) {
      if (ToString(o) == orientation) {
        b.orientation = o;
        known = true;
      }
    }
    if (!known) {
      problems.push_back("orientation: expected one of " + OrientationNames() + ", got \"" +
                         orientation + "\"");
    }
    read.RejectUnknown();
    if (problems.empty()) problems = b.Validate();
  } else if (type == "charuco") {
    plate.kind = PlateKind::kCharuco;
    CharucoPlate& b = plate.charuco;
    b.name = read.String("name", "unnamed ChArUco board", false);
    b.squares_x = read.Integer("squares_x");
    b.squares_y = read.Integer("squares_y");
    b.square_m = MFromMm(read.Number("square_mm"));
    b.marker_m = MFromMm(read.Number("marker_mm"));
    b.dictionary = read.String("dictionary", "", true);
    b.tolerance_m = MFromMm(read.Number("tolerance_mm"));
    read.RejectUnknown();
    if (problems.empty()) problems = b.Validate();
  } else if (problems.empty()) {
    problems.push_back("type: expected \"circle_marks\", \"chessboard\" or \"charuco\", got \"" +
                       type + "\"");
  }
  ThrowIfProblems(source, problems);
  return plate;
}

PlateDescription LoadPlateDescription(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "cannot read plate description " + path.string());
  }
  std::stringstream text;
  text << in.rdbuf();
  return ParsePlateDescription(text.str(), path.string());
}

std::string ToJson(const PlateDescription& plate) {
  switch (plate.kind) {
    case PlateKind::kCircleMarks:
      return ToJson(plate.circle);
    case PlateKind::kChessboard: {
      const ChessboardPlate& b = plate.chessboard;
      nlohmann::json j{{"name", b.name},
                       {"type", "chessboard"},
                       {"squares_x", b.squares_x},
                       {"squares_y", b.squares_y},
                       {"square_mm", MmFromM(b.square_m)},
                       {"tolerance_mm", MmFromM(b.tolerance_m)}};
      if (b.orientation != ChessboardOrientation::kAutomatic)
        j["orientation"] = ToString(b.orientation);
      return j.dump(2) + "\n";
    }
    case PlateKind::kCharuco: {
      const CharucoPlate& b = plate.charuco;
      return nlohmann::json{{"name", b.name},
                            {"type", "charuco"},
                            {"squares_x", b.squares_x},
                            {"squares_y", b.squares_y},
                            {"square_mm", MmFromM(b.square_m)},
                            {"marker_mm", MmFromM(b.marker_m)},
                            {"dictionary", b.dictionary},
                            {"tolerance_mm", MmFromM(b.tolerance_m)}}
                 .dump(2) +
             "\n";
    }
  }
  return "{}\n";
}

}  // namespace waymark::calibration
