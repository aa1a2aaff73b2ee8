// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Marker sheets as PDF: a small dependency-free PDF 1.4 writer for the pages of
// BuildMarkerSheet (marker_sheet.h). Everything is vector: polygons as paths, circles, rings and
// sectors as cubic Bezier arcs (at most 90 degrees each, radial error <= 2.7e-4 of the radius,
// i.e. 2.7 um on a 10 mm disc), rings with an even-odd hole; black or white fills by reflectance
// as in the SVG; labels, ruler numbers and footer in the standard Helvetica font (base-14, not
// embedded, WinAnsi encoding); the ruler as 0.15 mm strokes with mm ticks.
//
// Units: PDF points, 1 mm = 72 / 25.4 pt, origin at the page's bottom-left corner, y up; the
// page geometry comes from the sheet (mm, y down) through MarkerToPageMm / SheetRulerLines /
// SheetTexts and is flipped here only. MediaBox = page size in points.

#include <string>
#include <vector>

#include "engine/markers/marker_sheet.h"

namespace waymark::markers {

inline constexpr double kPtPerMm = 72.0 / 25.4;

// One PDF page per SheetPage, in order; the whole file as bytes (with an exact xref table).
// Throws std::invalid_argument for an empty page list.
std::string SheetPdf(const std::vector<SheetPage>& pages);

// A PDF literal string "(...)" for text: parentheses and backslashes escaped, UTF-8 characters
// U+00A0..U+00FF as WinAnsi octal escapes (e.g. the middle dot as \267), others as '?'.
std::string PdfLiteralString(const std::string& utf8);

}  // namespace waymark::markers
