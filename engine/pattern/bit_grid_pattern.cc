// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/bit_grid_pattern.h"

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::pattern {

PlanarPattern MakeBitGridMarker(const std::string& name, const BitGrid& grid, double grid_side_mm,
                                int border_offset_cells, double quiet_zone_cells,
                                double tolerance_mm, std::uint64_t seed) {
  Require(grid.cells >= 3,
          "bit grid needs at least 3 cells per side, got " + std::to_string(grid.cells));
  Require(grid.black.size() == static_cast<std::size_t>(grid.cells * grid.cells),
          "bit grid: cells * cells bits expected, got " + std::to_string(grid.black.size()));
  Require(grid_side_mm > 0.0, "bit grid side must be > 0 mm, got " + std::to_string(grid_side_mm));
  Require(border_offset_cells >= 0 && 2 * border_offset_cells < grid.cells,
          "bit grid border offset out of range: " + std::to_string(border_offset_cells));
  Require(quiet_zone_cells >= 0.0, "bit grid quiet zone must be >= 0");
  Require(tolerance_mm >= 0.0, "bit grid tolerance must be >= 0");
  const double side = MFromMm(grid_side_mm);
  const double cell = side / grid.cells;
  const double h = 0.5 * side;
  const double e = h + quiet_zone_cells * cell;
  PlanarPattern p(name, {-e, -e}, {e, e}, 0.85);
  // Runs of black cells per row keep the shape count (and the renderer's work) small.
  for (int row = 0; row < grid.cells; ++row) {
    const double y_top = h - row * cell;
    int col = 0;
    while (col < grid.cells) {
      if (!grid.at(row, col)) {
        ++col;
        continue;
      }
      const int start = col;
      while (col < grid.cells && grid.at(row, col)) ++col;
      p.Add(Rectangle({-h + start * cell, y_top - cell}, {-h + col * cell, y_top}, 0.05, 0));
    }
  }
  const double b = h - border_offset_cells * cell;
  p.AddFeaturePoint("corner_0", {-b, -b}, 0);
  p.AddFeaturePoint("corner_1", {b, -b}, 0);
  p.AddFeaturePoint("corner_2", {b, b}, 0);
  p.AddFeaturePoint("corner_3", {-b, b}, 0);
  PlanarPattern built = p.MakeManufactured(MFromMm(tolerance_mm), seed);
  built.Prepare();
  return built;
}

}  // namespace waymark::pattern
