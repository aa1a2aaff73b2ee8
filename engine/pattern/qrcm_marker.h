// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The 3D QR-code marker (thesis 4.4.3, Figure 53) as a vector pattern: a dark square holding
// five QR codes on light tiles, four fixed ones in the corners (Ref, X_Axis, Y_Axis, Diag) and
// the identifying CodeX in the centre. The QR symbols are generated with OpenCV's objdetect
// QRCodeEncoder (version 1, error correction M) and drawn module by module as vector squares.
//
// Marker frame: origin at the centre, x to the right and y up on the printed sheet, z out of it,
// metres. Ref is at (-a, -a), X_Axis at (+a, -a), Y_Axis at (-a, +a), Diag at (+a, +a), CodeX at
// the origin, a = kQrcmCornerOffsetFraction * side. Every QR code is upright on the sheet.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/pattern/planar_pattern.h"

namespace waymark::pattern {

inline constexpr double kQrcmBorderFraction = 0.06;  // dark border around the tiles / side
inline constexpr double kQrcmTileFraction = 0.28;    // light tile (code + quiet zone) / side
inline constexpr int kQrcmQuietModules = 2;          // light modules around each symbol
inline constexpr double kQrcmCornerOffsetFraction =
    0.5 - kQrcmBorderFraction - kQrcmTileFraction / 2;
inline constexpr int kQrcmMaxId = 99999;

// Texts of the five codes; the centre code carries the id.
inline constexpr const char* kQrcmRefText = "WM:REF";
inline constexpr const char* kQrcmXAxisText = "WM:X";
inline constexpr const char* kQrcmYAxisText = "WM:Y";
inline constexpr const char* kQrcmDiagText = "WM:DIAG";
std::string QrcmIdText(int id);                               // "WM:ID:5"
std::optional<int> ParseQrcmIdText(const std::string& text);  // nullopt unless exactly that form

// QR modules of `text`, row-major from the top-left, true = dark, without quiet zone.
struct QrModules {
  int size = 0;
  std::vector<bool> dark;
};
QrModules EncodeQr(const std::string& text);

struct QrcmMarkerOptions {
  double size_mm = 60.0;      // outer side of the dark square, mm
  double tolerance_mm = 0.0;  // ± print tolerance between two features, mm
  double dark_reflectance = 0.05;
  double light_reflectance = 0.85;

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// Feature points "ref", "x_axis", "y_axis", "diag", "code" (tile centres). Features: 0 = dark
// square, 1..5 = the tiles with their codes in that order.
PlanarPattern MakeQrcmMarker(int id, const QrcmMarkerOptions& options, std::uint64_t seed);

}  // namespace waymark::pattern
