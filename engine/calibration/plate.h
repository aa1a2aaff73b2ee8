// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Calibration plate descriptions (thesis 5.2, Figure 72). A HALCON-style circle-mark plate:
// rows x cols dark circular marks at a pitch, inside a dark square frame whose outer corners are
// the measurement points P0..P3, with a dark triangle in the frame's inner corner at P0 as the
// orientation feature. Described by a JSON file (resources/plates/*.json).
//
// Plate frame: origin at the centre of the mark grid, x along the columns, y along the rows,
// z = 0 on the printed face, which faces +z. Mark ids are row-major from the (-x, -y) corner:
// id = row * cols + col, the simulator's "mark_<row>_<col>". P0 = (-h, -h), P1 = (+h, -h),
// P2 = (-h, +h), P3 = (+h, +h) with h = frame_size / 2. Units: metres.

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace waymark::calibration {

struct CirclePlate {
  std::string name = "halcon_7x7";
  int rows = 7;                      // marks along y
  int cols = 7;                      // marks along x
  double pitch_m = 0.0125;           // centre distance of neighbouring marks, m
  double mark_diameter_m = 0.00625;  // m
  double frame_size_m = 0.1125;      // distance between the frame's outer corners (P0..P3), m
  double frame_width_m = 0.003125;   // m
  double tolerance_m = 0.00003;      // ± between two features (manufacturer), m

  // Every problem at once, each naming the field, its value and the rule.
  std::vector<std::string> Validate() const;

  int MarkCount() const { return rows * cols; }
  std::vector<Eigen::Vector3d> MarkCentres() const;  // index = mark id
  // P0..P3, the frame's outer corners.
  std::array<Eigen::Vector3d, 4> MeasurementPoints() const;
};

// Reads a plate description; throws std::invalid_argument naming the file and field on malformed
// content or invalid values, EnvironmentError when unreadable.
CirclePlate LoadCirclePlate(const std::filesystem::path& path);
std::string ToJson(const CirclePlate& plate);

}  // namespace waymark::calibration
