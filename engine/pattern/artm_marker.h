// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The 3D ARToolKit marker (thesis 4.4.1, Figure 49) as a vector pattern: a dark square of known
// size with a dark border of a quarter of the side on every edge, and inside it a light square
// holding the identification sub-image, here a 5 x 5 grid of dark/light cells chosen per id.
// The same geometry is rendered by the simulator, expected by the ARTM detector (engine/markers)
// and printed by the sheet generator.
//
// Marker frame: origin at the centre, x to the right and y up on the printed sheet, z out of the
// sheet, metres. Code cell (i, j) is column i from -x and row j from -y; bit j * 5 + i of the code
// is set for a dark cell.
//
// Codes: a fixed, deterministic table built greedily so that every code differs from its own
// three rotations and from every other code in every rotation in at least kArtmMinDistance
// cells, and has between 7 and 18 dark cells. A template match can then tell the orientation and
// reject a marker whose code is not in the trained set.

#include <cstdint>
#include <vector>

#include "engine/pattern/planar_pattern.h"

namespace waymark::pattern {

inline constexpr int kArtmCodeCells = 5;             // code grid is 5 x 5 cells
inline constexpr double kArtmBorderFraction = 0.25;  // border width / outer side
inline constexpr double kArtmMarginFraction = 0.15;  // light margin around the square / side
inline constexpr int kArtmMaxId = 999;               // ids 0..kArtmMaxId
inline constexpr int kArtmMinDistance = 5;           // cells between any two codes/rotations

// The 25-bit code of marker `id` (throws std::invalid_argument outside 0..kArtmMaxId).
std::uint32_t ArtmCode(int id);
// Code rotated by quarter turns counter-clockwise in the marker frame.
std::uint32_t RotateArtmCode(std::uint32_t code, int quarter_turns);
// Number of differing cells.
int ArtmCodeDistance(std::uint32_t a, std::uint32_t b);

struct ArtmMarkerOptions {
  double size_mm = 60.0;            // outer side of the dark square, mm
  double tolerance_mm = 0.0;        // ± print tolerance between two features, mm
  double dark_reflectance = 0.05;   // border and dark cells
  double light_reflectance = 0.85;  // paper

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// Feature points "corner_0".."corner_3": outer corners counter-clockwise from (-x, -y) (thesis
// Corner 1..4 of Eq. 67). Features: 0 = outer square, 1 = inner light square and its code cells.
PlanarPattern MakeArtmMarker(int id, const ArtmMarkerOptions& options, std::uint64_t seed);

}  // namespace waymark::pattern
