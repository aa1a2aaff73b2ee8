// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Square bit-grid markers (AprilTag, ArUco) as vector patterns: a grid of black and white cells.
// The bits come from the families' own tables (libapriltag, OpenCV's ArUco dictionaries; see
// engine/markers), this file only turns them into geometry, so the renderer, the detectors and
// the sheet printer share one definition.
//
// Frame and units: marker frame, origin at the centre, x right, y up, metres. Row 0 of the grid
// is the top row as printed (largest y), column 0 the left one.

#include <cstdint>
#include <string>
#include <vector>

#include "engine/pattern/planar_pattern.h"

namespace waymark::pattern {

struct BitGrid {
  int cells = 0;            // cells per side (including the black border cells)
  std::vector<bool> black;  // cells * cells, row-major from the top-left, true = black
  bool at(int row, int col) const { return black[static_cast<std::size_t>(row * cells + col)]; }
};

// A marker whose black-border outer side is `border_side_mm`: the grid spans exactly
// `grid_side_mm` (cell side = grid_side_mm / cells), centred on the origin, on a white quiet
// zone of `quiet_zone_cells` cells. Feature points "corner_0".."corner_3": the corners of the
// black border (counter-clockwise from (-x,-y)); the whole marker is one feature.
// `border_offset_cells` says how far inside the grid that black border starts (0 for ArUco;
// 1 for AprilTag 36h11, whose grid has a white outer ring).
PlanarPattern MakeBitGridMarker(const std::string& name, const BitGrid& grid, double grid_side_mm,
                                int border_offset_cells, double quiet_zone_cells,
                                double tolerance_mm, std::uint64_t seed);

}  // namespace waymark::pattern
