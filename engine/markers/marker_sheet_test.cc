// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/marker_sheet.h"

#include <gtest/gtest.h>

#include "engine/core/units.h"
#include "engine/pattern/artm_marker.h"

namespace waymark::markers {
namespace {

TEST(MarkerSheetTest, IdListsParseAndBadOnesNameTheText) {
  EXPECT_EQ(ParseIdList("5-8"), (std::vector<int>{5, 6, 7, 8}));
  EXPECT_EQ(ParseIdList("3,7,9-11"), (std::vector<int>{3, 7, 9, 10, 11}));
  EXPECT_EQ(ParseIdList("12"), (std::vector<int>{12}));
  for (const char* bad : {"", "a", "5-", "8-5", "5,,6", "-3", "1.5"}) {
    EXPECT_THROW(ParseIdList(bad), std::invalid_argument) << bad;
  }
}

TEST(MarkerSheetTest, ArtmSheetIsAtExactScaleWithLabelsAndRuler) {
  MarkerSheetOptions o;
  o.type = MarkerType::kArtmBinocular;
  o.ids = {5, 6, 7, 8};
  o.size_mm = 60.0;
  const std::vector<SheetPage> pages = BuildMarkerSheet(o);
  ASSERT_EQ(pages.size(), 1u);
  const SheetPage& page = pages[0];
  ASSERT_EQ(page.markers.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    const PlacedMarker& m = page.markers[k];
    EXPECT_EQ(m.id, o.ids[k]);
    EXPECT_NE(m.label.find("id " + std::to_string(m.id)), std::string::npos);
    // The same design geometry as the generator (what the detector expects).
    const pattern::PlanarPattern expected = pattern::MakeArtmMarker(m.id, {}, 0);
    ASSERT_EQ(m.pattern.nominal_shapes().size(), expected.nominal_shapes().size());
    const auto& outer = m.pattern.nominal_shapes()[0].vertices;
    EXPECT_NEAR(MmFromM((outer[2] - outer[0]).x()), 60.0, 1e-9);
    // Inside the printable area, no overlap with the next marker.
    const double half = MmFromM(m.pattern.extent_max().x());
    EXPECT_GE(m.centre_mm.x() - half, o.page_margin_mm - 1e-9);
    EXPECT_LE(m.centre_mm.x() + half, o.page_width_mm - o.page_margin_mm + 1e-9);
    if (k > 0) {
      const PlacedMarker& prev = page.markers[k - 1];
      EXPECT_GE((m.centre_mm - prev.centre_mm).cwiseAbs().maxCoeff(), 2.0 * half + o.gap_mm - 1e-9);
    }
  }
  const std::string svg = SheetPageSvg(page);
  EXPECT_NE(svg.find("width=\"210mm\" height=\"297mm\" viewBox=\"0 0 210 297\""),
            std::string::npos);
  EXPECT_NE(svg.find("ARTM id 7"), std::string::npos);
  // Outer square of the first marker: 60 mm wide, at its centre on the page (y flipped).
  const Eigen::Vector2d c = page.markers[0].centre_mm;
  std::ostringstream corner;
  corner << c.x() - 30.0 << "," << c.y() + 30.0 << " " << c.x() + 30.0 << "," << c.y() + 30.0;
  EXPECT_NE(svg.find(corner.str()), std::string::npos) << corner.str();
  // Ruler: 100 mm line and 101 ticks.
  std::ostringstream ruler;
  ruler << "x2=\"" << page.ruler_start_mm.x() + 100.0 << "\"";
  EXPECT_NE(svg.find(ruler.str()), std::string::npos);
  std::size_t lines = 0;
  for (std::size_t p = svg.find("<line"); p != std::string::npos; p = svg.find("<line", p + 1))
    ++lines;
  EXPECT_EQ(lines, 102u);
}

TEST(MarkerSheetTest, ManyIdsSpillOntoMorePages) {
  MarkerSheetOptions o;
  o.ids = ParseIdList("0-29");
  o.size_mm = 50.0;
  const std::vector<SheetPage> pages = BuildMarkerSheet(o);
  std::size_t total = 0;
  for (const SheetPage& p : pages) total += p.markers.size();
  EXPECT_EQ(total, 30u);
  EXPECT_GT(pages.size(), 1u);
}

TEST(MarkerSheetTest, EveryTypeEitherHasItsGeneratorOrSaysItHasNone) {
  for (const MarkerType type : AllMarkerTypes()) {
    const MarkerPatternResult r = MarkerPattern(type, 5, 60.0);
    // Every type the detectors read can be printed.
    EXPECT_TRUE(r.pattern.has_value()) << MarkerTypeName(type) << ": " << r.failure;
    MarkerSheetOptions o;
    o.type = type;
    o.ids = {5};
    if (r.pattern) {
      EXPECT_TRUE(r.failure.empty());
      EXPECT_EQ(BuildMarkerSheet(o).size(), 1u);
    } else {
      EXPECT_NE(r.failure.find(std::string(MarkerTypeName(type))), std::string::npos);
      try {
        BuildMarkerSheet(o);
        ADD_FAILURE() << "no throw for " << MarkerTypeName(type);
      } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find(r.failure), std::string::npos);
      }
    }
  }
}

TEST(MarkerSheetTest, BadOptionsNameTheField) {
  MarkerSheetOptions o;
  EXPECT_NE(o.Validate().at(0).find("ids"), std::string::npos);
  o.ids = {1};
  o.size_mm = -2.0;
  o.ruler_length_mm = 500.0;
  const auto problems = o.Validate();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("size_mm: must be > 0, got -2"), std::string::npos);
  EXPECT_NE(problems[1].find("ruler_length_mm"), std::string::npos);
  o.size_mm = 400.0;
  o.ruler_length_mm = 100.0;
  try {
    BuildMarkerSheet(o);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit"), std::string::npos);
  }
}

}  // namespace
}  // namespace waymark::markers
