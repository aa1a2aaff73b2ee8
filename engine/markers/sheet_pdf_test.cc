// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/sheet_pdf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>

#include "engine/core/units.h"

namespace waymark::markers {
namespace {

// A small structural reader, independent of the writer: xref table, objects, streams.
struct ParsedPdf {
  std::map<int, std::size_t> offsets;  // object number -> byte offset (from the xref table)
  std::string trailer;
};

ParsedPdf ParseStructure(const std::string& pdf) {
  ParsedPdf p;
  EXPECT_EQ(pdf.rfind("%PDF-1.", 0), 0u);
  const std::size_t sx = pdf.rfind("startxref\n");
  EXPECT_NE(sx, std::string::npos);
  if (sx == std::string::npos) return p;
  const std::size_t xref = std::stoul(pdf.substr(sx + 10));
  EXPECT_EQ(pdf.compare(xref, 5, "xref\n"), 0) << "startxref does not point at the xref table";
  std::istringstream in(pdf.substr(xref + 5));
  int first = 0, n = 0;
  in >> first >> n;
  EXPECT_EQ(first, 0);
  in.get();  // end of the subsection line
  for (int i = 0; i < n; ++i) {
    char entry[21] = {};
    in.read(entry, 20);  // exactly 20 bytes per entry
    const std::string e(entry, 20);
    EXPECT_EQ(e.substr(18), " \n") << "entry " << i << " is not 20 bytes";
    if (e[17] == 'n') p.offsets[first + i] = std::stoul(e.substr(0, 10));
    if (i == 0) {
      EXPECT_EQ(e, "0000000000 65535 f \n");
    }
  }
  const std::size_t t = pdf.find("trailer", xref);
  EXPECT_NE(t, std::string::npos);
  if (t != std::string::npos) p.trailer = pdf.substr(t, sx - t);
  EXPECT_NE(p.trailer.find("/Size " + std::to_string(n)), std::string::npos) << p.trailer;
  return p;
}

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t k = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++k;
  return k;
}

// The content streams in page order: every stream's /Length must equal its byte count.
std::vector<std::string> Streams(const std::string& pdf) {
  std::vector<std::string> streams;
  for (std::size_t p = pdf.find("/Length "); p != std::string::npos;
       p = pdf.find("/Length ", p + 1)) {
    const std::size_t length = std::stoul(pdf.substr(p + 8));
    const std::size_t begin = pdf.find("stream\n", p) + 7;
    const std::size_t end = pdf.find("\nendstream", begin);
    EXPECT_EQ(end - begin, length) << "stream /Length";
    streams.push_back(pdf.substr(begin, end - begin));
  }
  return streams;
}

// Path segments of a content stream, in points: every "x y m" / "x y l" pair of one subpath
// with the operator that painted it.
struct Segment {
  Eigen::Vector2d from, to;
};
std::vector<Segment> StrokedLines(const std::string& content) {
  std::vector<Segment> lines;
  std::istringstream in(content);
  std::vector<double> numbers;
  std::string token;
  Eigen::Vector2d start, end;
  bool line = false;
  while (in >> token) {
    char* rest = nullptr;
    const double v = std::strtod(token.c_str(), &rest);
    if (rest != token.c_str() && *rest == '\0') {
      numbers.push_back(v);
      continue;
    }
    if (token == "m" && numbers.size() >= 2) {
      start = {numbers[numbers.size() - 2], numbers.back()};
      line = false;
    } else if (token == "l" && numbers.size() >= 2) {
      end = {numbers[numbers.size() - 2], numbers.back()};
      line = true;
    } else if (token == "S" && line) {
      lines.push_back({start, end});
    }
    numbers.clear();
  }
  return lines;
}

MarkerSheetOptions Artm(const std::string& ids) {
  MarkerSheetOptions o;
  o.type = MarkerType::kArtmBinocular;
  o.ids = ParseIdList(ids);
  o.size_mm = 60.0;
  return o;
}

TEST(SheetPdfTest, StructureParsesWithExactXrefOffsetsPagesAndMediaBox) {
  const std::vector<SheetPage> pages = BuildMarkerSheet(Artm("0-9"));
  ASSERT_GE(pages.size(), 2u);
  const std::string pdf = SheetPdf(pages);
  const ParsedPdf parsed = ParseStructure(pdf);
  const std::size_t objects = 3 + 2 * pages.size();
  ASSERT_EQ(parsed.offsets.size(), objects);
  for (const auto& [number, offset] : parsed.offsets) {
    const std::string head = std::to_string(number) + " 0 obj\n";
    EXPECT_EQ(pdf.compare(offset, head.size(), head), 0) << "object " << number << " at " << offset;
  }
  EXPECT_NE(parsed.trailer.find("/Root 1 0 R"), std::string::npos);
  const std::string catalog = "1 0 obj\n<< /Type /Catalog /Pages 2 0 R >>";
  EXPECT_EQ(pdf.compare(parsed.offsets.at(1), catalog.size(), catalog), 0);
  EXPECT_NE(pdf.find("/Count " + std::to_string(pages.size()) + " >>"), std::string::npos);
  EXPECT_EQ(Count(pdf, "/Type /Page "), pages.size());
  // A4 in points: 595.2756 x 841.8898.
  EXPECT_EQ(Count(pdf, "/MediaBox [0 0 595.2756 841.8898]"), pages.size());
  EXPECT_NE(pdf.find("/BaseFont /Helvetica /Encoding /WinAnsiEncoding"), std::string::npos);
  EXPECT_EQ(Streams(pdf).size(), pages.size());
  EXPECT_EQ(pdf.substr(pdf.size() - 6), "%%EOF\n");
}

TEST(SheetPdfTest, RulerAndMarkerSquareAreAtExactScaleInPoints) {
  const std::vector<SheetPage> pages = BuildMarkerSheet(Artm("5-8"));
  ASSERT_EQ(pages.size(), 1u);
  const SheetPage& page = pages[0];
  const std::vector<std::string> streams = Streams(SheetPdf(pages));
  ASSERT_EQ(streams.size(), 1u);
  const std::vector<Segment> lines = StrokedLines(streams[0]);
  ASSERT_EQ(lines.size(), 102u);  // ruler line and 101 ticks
  // The ruler: 100 mm = 283.4646 pt, from the left margin, its y flipped (origin bottom-left).
  const double pt = 72.0 / 25.4;
  EXPECT_NEAR(lines[0].to.x() - lines[0].from.x(), 283.4646, 2e-4);
  EXPECT_NEAR(lines[0].from.x(), page.ruler_start_mm.x() * pt, 1e-4);
  EXPECT_NEAR(lines[0].from.y(), (page.height_mm - page.ruler_start_mm.y()) * pt, 1e-4);
  // Ticks 1 mm (2.8346 pt) apart; the 10 mm ticks are 3 mm (8.5039 pt) long, upwards.
  EXPECT_NEAR(lines[2].from.x() - lines[1].from.x(), 2.8346, 2e-4);
  EXPECT_NEAR(lines[11].to.y() - lines[11].from.y(), 8.5039, 2e-4);
  // The outer 60 mm square of the first marker: its top edge from (c.x - 30, c.y - 30) mm on the
  // page to (c.x + 30, ...), written as "x y m" or "x y l".
  const Eigen::Vector2d c = page.markers[0].centre_mm;
  std::ostringstream corner;
  corner.setf(std::ios::fixed);
  corner.precision(4);
  corner << (c.x() - 30.0) * pt << ' ' << (page.height_mm - c.y() - 30.0) * pt;
  std::ostringstream opposite;
  opposite.setf(std::ios::fixed);
  opposite.precision(4);
  opposite << (c.x() + 30.0) * pt << ' ' << (page.height_mm - c.y() + 30.0) * pt;
  EXPECT_NE(streams[0].find(corner.str() + " m\n"), std::string::npos) << corner.str();
  EXPECT_NE(streams[0].find(opposite.str() + " l\n"), std::string::npos) << opposite.str();
}

// Every curve of the test pattern (discs, rings, sectors): end points on their circle, and the
// Bezier midpoint within 2.8e-4 of the radius (the <= 90 degree arc bound, 2.7e-4).
TEST(SheetPdfTest, CirclesRingsAndSectorsAreBezierArcsOnTheirCircles) {
  SheetPage page;
  page.width_mm = 210.0;
  page.height_mm = 297.0;
  page.ruler_start_mm = {12.0, 280.0};
  page.ruler_length_mm = 100.0;
  PlacedMarker m;
  m.pattern = pattern::MakeTestPattern(100.0);
  m.centre_mm = {105.0, 120.0};
  page.markers.push_back(m);
  const std::string content = Streams(SheetPdf({page})).at(0);
  const double pt = 72.0 / 25.4;
  std::vector<Eigen::Vector2d> centres;
  std::vector<double> radii;
  std::size_t arcs = 0, rings = 0, sectors = 0;
  for (const pattern::Shape& s : m.pattern.nominal_shapes()) {
    if (s.kind == pattern::ShapeKind::kPolygon) continue;
    rings += s.kind == pattern::ShapeKind::kRing;
    sectors += s.kind == pattern::ShapeKind::kSector;
    const Eigen::Vector2d c = MarkerToPageMm(m, s.center);
    for (const double r : {s.radius_m, s.inner_radius_m}) {
      if (r <= 0.0) continue;
      centres.emplace_back(c.x() * pt, (page.height_mm - c.y()) * pt);
      radii.push_back(MmFromM(r) * pt);
    }
  }
  ASSERT_GT(rings, 0u);
  ASSERT_GT(sectors, 0u);
  std::istringstream in(content);
  std::vector<double> numbers;
  std::string token;
  Eigen::Vector2d current = Eigen::Vector2d::Zero();
  while (in >> token) {
    char* rest = nullptr;
    const double v = std::strtod(token.c_str(), &rest);
    if (rest != token.c_str() && *rest == '\0') {
      numbers.push_back(v);
      continue;
    }
    if ((token == "m" || token == "l") && numbers.size() == 2) current = {numbers[0], numbers[1]};
    if (token == "c" && numbers.size() == 6) {
      const Eigen::Vector2d p0 = current, p1(numbers[0], numbers[1]), p2(numbers[2], numbers[3]),
                            p3(numbers[4], numbers[5]);
      const Eigen::Vector2d mid = 0.125 * p0 + 0.375 * p1 + 0.375 * p2 + 0.125 * p3;
      // The circle this arc belongs to: the one both end points lie on.
      bool found = false;
      for (std::size_t k = 0; k < radii.size() && !found; ++k) {
        const double e0 = std::abs((p0 - centres[k]).norm() - radii[k]);
        const double e3 = std::abs((p3 - centres[k]).norm() - radii[k]);
        if (e0 > 2e-4 || e3 > 2e-4) continue;
        found = true;
        EXPECT_LE(std::abs((mid - centres[k]).norm() - radii[k]), 2.8e-4 * radii[k] + 2e-4);
        EXPECT_LE((p3 - p0).norm(), std::sqrt(2.0) * radii[k] + 2e-4)
            << "arc longer than 90 degrees";
      }
      EXPECT_TRUE(found) << "curve ending at " << p3.transpose()
                         << " is on no circle of the pattern";
      ++arcs;
      current = p3;
    }
    numbers.clear();
  }
  EXPECT_GE(arcs, 4 * rings * 2);
  EXPECT_NE(content.find("f*\n"), std::string::npos);  // rings leave their hole unpainted
}

TEST(SheetPdfTest, TextIsEscapedAndLatin1GoesToWinAnsi) {
  EXPECT_EQ(PdfLiteralString("a (b) c\\d"), "(a \\(b\\) c\\\\d)");
  EXPECT_EQ(PdfLiteralString("ARTM id 5 \u00b7 60 mm"), "(ARTM id 5 \\267 60 mm)");
  EXPECT_EQ(PdfLiteralString("\u2013"), "(?)");  // outside WinAnsi's Latin-1 range
  std::vector<SheetPage> pages = BuildMarkerSheet(Artm("5"));
  pages[0].footer = "print (100 %) \\ check";
  const std::string pdf = SheetPdf(pages);
  EXPECT_NE(pdf.find("(print \\(100 %\\) \\\\ check) Tj"), std::string::npos);
  EXPECT_NE(pdf.find("(ARTM id 5 \\267 60 mm) Tj"), std::string::npos);
  // Labels in Helvetica at 3.5 mm = 9.9213 pt.
  EXPECT_NE(pdf.find("/F1 9.9213 Tf"), std::string::npos);
}

TEST(SheetPdfTest, NoPagesIsRejected) { EXPECT_THROW(SheetPdf({}), std::invalid_argument); }

}  // namespace
}  // namespace waymark::markers
