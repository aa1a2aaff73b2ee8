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

// How the detector orients a chessboard. A board whose square counts differ in parity (9 x 6) is
// oriented by its printed dark corner square (the automatic choice). One of the same parity
// (8 x 12, 7 x 9) looks the same turned by 180° (a square board of odd counts, 7 x 7, also by
// 90°), so its orientation comes from the views (kFirstView, the automatic choice) or is stated
// in the plate file ("orientation": "x_right", ...). Plate file field "orientation" (optional):
// "first_view", "x_right", "x_left", "x_up", "x_down"; docs/plates.md.
enum class ChessboardOrientation {
  kAutomatic,  // printed dark corner (different parity) or kFirstView (same parity)
  kFirstView,  // the first view where the board is found: its x axis towards the image's right
               // (first corner on the left); each later view: the orientation closest to the
               // previous view's (board turned by less than 90° between views; 45° for 7 x 7)
  kXRight,     // stated: in every image the board's x axis (along squares_x, away from the
  kXLeft,      // first corner) points roughly right / left / up / down
  kXUp,
  kXDown,
};
// File names: "automatic", "first_view", "x_right", "x_left", "x_up", "x_down".
std::string ToString(ChessboardOrientation orientation);

struct ChessboardPlate {
  std::string name = "chessboard_9x6";
  int squares_x = 9;             // squares along x; inner corners (squares_x - 1) x (squares_y - 1)
  int squares_y = 6;             // squares along y
  double square_m = 0.02;        // side of one square, m
  double tolerance_m = 0.00003;  // ± between two corners, m
  ChessboardOrientation orientation = ChessboardOrientation::kAutomatic;  // see the enum

  std::vector<std::string> Validate() const;  // every problem, each naming its file field
  int CornerCount() const { return (squares_x - 1) * (squares_y - 1); }
  std::vector<Eigen::Vector3d> CornerPoints() const;  // index = corner id
  // The board looks the same turned by SymmetryDeg() degrees (360: never; 180; 90 for square
  // boards of odd counts), so the squares alone orient it only when this is 360.
  int SymmetryDeg() const;
  // What orients this board (kAutomatic resolved): kAutomatic only when the printed corner does.
  ChessboardOrientation EffectiveOrientation() const;
  // The same in plain words for the person, e.g. "the board looks the same turned by 180 degrees
  // (8 x 12 squares); its orientation comes from the first view ...".
  std::string OrientationText() const;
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
