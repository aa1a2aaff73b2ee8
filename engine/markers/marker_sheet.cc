// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/marker_sheet.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/markers/apriltag_detector.h"
#include "engine/markers/aruco_detector.h"
#include "engine/pattern/artm_marker.h"
#include "engine/pattern/fpm_pattern.h"
#include "engine/pattern/qrcm_marker.h"

namespace waymark::markers {
namespace {

std::string Num(double v) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(4);
  s << (std::abs(v) < 5e-5 ? 0.0 : v);
  std::string t = s.str();
  while (!t.empty() && t.back() == '0') t.pop_back();
  if (!t.empty() && t.back() == '.') t.pop_back();
  return t;
}

std::string Label(MarkerType type) {
  switch (type) {
    case MarkerType::kArtmMono:
    case MarkerType::kArtmBinocular:
      return "ARTM";
    case MarkerType::kQrcm:
      return "QRCM";
    case MarkerType::kFpm:
      return "FPM";
    case MarkerType::kAprilTag:
      return "AprilTag";
    case MarkerType::kAruco:
      return "ArUco";
  }
  return "marker";
}

const char* Fill(double reflectance) { return PrintsInk(reflectance) ? "#000000" : "#ffffff"; }

std::string XmlEscape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

void ShapeSvg(const pattern::Shape& s, const PlacedMarker& marker, std::ostringstream& svg) {
  const auto page = [&](const Eigen::Vector2d& m) { return MarkerToPageMm(marker, m); };
  const auto point = [&](const Eigen::Vector2d& m) {
    const Eigen::Vector2d p = page(m);
    return Num(p.x()) + "," + Num(p.y());
  };
  const Eigen::Vector2d c = page(s.center);
  const std::string fill = Fill(s.reflectance);
  switch (s.kind) {
    case pattern::ShapeKind::kPolygon: {
      svg << "<polygon fill=\"" << fill << "\" points=\"";
      for (std::size_t i = 0; i < s.vertices.size(); ++i)
        svg << (i ? " " : "") << point(s.vertices[i]);
      svg << "\"/>\n";
      break;
    }
    case pattern::ShapeKind::kCircle:
      svg << "<circle fill=\"" << fill << "\" cx=\"" << Num(c.x()) << "\" cy=\"" << Num(c.y())
          << "\" r=\"" << Num(MmFromM(s.radius_m)) << "\"/>\n";
      break;
    case pattern::ShapeKind::kRing: {
      const double ro = MmFromM(s.radius_m);
      const double ri = MmFromM(s.inner_radius_m);
      const auto circle = [&](double r) {
        return "M" + Num(c.x() + r) + "," + Num(c.y()) + " a" + Num(r) + "," + Num(r) + " 0 1 0 " +
               Num(-2 * r) + ",0 a" + Num(r) + "," + Num(r) + " 0 1 0 " + Num(2 * r) + ",0 Z ";
      };
      svg << "<path fill=\"" << fill << "\" fill-rule=\"evenodd\" d=\"" << circle(ro) << circle(ri)
          << "\"/>\n";
      break;
    }
    case pattern::ShapeKind::kSector: {
      double sweep = std::fmod(s.end_angle_rad - s.start_angle_rad, 2.0 * kPi);
      if (sweep <= 0.0) sweep += 2.0 * kPi;
      const double ro = s.radius_m;
      const double ri = s.inner_radius_m;
      const auto at = [&](double r, double a) {
        return point(s.center + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
      };
      // Counter-clockwise in the marker frame is clockwise on the page (y flipped): sweep flag 0.
      const std::string large = sweep > kPi ? "1" : "0";
      const double a0 = s.start_angle_rad;
      const double a1 = s.start_angle_rad + sweep;
      std::ostringstream d;
      d << "M" << at(ro, a0) << " A" << Num(MmFromM(ro)) << "," << Num(MmFromM(ro)) << " 0 "
        << large << " 0 " << at(ro, a1);
      if (ri > 0.0) {
        d << " L" << at(ri, a1) << " A" << Num(MmFromM(ri)) << "," << Num(MmFromM(ri)) << " 0 "
          << large << " 1 " << at(ri, a0) << " Z";
      } else {
        d << " L" << point(s.center) << " Z";
      }
      svg << "<path fill=\"" << fill << "\" d=\"" << d.str() << "\"/>\n";
      break;
    }
  }
}

}  // namespace

MarkerPatternResult MarkerPattern(MarkerType type, int id, double size_mm) {
  MarkerPatternResult r;
  switch (type) {
    case MarkerType::kArtmMono:
    case MarkerType::kArtmBinocular: {
      pattern::ArtmMarkerOptions o;
      o.size_mm = size_mm;
      r.pattern = pattern::MakeArtmMarker(id, o, 0);
      return r;
    }
    case MarkerType::kQrcm: {
      pattern::QrcmMarkerOptions o;
      o.size_mm = size_mm;
      r.pattern = pattern::MakeQrcmMarker(id, o, 0);
      return r;
    }
    case MarkerType::kFpm:
      r.pattern = pattern::MakeFpmMarker(id, size_mm, 0.0, 0);
      return r;
    case MarkerType::kAprilTag:
      r.pattern = MakeAprilTagPattern(id, size_mm, 0.0, 0);
      return r;
    case MarkerType::kAruco:  // the dictionary the ArUco detector reads by default
      r.pattern = MakeArucoPattern(ArucoDetectorOptions{}.dictionary, id, size_mm, 0.0, 0);
      return r;
  }
  r.failure = "no vector pattern generator for " + std::string(MarkerTypeName(type)) + " yet";
  return r;
}

std::vector<std::string> MarkerSheetOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(!ids.empty(), "ids", static_cast<double>(ids.size()), "must name at least one id");
  check(size_mm > 0.0, "size_mm", size_mm, "must be > 0");
  check(page_width_mm > 0.0, "page_width_mm", page_width_mm, "must be > 0");
  check(page_height_mm > 0.0, "page_height_mm", page_height_mm, "must be > 0");
  check(page_margin_mm >= 0.0, "page_margin_mm", page_margin_mm, "must be >= 0");
  check(gap_mm >= 0.0, "gap_mm", gap_mm, "must be >= 0");
  check(label_height_mm > 0.0, "label_height_mm", label_height_mm, "must be > 0");
  check(ruler_length_mm > 0.0 && ruler_length_mm <= page_width_mm - 2.0 * page_margin_mm,
        "ruler_length_mm", ruler_length_mm, "must be > 0 and fit between the page margins");
  return problems;
}

std::vector<SheetPage> BuildMarkerSheet(const MarkerSheetOptions& o) {
  ThrowIfProblems("marker sheet", o.Validate());
  std::vector<PlacedMarker> markers;
  for (const int id : o.ids) {
    MarkerPatternResult r = MarkerPattern(o.type, id, o.size_mm);
    if (!r.pattern) ThrowInvalidArgument("marker sheet: " + r.failure);
    PlacedMarker m;
    m.id = id;
    m.pattern = std::move(*r.pattern);
    std::ostringstream label;
    label << Label(o.type) << " id " << id << " \u00b7 " << Num(o.size_mm) << " mm";
    m.label = label.str();
    markers.push_back(std::move(m));
  }
  // Every pattern of one type and size has the same extent.
  const Eigen::Vector2d extent_mm =
      (markers[0].pattern.extent_max() - markers[0].pattern.extent_min()) * 1000.0;
  const double cell_w = extent_mm.x() + o.gap_mm;
  const double cell_h = extent_mm.y() + o.label_height_mm + o.gap_mm;
  const double ruler_block = 14.0;  // ruler, its ticks and its caption
  const double usable_w = o.page_width_mm - 2.0 * o.page_margin_mm + o.gap_mm;
  const double usable_h = o.page_height_mm - 2.0 * o.page_margin_mm - ruler_block + o.gap_mm;
  const int cols = static_cast<int>(std::floor(usable_w / cell_w));
  const int rows = static_cast<int>(std::floor(usable_h / cell_h));
  if (cols < 1 || rows < 1) {
    ThrowInvalidArgument("marker sheet: size_mm: a " + Num(o.size_mm) + " mm marker (" +
                         Num(extent_mm.x()) + " mm with its margin) does not fit a " +
                         Num(o.page_width_mm) + " x " + Num(o.page_height_mm) + " mm page");
  }
  const int per_page = cols * rows;
  std::vector<SheetPage> pages;
  for (std::size_t k = 0; k < markers.size(); ++k) {
    const int slot = static_cast<int>(k) % per_page;
    if (slot == 0) {
      SheetPage page;
      page.width_mm = o.page_width_mm;
      page.height_mm = o.page_height_mm;
      page.ruler_length_mm = o.ruler_length_mm;
      page.ruler_start_mm = {o.page_margin_mm, o.page_height_mm - o.page_margin_mm - 6.0};
      std::ostringstream footer;
      footer << Label(o.type) << " markers, black square " << Num(o.size_mm)
             << " mm. Print at 100 % (no fit to page); the ruler must measure "
             << Num(o.ruler_length_mm) << " mm.";
      page.footer = footer.str();
      pages.push_back(std::move(page));
    }
    PlacedMarker m = std::move(markers[k]);
    const int col = slot % cols;
    const int row = slot / cols;
    const Eigen::Vector2d top_left(o.page_margin_mm + col * cell_w,
                                   o.page_margin_mm + row * cell_h);
    // Marker origin: its extent's top-left (min x, max y) goes to top_left.
    m.centre_mm = {top_left.x() - 1000.0 * m.pattern.extent_min().x(),
                   top_left.y() + 1000.0 * m.pattern.extent_max().y()};
    m.label_mm = {top_left.x() + extent_mm.x() / 2.0,
                  top_left.y() + extent_mm.y() + 0.75 * o.label_height_mm};
    pages.back().markers.push_back(std::move(m));
  }
  return pages;
}

Eigen::Vector2d MarkerToPageMm(const PlacedMarker& marker, const Eigen::Vector2d& marker_m) {
  return {marker.centre_mm.x() + MmFromM(marker_m.x()),
          marker.centre_mm.y() - MmFromM(marker_m.y())};
}

bool PrintsInk(double reflectance) { return reflectance <= 0.5; }

std::vector<SheetLine> SheetRulerLines(const SheetPage& page) {
  // Scale-check ruler: 1 mm ticks, longer every 5 and 10 mm (numbered every 10 mm, SheetTexts).
  const Eigen::Vector2d r = page.ruler_start_mm;
  std::vector<SheetLine> lines{{r, r + Eigen::Vector2d(page.ruler_length_mm, 0.0)}};
  const int ticks = static_cast<int>(std::floor(page.ruler_length_mm + 1e-9));
  for (int t = 0; t <= ticks; ++t) {
    const double len = t % 10 == 0 ? 3.0 : (t % 5 == 0 ? 2.0 : 1.0);
    lines.push_back({r + Eigen::Vector2d(t, 0.0), r + Eigen::Vector2d(t, -len)});
  }
  return lines;
}

std::vector<SheetText> SheetTexts(const SheetPage& page) {
  std::vector<SheetText> texts;
  for (const PlacedMarker& m : page.markers) texts.push_back({m.label_mm, 3.5, true, m.label});
  const Eigen::Vector2d r = page.ruler_start_mm;
  const int ticks = static_cast<int>(std::floor(page.ruler_length_mm + 1e-9));
  for (int t = 0; t <= ticks; t += 10) {
    texts.push_back({r + Eigen::Vector2d(t, -3.6), 2.2, true, std::to_string(t)});
  }
  texts.push_back({r + Eigen::Vector2d(0.0, 4.0), 3.0, false, page.footer});
  return texts;
}

std::string SheetPageSvg(const SheetPage& page) {
  std::ostringstream svg;
  svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Num(page.width_mm)
      << "mm\" height=\"" << Num(page.height_mm) << "mm\" viewBox=\"0 0 " << Num(page.width_mm)
      << " " << Num(page.height_mm) << "\" stroke=\"none\">\n"
      << "<rect x=\"0\" y=\"0\" width=\"" << Num(page.width_mm) << "\" height=\""
      << Num(page.height_mm) << "\" fill=\"#ffffff\"/>\n";
  for (const PlacedMarker& m : page.markers) {
    svg << "<g id=\"marker_" << m.id << "\">\n";
    const Eigen::Vector2d lo = m.pattern.extent_min();
    const Eigen::Vector2d hi = m.pattern.extent_max();
    const Eigen::Vector2d top_left = MarkerToPageMm(m, {lo.x(), hi.y()});
    svg << "<rect x=\"" << Num(top_left.x()) << "\" y=\"" << Num(top_left.y()) << "\" width=\""
        << Num(MmFromM(hi.x() - lo.x())) << "\" height=\"" << Num(MmFromM(hi.y() - lo.y()))
        << "\" fill=\"" << Fill(m.pattern.background()) << "\"/>\n";
    for (const pattern::Shape& s : m.pattern.nominal_shapes()) ShapeSvg(s, m, svg);
    svg << "</g>\n";
  }
  svg << "<g id=\"ruler\" stroke=\"#000000\" stroke-width=\"" << Num(kSheetStrokeMm) << "\">\n";
  for (const SheetLine& l : SheetRulerLines(page)) {
    svg << "<line x1=\"" << Num(l.from_mm.x()) << "\" y1=\"" << Num(l.from_mm.y()) << "\" x2=\""
        << Num(l.to_mm.x()) << "\" y2=\"" << Num(l.to_mm.y()) << "\"/>\n";
  }
  svg << "</g>\n";
  for (const SheetText& t : SheetTexts(page)) {
    svg << "<text x=\"" << Num(t.anchor_mm.x()) << "\" y=\"" << Num(t.anchor_mm.y())
        << "\" font-family=\"sans-serif\" font-size=\"" << Num(t.size_mm) << "\""
        << (t.centred ? " text-anchor=\"middle\"" : "") << " fill=\"#000000\">" << XmlEscape(t.text)
        << "</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

std::vector<int> ParseIdList(const std::string& text) {
  std::vector<int> ids;
  std::stringstream parts(text);
  std::string part;
  const auto number = [&](const std::string& s) {
    Require(!s.empty() &&
                std::all_of(s.begin(), s.end(),
                            [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }) &&
                s.size() <= 6,
            "ids: '" + text + "' is not a list like 5-8 or 3,7,9-11");
    return std::stoi(s);
  };
  while (std::getline(parts, part, ',')) {
    const std::size_t dash = part.find('-');
    if (dash == std::string::npos) {
      ids.push_back(number(part));
      continue;
    }
    const int lo = number(part.substr(0, dash));
    const int hi = number(part.substr(dash + 1));
    Require(lo <= hi && hi - lo < 10000,
            "ids: range '" + part + "' must go upwards (at most 10000 ids)");
    for (int id = lo; id <= hi; ++id) ids.push_back(id);
  }
  Require(!ids.empty(), "ids: '" + text + "' names no id");
  return ids;
}

}  // namespace waymark::markers
