// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Any of the three calibration plates behind one type, read from one kind of description file
// (resources/plates/*.json; "type" selects the kind): the circle-mark plate of plate.h, a
// chessboard and a ChArUco board (geometry as in engine/pattern/boards.h, whose vector pattern
// the simulator renders). Callers that only need the plate points and a detector (the CLI, the
// calibration wizard) use PlateDescription; plate.h stays the circle plate's own type.
//
// Frames and units: plate frame as in boards.h and plate.h (origin at the centre of the grid,
// printed face towards +z), metres; files in mm.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/calibration/plate.h"

namespace waymark::calibration {

enum class PlateKind { kCircleMarks, kChessboard, kCharuco };
std::string ToString(PlateKind kind);  // "circle_marks", "chessboard", "charuco"

struct ChessboardPlate {
  std::string name = "chessboard_9x6";
  int squares_x = 9;             // squares along x; inner corners (squares_x - 1) x (squares_y - 1)
  int squares_y = 6;             // squares along y; parity must differ from squares_x
  double square_m = 0.02;        // side of one square, m
  double tolerance_m = 0.00003;  // ± between two corners, m

  std::vector<std::string> Validate() const;  // every problem, each naming its file field
  int CornerCount() const { return (squares_x - 1) * (squares_y - 1); }
  std::vector<Eigen::Vector3d> CornerPoints() const;  // index = corner id
};

struct CharucoPlate {
  std::string name = "charuco_5x7";
  int squares_x = 5;
  int squares_y = 7;
  double square_m = 0.03;                  // side of one square, m
  double marker_m = 0.022;                 // side of one ArUco marker, m
  std::string dictionary = "DICT_4X4_50";  // OpenCV predefined dictionary
  double tolerance_m = 0.00003;

  std::vector<std::string> Validate() const;
  int CornerCount() const { return (squares_x - 1) * (squares_y - 1); }
  std::vector<Eigen::Vector3d> CornerPoints() const;
};

struct PlateDescription {
  PlateKind kind = PlateKind::kCircleMarks;
  CirclePlate circle;          // kind kCircleMarks
  ChessboardPlate chessboard;  // kind kChessboard
  CharucoPlate charuco;        // kind kCharuco

  const std::string& name() const;
  // The points a detection's ids index: mark centres or inner corners, plate frame, metres.
  std::vector<Eigen::Vector3d> Points() const;
  double tolerance_m() const;
};

// Reads any plate description file. Throws std::invalid_argument naming the file and the field
// ("plates/x.json: square_mm: must be > 0, got -2") for malformed content, unknown fields and
// invalid values (every problem at once); EnvironmentError when the file cannot be read.
PlateDescription LoadPlateDescription(const std::filesystem::path& path);
PlateDescription ParsePlateDescription(const std::string& json_text, const std::string& source);
std::string ToJson(const PlateDescription& plate);

}  // namespace waymark::calibration
