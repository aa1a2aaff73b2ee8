// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/qrcm_marker.h"

#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::pattern {

std::string QrcmIdText(int id) {
  Require(id >= 0 && id <= kQrcmMaxId,
          "QRCM id must be in [0, " + std::to_string(kQrcmMaxId) + "], got " + std::to_string(id));
  return "WM:ID:" + std::to_string(id);
}

std::optional<int> ParseQrcmIdText(const std::string& text) {
  const std::string prefix = "WM:ID:";
  if (text.rfind(prefix, 0) != 0) return std::nullopt;
  const std::string digits = text.substr(prefix.size());
  if (digits.empty() || digits.size() > 5) return std::nullopt;
  for (const char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
  }
  if (digits.size() > 1 && digits[0] == '0') return std::nullopt;  // one spelling per id
  return std::stoi(digits);
}

QrModules EncodeQr(const std::string& text) {
  cv::QRCodeEncoder::Params params;
  params.version = 1;
  params.correction_level = cv::QRCodeEncoder::CORRECT_LEVEL_M;
  params.mode = cv::QRCodeEncoder::MODE_BYTE;
  cv::Mat image;
  cv::QRCodeEncoder::create(params)->encode(text, image);
  Require(!image.empty() && image.type() == CV_8UC1, "QR encoding of '" + text + "' failed");
  // The encoder may add a quiet zone: the symbol is the bounding box of the dark modules (the
  // finder patterns sit in three of its corners).
  int x0 = image.cols, y0 = image.rows, x1 = -1, y1 = -1;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      if (image.at<std::uint8_t>(y, x) < 128) {
        x0 = std::min(x0, x);
        y0 = std::min(y0, y);
        x1 = std::max(x1, x);
        y1 = std::max(y1, y);
      }
    }
  }
  Require(x1 - x0 == y1 - y0 && x1 - x0 + 1 == 21, "QR symbol of '" + text + "' is not version 1");
  QrModules m;
  m.size = x1 - x0 + 1;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) m.dark.push_back(image.at<std::uint8_t>(y, x) < 128);
  }
  return m;
}

std::vector<std::string> QrcmMarkerOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(size_mm > 0.0, "size_mm", size_mm, "must be > 0");
  check(tolerance_mm >= 0.0, "tolerance_mm", tolerance_mm, "must be >= 0");
  check(dark_reflectance >= 0.0 && dark_reflectance <= 1.0, "dark_reflectance", dark_reflectance,
        "must be in [0, 1]");
  check(
      light_reflectance >= 0.0 && light_reflectance <= 1.0 && light_reflectance > dark_reflectance,
      "light_reflectance", light_reflectance, "must be in [0, 1] and above dark_reflectance");
  return problems;
}

PlanarPattern MakeQrcmMarker(int id, const QrcmMarkerOptions& o, std::uint64_t seed) {
  ThrowIfProblems("QRCM marker", o.Validate());
  const double side = MFromMm(o.size_mm);
  const double h = side / 2.0;
  const double margin = 0.1 * side;
  PlanarPattern p("qrcm_" + std::to_string(id), {-h - margin, -h - margin},
                  {h + margin, h + margin}, o.light_reflectance);
  p.Add(Rectangle({-h, -h}, {h, h}, o.dark_reflectance, 0));
  const double a = kQrcmCornerOffsetFraction * side;
  const double tile = kQrcmTileFraction * side;
  struct Tile {
    const char* name;
    Eigen::Vector2d centre;
    std::string text;
  };
  const Tile tiles[5] = {{"ref", {-a, -a}, kQrcmRefText},
                         {"x_axis", {a, -a}, kQrcmXAxisText},
                         {"y_axis", {-a, a}, kQrcmYAxisText},
                         {"diag", {a, a}, kQrcmDiagText},
                         {"code", {0.0, 0.0}, QrcmIdText(id)}};
  for (int k = 0; k < 5; ++k) {
    const Tile& t = tiles[k];
    const int feature = k + 1;
    const Eigen::Vector2d half(tile / 2.0, tile / 2.0);
    p.Add(Rectangle(t.centre - half, t.centre + half, o.light_reflectance, feature));
    const QrModules qr = EncodeQr(t.text);
    const double module = tile / (qr.size + 2 * kQrcmQuietModules);
    // Top-left corner of the symbol (row 0 is the top, +y on the sheet).
    const Eigen::Vector2d top_left =
        t.centre + Eigen::Vector2d(-qr.size * module / 2.0, qr.size * module / 2.0);
    for (int r = 0; r < qr.size; ++r) {
      // Horizontal runs of dark modules become one rectangle each.
      for (int c = 0; c < qr.size;) {
        if (!qr.dark[static_cast<std::size_t>(r * qr.size + c)]) {
          ++c;
          continue;
        }
        int end = c;
        while (end < qr.size && qr.dark[static_cast<std::size_t>(r * qr.size + end)]) ++end;
        const Eigen::Vector2d lo = top_left + Eigen::Vector2d(c * module, -(r + 1) * module);
        const Eigen::Vector2d hi = top_left + Eigen::Vector2d(end * module, -r * module);
        p.Add(Rectangle(lo, hi, o.dark_reflectance, feature));
        c = end;
      }
    }
    p.AddFeaturePoint(t.name, t.centre, feature);
  }
  PlanarPattern built = p.MakeManufactured(MFromMm(o.tolerance_mm), seed);
  built.Prepare();
  return built;
}

}  // namespace waymark::pattern
