// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/sheet_pdf.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::markers {
namespace {

// Fixed-point number with at most 4 decimals (1e-4 pt = 35 nm), no trailing zeros.
std::string Num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.4f", std::abs(v) < 5e-5 ? 0.0 : v);
  std::string t = buffer;
  while (t.back() == '0') t.pop_back();
  if (t.back() == '.') t.pop_back();
  return t;
}

// Helvetica advance widths (Adobe AFM, 1/1000 em) of the printable ASCII characters 32..126.
constexpr int kHelveticaWidths[95] = {
    278,  278, 355, 556, 556, 889, 667, 191, 333, 333, 389, 584, 278, 333, 278, 278,  // ' '../
    556,  556, 556, 556, 556, 556, 556, 556, 556, 556, 278, 278, 584, 584, 584, 556,  // 0..?
    1015, 667, 667, 722, 722, 667, 611, 778, 722, 278, 500, 667, 556, 833, 722, 778,  // @..O
    667,  778, 722, 667, 611, 722, 667, 944, 667, 667, 611, 278, 278, 278, 469, 556,  // P.._
    333,  556, 556, 500, 556, 556, 278, 556, 556, 222, 222, 500, 222, 833, 556, 556,  // `..o
    556,  556, 333, 500, 278, 556, 500, 722, 500, 500, 500, 334, 260, 334, 584};      // p..~

// Decodes UTF-8 into WinAnsi bytes (U+0000..U+00FF kept, the rest '?').
std::string WinAnsi(const std::string& utf8) {
  std::string out;
  for (std::size_t i = 0; i < utf8.size();) {
    const auto b = static_cast<unsigned char>(utf8[i]);
    if (b < 0x80) {
      out += static_cast<char>(b);
      ++i;
      continue;
    }
    int extra = b >= 0xf0 ? 3 : (b >= 0xe0 ? 2 : (b >= 0xc0 ? 1 : 0));
    unsigned code = extra == 1 ? (b & 0x1fu) : (extra == 2 ? (b & 0x0fu) : (b & 0x07u));
    ++i;
    for (; extra > 0 && i < utf8.size(); --extra, ++i)
      code = (code << 6) | (static_cast<unsigned char>(utf8[i]) & 0x3fu);
    out += code >= 0xa0 && code <= 0xff ? static_cast<char>(code) : '?';
  }
  return out;
}

// Width of WinAnsi text in em (Latin-1 letters beyond ASCII approximated by 556, the digit width).
double HelveticaWidthEm(const std::string& win_ansi) {
  double w = 0.0;
  for (const char ch : win_ansi) {
    const auto c = static_cast<unsigned char>(ch);
    w += c >= 32 && c <= 126 ? kHelveticaWidths[c - 32] : (c == 0xb7 ? 278 : 556);
  }
  return w / 1000.0;
}

class PageContent {
 public:
  explicit PageContent(double height_mm) : height_mm_(height_mm) {}

  // Page mm (y down) to PDF points (y up).
  Eigen::Vector2d Pt(const Eigen::Vector2d& mm) const {
    return {kPtPerMm * mm.x(), kPtPerMm * (height_mm_ - mm.y())};
  }
  void MoveTo(const Eigen::Vector2d& mm) { Op(mm, "m"); }
  void LineTo(const Eigen::Vector2d& mm) { Op(mm, "l"); }
  void CurveTo(const Eigen::Vector2d& c1, const Eigen::Vector2d& c2, const Eigen::Vector2d& end) {
    const Eigen::Vector2d a = Pt(c1), b = Pt(c2), e = Pt(end);
    s_ << Num(a.x()) << ' ' << Num(a.y()) << ' ' << Num(b.x()) << ' ' << Num(b.y()) << ' '
       << Num(e.x()) << ' ' << Num(e.y()) << " c\n";
  }
  std::ostringstream& raw() { return s_; }
  std::string str() const { return s_.str(); }

 private:
  void Op(const Eigen::Vector2d& mm, const char* op) {
    const Eigen::Vector2d p = Pt(mm);
    s_ << Num(p.x()) << ' ' << Num(p.y()) << ' ' << op << '\n';
  }
  double height_mm_;
  std::ostringstream s_;
};

// Arc of radius r about c (marker frame, metres) from angle a0 by `sweep` (signed, radians),
// appended as cubic Beziers of at most 90 degrees; the current point must be at the arc's start.
// The marker-to-page map is a similarity, so the curves stay exact under it.
void Arc(PageContent& pdf, const PlacedMarker& m, const Eigen::Vector2d& c, double r, double a0,
         double sweep) {
  const int n = std::max(1, static_cast<int>(std::ceil(std::abs(sweep) / (kPi / 2.0) - 1e-9)));
  const double step = sweep / n;
  const double k = 4.0 / 3.0 * std::tan(step / 4.0) * r;  // control arm, signed with the sweep
  for (int i = 0; i < n; ++i) {
    const double t0 = a0 + i * step;
    const double t1 = t0 + step;
    const Eigen::Vector2d u0(std::cos(t0), std::sin(t0));
    const Eigen::Vector2d u1(std::cos(t1), std::sin(t1));
    const Eigen::Vector2d p0 = c + r * u0;
    const Eigen::Vector2d p1 = c + r * u1;
    pdf.CurveTo(MarkerToPageMm(m, p0 + k * Eigen::Vector2d(-u0.y(), u0.x())),
                MarkerToPageMm(m, p1 - k * Eigen::Vector2d(-u1.y(), u1.x())),
                MarkerToPageMm(m, p1));
  }
}

void FullCircle(PageContent& pdf, const PlacedMarker& m, const Eigen::Vector2d& c, double r,
                double direction) {
  pdf.MoveTo(MarkerToPageMm(m, c + Eigen::Vector2d(r, 0.0)));
  Arc(pdf, m, c, r, 0.0, direction * 2.0 * kPi);
  pdf.raw() << "h\n";
}

void ShapePdf(const pattern::Shape& s, const PlacedMarker& m, PageContent& pdf) {
  pdf.raw() << (PrintsInk(s.reflectance) ? "0 g\n" : "1 g\n");
  switch (s.kind) {
    case pattern::ShapeKind::kPolygon:
      for (std::size_t i = 0; i < s.vertices.size(); ++i) {
        if (i == 0) {
          pdf.MoveTo(MarkerToPageMm(m, s.vertices[i]));
        } else {
          pdf.LineTo(MarkerToPageMm(m, s.vertices[i]));
        }
      }
      pdf.raw() << "h f\n";
      break;
    case pattern::ShapeKind::kCircle:
      FullCircle(pdf, m, s.center, s.radius_m, 1.0);
      pdf.raw() << "f\n";
      break;
    case pattern::ShapeKind::kRing:
      // Outer and inner circle; the even-odd rule leaves the hole unpainted (what lies under it
      // stays visible, as in the SVG's evenodd path).
      FullCircle(pdf, m, s.center, s.radius_m, 1.0);
      FullCircle(pdf, m, s.center, s.inner_radius_m, -1.0);
      pdf.raw() << "f*\n";
      break;
    case pattern::ShapeKind::kSector: {
      double sweep = std::fmod(s.end_angle_rad - s.start_angle_rad, 2.0 * kPi);
      if (sweep <= 0.0) sweep += 2.0 * kPi;
      const double a0 = s.start_angle_rad;
      const double a1 = a0 + sweep;
      const auto at = [&](double r, double a) -> Eigen::Vector2d {
        return s.center + r * Eigen::Vector2d(std::cos(a), std::sin(a));
      };
      pdf.MoveTo(MarkerToPageMm(m, at(s.radius_m, a0)));
      Arc(pdf, m, s.center, s.radius_m, a0, sweep);
      if (s.inner_radius_m > 0.0) {
        pdf.LineTo(MarkerToPageMm(m, at(s.inner_radius_m, a1)));
        Arc(pdf, m, s.center, s.inner_radius_m, a1, -sweep);
      } else {
        pdf.LineTo(MarkerToPageMm(m, s.center));
      }
      pdf.raw() << "h f\n";
      break;
    }
  }
}

std::string PageStream(const SheetPage& page) {
  PageContent pdf(page.height_mm);
  for (const PlacedMarker& m : page.markers) {
    const Eigen::Vector2d lo = m.pattern.extent_min();
    const Eigen::Vector2d hi = m.pattern.extent_max();
    pdf.raw() << (PrintsInk(m.pattern.background()) ? "0 g\n" : "1 g\n");
    pdf.MoveTo(MarkerToPageMm(m, lo));
    pdf.LineTo(MarkerToPageMm(m, {hi.x(), lo.y()}));
    pdf.LineTo(MarkerToPageMm(m, hi));
    pdf.LineTo(MarkerToPageMm(m, {lo.x(), hi.y()}));
    pdf.raw() << "h f\n";
    for (const pattern::Shape& s : m.pattern.nominal_shapes()) ShapePdf(s, m, pdf);
  }
  pdf.raw() << "0 G " << Num(kSheetStrokeMm * kPtPerMm) << " w 0 J\n";
  for (const SheetLine& l : SheetRulerLines(page)) {
    pdf.MoveTo(l.from_mm);
    pdf.LineTo(l.to_mm);
    pdf.raw() << "S\n";
  }
  pdf.raw() << "0 g\n";
  for (const SheetText& t : SheetTexts(page)) {
    const double size_pt = t.size_mm * kPtPerMm;
    Eigen::Vector2d p = pdf.Pt(t.anchor_mm);
    if (t.centred) p.x() -= 0.5 * size_pt * HelveticaWidthEm(WinAnsi(t.text));
    pdf.raw() << "BT /F1 " << Num(size_pt) << " Tf " << Num(p.x()) << ' ' << Num(p.y()) << " Td "
              << PdfLiteralString(t.text) << " Tj ET\n";
  }
  return pdf.str();
}

}  // namespace

std::string PdfLiteralString(const std::string& utf8) {
  std::string out = "(";
  for (const char ch : WinAnsi(utf8)) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '(' || c == ')' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 32 || c > 126) {
      char octal[8];
      std::snprintf(octal, sizeof octal, "\\%03o", static_cast<unsigned>(c));
      out += octal;
    } else {
      out += ch;
    }
  }
  return out + ")";
}

std::string SheetPdf(const std::vector<SheetPage>& pages) {
  Require(!pages.empty(), "SheetPdf: pages: must hold at least one page, got 0");
  // Objects: 1 catalog, 2 page tree, 3 font, then per page its page object and content stream.
  const int count = 3 + 2 * static_cast<int>(pages.size());
  std::vector<std::string> objects(static_cast<std::size_t>(count) + 1);
  objects[1] = "<< /Type /Catalog /Pages 2 0 R >>";
  std::string kids;
  for (std::size_t k = 0; k < pages.size(); ++k)
    kids += (k ? " " : "") + std::to_string(4 + 2 * k) + " 0 R";
  objects[2] =
      "<< /Type /Pages /Kids [" + kids + "] /Count " + std::to_string(pages.size()) + " >>";
  objects[3] = "<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica /Encoding /WinAnsiEncoding >>";
  for (std::size_t k = 0; k < pages.size(); ++k) {
    const SheetPage& page = pages[k];
    const std::size_t page_obj = 4 + 2 * k;
    objects[page_obj] = "<< /Type /Page /Parent 2 0 R /MediaBox [0 0 " +
                        Num(page.width_mm * kPtPerMm) + " " + Num(page.height_mm * kPtPerMm) +
                        "] /Resources << /Font << /F1 3 0 R >> >> /Contents " +
                        std::to_string(page_obj + 1) + " 0 R >>";
    const std::string stream = PageStream(page);
    objects[page_obj + 1] =
        "<< /Length " + std::to_string(stream.size()) + " >>\nstream\n" + stream + "\nendstream";
  }
  // A binary comment after the header tells transfer tools the file is not plain text.
  std::string pdf = "%PDF-1.4\n%\xe2\xe3\xcf\xd3\n";
  std::vector<std::size_t> offsets(objects.size(), 0);
  for (int i = 1; i <= count; ++i) {
    offsets[static_cast<std::size_t>(i)] = pdf.size();
    pdf += std::to_string(i) + " 0 obj\n" + objects[static_cast<std::size_t>(i)] + "\nendobj\n";
  }
  const std::size_t xref = pdf.size();
  pdf += "xref\n0 " + std::to_string(count + 1) + "\n0000000000 65535 f \n";
  for (int i = 1; i <= count; ++i) {
    char entry[32];
    std::snprintf(entry, sizeof entry, "%010zu 00000 n \n", offsets[static_cast<std::size_t>(i)]);
    pdf += entry;
  }
  pdf += "trailer\n<< /Size " + std::to_string(count + 1) + " /Root 1 0 R >>\nstartxref\n" +
         std::to_string(xref) + "\n%%EOF\n";
  return pdf;
}

}  // namespace waymark::markers
