// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/artm_marker.h"

#include <bit>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::pattern {
namespace {

constexpr std::uint32_t kAllCells = (1u << (kArtmCodeCells * kArtmCodeCells)) - 1u;

bool Bit(std::uint32_t code, int i, int j) { return (code >> (j * kArtmCodeCells + i)) & 1u; }

const std::vector<std::uint32_t>& CodeTable() {
  static const std::vector<std::uint32_t> table = [] {
    std::vector<std::uint32_t> codes;
    std::vector<std::uint32_t> rotations;  // all four rotations of every accepted code
    Random random(HashName("artm_code_table"));
    while (static_cast<int>(codes.size()) <= kArtmMaxId) {
      const std::uint32_t candidate = static_cast<std::uint32_t>(random.Next()) & kAllCells;
      const int dark = std::popcount(candidate);
      if (dark < 7 || dark > 18) continue;
      bool ok = true;
      for (int r = 1; r < 4 && ok; ++r) {
        ok = ArtmCodeDistance(candidate, RotateArtmCode(candidate, r)) >= kArtmMinDistance;
      }
      for (std::size_t k = 0; k < rotations.size() && ok; ++k) {
        ok = ArtmCodeDistance(candidate, rotations[k]) >= kArtmMinDistance;
      }
      if (!ok) continue;
      codes.push_back(candidate);
      for (int r = 0; r < 4; ++r) rotations.push_back(RotateArtmCode(candidate, r));
    }
    return codes;
  }();
  return table;
}

}  // namespace

std::uint32_t RotateArtmCode(std::uint32_t code, int quarter_turns) {
  const int n = kArtmCodeCells;
  quarter_turns = ((quarter_turns % 4) + 4) % 4;
  for (int t = 0; t < quarter_turns; ++t) {
    std::uint32_t rotated = 0;
    // A quarter turn counter-clockwise about the centre moves cell (i, j) to (n-1-j, i).
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        if (Bit(code, i, j)) rotated |= 1u << (i * n + (n - 1 - j));
      }
    }
    code = rotated;
  }
  return code;
}

int ArtmCodeDistance(std::uint32_t a, std::uint32_t b) { return std::popcount(a ^ b); }

std::uint32_t ArtmCode(int id) {
  Require(id >= 0 && id <= kArtmMaxId,
          "ARTM id must be in [0, " + std::to_string(kArtmMaxId) + "], got " + std::to_string(id));
  return CodeTable()[static_cast<std::size_t>(id)];
}

std::vector<std::string> ArtmMarkerOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(size_mm > 0.0, "size_mm", size_mm, "must be > 0");
  check(tolerance_mm >= 0.0, "tolerance_mm", tolerance_mm, "must be >= 0");
  check(dark_reflectance >= 0.0 && dark_reflectance <= 1.0, "dark_reflectance", dark_reflectance,
        "must be in [0, 1]");
  check(light_reflectance >= 0.0 && light_reflectance <= 1.0, "light_reflectance",
        light_reflectance, "must be in [0, 1]");
  check(light_reflectance > dark_reflectance, "light_reflectance", light_reflectance,
        "must be above dark_reflectance");
  return problems;
}

PlanarPattern MakeArtmMarker(int id, const ArtmMarkerOptions& o, std::uint64_t seed) {
  ThrowIfProblems("ARTM marker", o.Validate());
  const std::uint32_t code = ArtmCode(id);
  const double h = MFromMm(o.size_mm) / 2.0;
  const double margin = kArtmMarginFraction * 2.0 * h;
  PlanarPattern p("artm_" + std::to_string(id), {-h - margin, -h - margin},
                  {h + margin, h + margin}, o.light_reflectance);
  p.Add(Rectangle({-h, -h}, {h, h}, o.dark_reflectance, 0));
  const double inner = h - kArtmBorderFraction * 2.0 * h;
  p.Add(Rectangle({-inner, -inner}, {inner, inner}, o.light_reflectance, 1));
  const double cell = 2.0 * inner / kArtmCodeCells;
  for (int j = 0; j < kArtmCodeCells; ++j) {
    for (int i = 0; i < kArtmCodeCells; ++i) {
      if (!Bit(code, i, j)) continue;
      const Eigen::Vector2d lo(-inner + i * cell, -inner + j * cell);
      p.Add(Rectangle(lo, lo + Eigen::Vector2d(cell, cell), o.dark_reflectance, 1));
    }
  }
  p.AddFeaturePoint("corner_0", {-h, -h}, 0);
  p.AddFeaturePoint("corner_1", {h, -h}, 0);
  p.AddFeaturePoint("corner_2", {h, h}, 0);
  p.AddFeaturePoint("corner_3", {-h, h}, 0);
  PlanarPattern built = p.MakeManufactured(MFromMm(o.tolerance_mm), seed);
  built.Prepare();
  return built;
}

}  // namespace waymark::pattern
