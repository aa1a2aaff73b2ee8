// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Chessboard and ChArUco calibration boards as planar vector patterns (alternatives to the
// circle-mark plate of planar_pattern.h), so the simulator renders them exactly and the detectors
// in engine/calibration use the same geometry.
//
// Board frame (both kinds): origin at the centre of the board's squares, x along the columns
// (squares_x), y along the rows (squares_y), z = 0 on the printed face, which faces +z. Inner
// corners are the feature points "corner_R_C" (R = 0..squares_y-2 along +y, C = 0..squares_x-2
// along +x), id = R * (squares_x - 1) + C. Units: mm in the options, metres in the pattern.
//
// Chessboard: square (col c, row r) counted from the (-x, -y) corner is dark when c + r is even,
// so the dark square at (-x, -y) fixes the orientation when squares_x and squares_y differ in
// parity. Boards whose counts have the same parity (8 x 12, 7 x 9) look the same turned by 180°
// (square boards of odd counts also by 90°): ChessboardSymmetric() says so, and the detector
// takes their orientation from elsewhere (engine/calibration/board_detection.h).
// ChArUco: the layout of OpenCV 4.6's aruco::CharucoBoard::create (contrib): square (c, r) is
// dark when c % 2 == r % 2 and every light square holds one ArUco marker of the dictionary
// (ArUco or AprilTag, any OpenCV 4.6 predefined dictionary), ids 0, 1, ... from the +y row down,
// left to right; corner ids as OpenCV's chessboardCorners.
//
// Manufacturing tolerance: squares share their corners, so features cannot move rigidly. Each
// grid vertex is moved by a seeded offset uniform in a disc of radius tolerance/2 and everything
// inside a square follows bilinearly (PlanarPattern::MakeWarped); any two corners are then off
// by at most the tolerance.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/pattern/planar_pattern.h"

namespace waymark::pattern {

struct ChessboardOptions {
  int squares_x = 9;                // squares along x (inner corners: squares_x - 1)
  int squares_y = 6;                // squares along y
  double square_mm = 20.0;          // side of one square, mm
  double margin_mm = 10.0;          // light border around the squares, mm
  double light_reflectance = 0.85;  // light squares and border
  double dark_reflectance = 0.04;   // dark squares
  double tolerance_mm = 0.03;       // ± between two corners (print), mm

  // Every problem at once: "field: rule, got value".
  std::vector<std::string> Validate() const;
};

// True when the board looks the same turned by 180° in its plane (squares_x and squares_y of the
// same parity), so the printed squares cannot tell its orientation.
bool ChessboardSymmetric(int squares_x, int squares_y);

// Inner corner positions (nominal, metres), index = id.
std::vector<Eigen::Vector3d> ChessboardCornerPoints(int squares_x, int squares_y, double square_m);

PlanarPattern MakeChessboard(const ChessboardOptions& options, std::uint64_t seed,
                             const std::string& name = "chessboard");

struct CharucoOptions {
  int squares_x = 5;                       // squares along x
  int squares_y = 7;                       // squares along y
  double square_mm = 30.0;                 // side of one square, mm
  double marker_mm = 22.0;                 // side of the ArUco marker (with its black border), mm
  std::string dictionary = "DICT_4X4_50";  // OpenCV predefined dictionary name
  double margin_mm = 10.0;                 // light border around the squares, mm
  double light_reflectance = 0.85;
  double dark_reflectance = 0.04;
  double tolerance_mm = 0.03;  // ± between two corners (print), mm

  std::vector<std::string> Validate() const;
};

// OpenCV 4.6's predefined dictionary names ("DICT_4X4_50", ..., "DICT_ARUCO_ORIGINAL",
// "DICT_APRILTAG_16h5", ..., "DICT_APRILTAG_36h11") and their enum values.
std::vector<std::string> ArucoDictionaryNames();
std::optional<int> ArucoDictionaryId(const std::string& name);
// Markers in a dictionary; 0 for an unknown name.
int ArucoDictionarySize(const std::string& name);
// Markers a ChArUco board of these squares needs (one per light square).
int CharucoMarkerCount(int squares_x, int squares_y);

PlanarPattern MakeCharucoBoard(const CharucoOptions& options, std::uint64_t seed,
                               const std::string& name = "charuco");

}  // namespace waymark::pattern
