// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/fpm_pattern.h"

#include <bit>
#include <unordered_map>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::pattern {
namespace {

using G = FpmGeometry;

constexpr double kWhite = 0.85;
constexpr double kBlack = 0.05;

int Distance(std::uint16_t a, std::uint16_t b) {
  return std::popcount(static_cast<unsigned>(a ^ b));
}

std::vector<std::uint16_t> BuildTable() {
  std::vector<std::uint16_t> table;
  std::vector<bool> forbidden(1u << 16, false);
  for (unsigned w = 0; w < (1u << 16); ++w) {
    const auto word = static_cast<std::uint16_t>(w);
    if (forbidden[w]) continue;
    const int ones = std::popcount(w);
    if (ones < 4 || ones > 12) continue;
    if (Distance(word, FpmTurnCode(word)) < kFpmMinCodeDistance) continue;
    table.push_back(word);
    for (const std::uint16_t v : {word, FpmTurnCode(word)}) {
      for (unsigned x = 0; x < (1u << 16); ++x) {
        if (Distance(static_cast<std::uint16_t>(x), v) < kFpmMinCodeDistance) forbidden[x] = true;
      }
    }
  }
  return table;
}

}  // namespace

std::uint16_t FpmTurnCode(std::uint16_t code) {
  return static_cast<std::uint16_t>((code << 8) | (code >> 8));
}

const std::vector<std::uint16_t>& FpmCodeTable() {
  static const std::vector<std::uint16_t> table = BuildTable();
  return table;
}

int FpmMaxMarkerId() { return static_cast<int>(FpmCodeTable().size()); }

std::optional<int> FpmIdOfCode(std::uint16_t code) {
  static const std::unordered_map<std::uint16_t, int> ids = [] {
    std::unordered_map<std::uint16_t, int> m;
    const auto& table = FpmCodeTable();
    for (std::size_t i = 0; i < table.size(); ++i) m[table[i]] = static_cast<int>(i) + 1;
    return m;
  }();
  const auto it = ids.find(code);
  if (it == ids.end()) return std::nullopt;
  return it->second;
}

Eigen::Vector2d FpmSubmarkerCentre(int index, double size_m) {
  Require(index >= 1 && index <= 5,
          "FPM sub-marker index must be 1..5, got " + std::to_string(index));
  const double d = G::kCornerOffset * size_m;
  switch (index) {
    case 1:
      return {-d, -d};
    case 2:
      return {d, -d};
    case 3:
      return {d, d};
    case 4:
      return {-d, d};
    default:
      return {0.0, 0.0};
  }
}

const std::vector<std::string>& FpmPointNames() {
  static const std::vector<std::string> names = {"sub_1", "sub_2", "sub_3", "sub_4", "sub_id"};
  return names;
}

Shape FpmBitSector(int submarker_index, int bit, double size_m, double reflectance) {
  Require(bit >= 0 && bit < G::kCodeBits, "FPM code bit must be 0..15, got " + std::to_string(bit));
  const double r = G::kDiscRadius * size_m;
  const double step = 2.0 * kPi / G::kCodeBits;
  return Sector(FpmSubmarkerCentre(submarker_index, size_m), G::kCodeInnerRadius * r,
                G::kCodeOuterRadius * r, bit * step, (bit + 1) * step, reflectance,
                submarker_index - 1);
}

PlanarPattern MakeFpmMarker(int id, double size_mm, double tolerance_mm, std::uint64_t seed) {
  Require(size_mm > 0.0, "FPM size_mm must be > 0, got " + std::to_string(size_mm));
  Require(tolerance_mm >= 0.0,
          "FPM tolerance_mm must be >= 0, got " + std::to_string(tolerance_mm));
  Require(id >= G::kFirstMarkerId && id <= FpmMaxMarkerId(),
          "FPM id must be " + std::to_string(G::kFirstMarkerId) + ".." +
              std::to_string(FpmMaxMarkerId()) + ", got " + std::to_string(id));
  const double s = MFromMm(size_mm);
  const double h = 0.5 * s;
  const double e = h + G::kQuietZone * s;
  PlanarPattern p("fpm_" + std::to_string(id), {-e, -e}, {e, e}, kWhite);
  const int square_feature = 5;
  p.Add(Rectangle({-h, -h}, {h, h}, kBlack, square_feature));
  const double r = G::kDiscRadius * s;
  const double step = 2.0 * kPi / G::kCodeBits;
  for (int index = 1; index <= 5; ++index) {
    const int feature = index - 1;
    const Eigen::Vector2d c = FpmSubmarkerCentre(index, s);
    const int sub_id = index <= 4 ? index : id;
    const std::uint16_t code = FpmCodeTable()[static_cast<std::size_t>(sub_id - 1)];
    p.Add(Circle(c, r, kWhite, feature));
    p.Add(Sector(c, 0.0, G::kPropellerRadius * r, 0.0, 0.5 * kPi, kBlack, feature));
    p.Add(Sector(c, 0.0, G::kPropellerRadius * r, kPi, 1.5 * kPi, kBlack, feature));
    for (int bit = 0; bit < G::kCodeBits; ++bit) {
      if (((code >> bit) & 1u) == 0) continue;
      p.Add(Sector(c, G::kCodeInnerRadius * r, G::kCodeOuterRadius * r, bit * step,
                   (bit + 1) * step, kBlack, feature));
    }
    p.AddFeaturePoint(FpmPointNames()[static_cast<std::size_t>(feature)], c, feature);
  }
  PlanarPattern built = p.MakeManufactured(MFromMm(tolerance_mm), seed);
  built.Prepare();
  return built;
}

}  // namespace waymark::pattern
