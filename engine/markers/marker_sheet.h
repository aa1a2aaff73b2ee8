// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Print-ready marker sheets: the vector pattern of each marker (the design geometry from
// engine/pattern, the one the detectors expect and the simulator renders) laid out on pages at
// exact scale, the id printed beside each marker and a scale-check ruler, written as SVG in
// millimetres. PDF (sheet_pdf.h) is written from the same page geometry: both writers draw what
// the page-space helpers below (MarkerToPageMm, SheetRulerLines, SheetTexts) return.
//
// Units: page coordinates in mm, origin at the page's top-left corner, y down (SVG's); the
// marker frame (y up) is flipped when placed.

#include <optional>
#include <string>
#include <vector>

#include "engine/markers/marker.h"
#include "engine/pattern/planar_pattern.h"

namespace waymark::markers {

// The vector pattern of marker `id` of `type` with outer side size_mm (nominal geometry, no
// print error); nullopt for a type whose generator does not exist yet (the message says so).
struct MarkerPatternResult {
  std::optional<pattern::PlanarPattern> pattern;
  std::string failure;
};
MarkerPatternResult MarkerPattern(MarkerType type, int id, double size_mm);

struct MarkerSheetOptions {
  MarkerType type = MarkerType::kArtmBinocular;  // which marker
  std::vector<int> ids;                          // one marker per id, in this order
  double size_mm = 60.0;                         // outer side of the marker's dark square, mm
  double page_width_mm = 210.0;                  // A4 portrait
  double page_height_mm = 297.0;
  double page_margin_mm = 12.0;    // printers do not print to the edge
  double gap_mm = 10.0;            // between neighbouring markers (their light margins apart)
  double label_height_mm = 6.0;    // room under each marker for its id
  double ruler_length_mm = 100.0;  // scale-check ruler on every page

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

struct PlacedMarker {
  int id = 0;
  pattern::PlanarPattern pattern;                       // nominal geometry, marker frame, metres
  Eigen::Vector2d centre_mm = Eigen::Vector2d::Zero();  // marker origin on the page, mm
  std::string label;                                    // "ARTM id 5 · 60.0 mm"
  Eigen::Vector2d label_mm = Eigen::Vector2d::Zero();   // label anchor (centre of baseline)
};

struct SheetPage {
  double width_mm = 0.0;
  double height_mm = 0.0;
  std::vector<PlacedMarker> markers;
  Eigen::Vector2d ruler_start_mm = Eigen::Vector2d::Zero();  // left end of the ruler line
  double ruler_length_mm = 0.0;
  std::string footer;  // type, size, "print at 100 % (no fit to page)"
};

// Throws std::invalid_argument naming the field (options) or the type without a generator.
std::vector<SheetPage> BuildMarkerSheet(const MarkerSheetOptions& options);

// Page-space geometry shared by the SVG and PDF writers (so neither repeats the layout).
// A point of a placed marker's frame (metres, y up) on its page (mm, y down).
Eigen::Vector2d MarkerToPageMm(const PlacedMarker& marker, const Eigen::Vector2d& marker_m);
// Printed colour of a reflectance: ink (true) for dark ones (<= 0.5), paper for light ones.
bool PrintsInk(double reflectance);

struct SheetLine {  // a stroked segment, page mm
  Eigen::Vector2d from_mm = Eigen::Vector2d::Zero();
  Eigen::Vector2d to_mm = Eigen::Vector2d::Zero();
};
inline constexpr double kSheetStrokeMm = 0.15;  // ruler line width
// The ruler: its line first, then one tick per mm (3 mm every 10, 2 mm every 5, else 1 mm).
std::vector<SheetLine> SheetRulerLines(const SheetPage& page);

struct SheetText {                                      // black sans-serif text, page mm
  Eigen::Vector2d anchor_mm = Eigen::Vector2d::Zero();  // baseline point
  double size_mm = 0.0;                                 // font size (em height)
  bool centred = false;  // anchor at the baseline's centre, else left
  std::string text;      // UTF-8
};
// Marker labels, ruler numbers (every 10 mm) and the footer, in this order.
std::vector<SheetText> SheetTexts(const SheetPage& page);

// One page as a standalone SVG document (width/height in mm, viewBox in mm).
std::string SheetPageSvg(const SheetPage& page);

// Parses "5-8", "3,7,9-11" into ids; throws std::invalid_argument on malformed input.
std::vector<int> ParseIdList(const std::string& text);

}  // namespace waymark::markers
