// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/fpm_pattern.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>

#include "engine/core/units.h"
#include "engine/pattern/bit_grid_pattern.h"

namespace waymark::pattern {
namespace {

using G = FpmGeometry;

int Distance(std::uint16_t a, std::uint16_t b) {
  return std::popcount(static_cast<unsigned>(a ^ b));
}

TEST(FpmCodeTableTest, EveryPairDiffersInEnoughBitsAlsoTurnedBy180Degrees) {
  const auto& table = FpmCodeTable();
  // Ids 1..4 are the corners; at least 30 marker ids remain.
  ASSERT_GE(FpmMaxMarkerId(), G::kFirstMarkerId + 30);
  EXPECT_EQ(FpmMaxMarkerId(), 43);  // docs/scenario.md states the id range 5..43
  for (std::size_t i = 0; i < table.size(); ++i) {
    const int ones = std::popcount(static_cast<unsigned>(table[i]));
    EXPECT_GE(ones, 4);
    EXPECT_LE(ones, 12);
    EXPECT_GE(Distance(table[i], FpmTurnCode(table[i])), kFpmMinCodeDistance) << i;
    for (std::size_t j = i + 1; j < table.size(); ++j) {
      EXPECT_GE(Distance(table[i], table[j]), kFpmMinCodeDistance) << i << " " << j;
      EXPECT_GE(Distance(table[i], FpmTurnCode(table[j])), kFpmMinCodeDistance) << i << " " << j;
    }
  }
  EXPECT_EQ(FpmIdOfCode(table[6]), 7);
  EXPECT_FALSE(FpmIdOfCode(FpmTurnCode(table[6])).has_value());
  EXPECT_FALSE(FpmIdOfCode(static_cast<std::uint16_t>(table[6] ^ 0x0010u)).has_value());
}

TEST(FpmPatternTest, SubmarkersCarryPropellerAndCodeWhereTheLayoutSays) {
  const double s = 0.06;
  const PlanarPattern p = MakeFpmMarker(7, 60.0, 0.0, 1);
  ASSERT_EQ(p.feature_points().size(), 5u);
  const double r = G::kDiscRadius * s;
  for (int index = 1; index <= 5; ++index) {
    const Eigen::Vector2d c = FpmSubmarkerCentre(index, s);
    EXPECT_EQ(p.feature_points()[static_cast<std::size_t>(index - 1)].name,
              FpmPointNames()[static_cast<std::size_t>(index - 1)]);
    EXPECT_LT((p.feature_points()[static_cast<std::size_t>(index - 1)].truth - c).norm(), 1e-12);
    // Propeller: black in the first and third quadrant, white in the others.
    const double q = 0.2 * r;
    EXPECT_LT(*p.Reflectance(c + Eigen::Vector2d(q, q)), 0.5);
    EXPECT_GT(*p.Reflectance(c + Eigen::Vector2d(-q, q)), 0.5);
    EXPECT_LT(*p.Reflectance(c + Eigen::Vector2d(-q, -q)), 0.5);
    EXPECT_GT(*p.Reflectance(c + Eigen::Vector2d(q, -q)), 0.5);
    // White margin, black square outside the disc.
    EXPECT_GT(*p.Reflectance(c + Eigen::Vector2d(0.9 * r, 0.0)), 0.5);
    EXPECT_LT(*p.Reflectance(c + Eigen::Vector2d(1.2 * r, 0.0)), 0.5);
    // Code bits.
    const int sub_id = index <= 4 ? index : 7;
    const std::uint16_t code = FpmCodeTable()[static_cast<std::size_t>(sub_id - 1)];
    for (int bit = 0; bit < G::kCodeBits; ++bit) {
      const double a = (bit + 0.5) * 2.0 * kPi / G::kCodeBits;
      const double rr = 0.63 * r;
      const bool black = *p.Reflectance(c + rr * Eigen::Vector2d(std::cos(a), std::sin(a))) < 0.5;
      EXPECT_EQ(black, ((code >> bit) & 1u) != 0) << index << " bit " << bit;
    }
  }
  // Quiet zone outside the square.
  EXPECT_GT(*p.Reflectance({0.55 * s, 0.0}), 0.5);
  EXPECT_LT(*p.Reflectance({0.48 * s, 0.0}), 0.5);
}

TEST(FpmPatternTest, PrintToleranceMovesEachSubmarkerWithinHalfTheTolerance) {
  const PlanarPattern p = MakeFpmMarker(5, 60.0, 0.1, 42);
  bool moved = false;
  for (const auto& fp : p.feature_points()) {
    EXPECT_LE((fp.truth - fp.nominal).norm(), 0.5 * MFromMm(0.1) + 1e-12);
    moved = moved || (fp.truth - fp.nominal).norm() > 1e-7;
  }
  EXPECT_TRUE(moved);
}

TEST(FpmPatternTest, BadArgumentsAreRejected) {
  EXPECT_THROW(MakeFpmMarker(4, 60.0, 0.0, 1), std::invalid_argument);  // id of a corner
  EXPECT_THROW(MakeFpmMarker(FpmMaxMarkerId() + 1, 60.0, 0.0, 1), std::invalid_argument);
  EXPECT_THROW(MakeFpmMarker(5, 0.0, 0.0, 1), std::invalid_argument);
  EXPECT_THROW(MakeFpmMarker(5, 60.0, -0.1, 1), std::invalid_argument);
  EXPECT_THROW(FpmSubmarkerCentre(6, 0.06), std::invalid_argument);
  EXPECT_THROW(FpmBitSector(1, 16, 0.06, 0.0), std::invalid_argument);
}

TEST(BitGridPatternTest, CellsAndBorderCorners) {
  BitGrid grid;
  grid.cells = 4;
  grid.black.assign(16, true);
  grid.black[5] = false;  // row 1, col 1
  const PlanarPattern p = MakeBitGridMarker("g", grid, 40.0, 0, 1.0, 0.0, 1);
  // Cell (1, 1) centre: x = -20 + 15 mm, y = 20 - 15 mm.
  EXPECT_GT(*p.Reflectance({-0.005, 0.005}), 0.5);
  EXPECT_LT(*p.Reflectance({0.005, 0.005}), 0.5);
  EXPECT_GT(*p.Reflectance({0.025, 0.0}), 0.5);  // quiet zone
  ASSERT_TRUE(p.FindFeaturePoint("corner_2").has_value());
  EXPECT_NEAR(p.FindFeaturePoint("corner_2")->nominal.x(), 0.02, 1e-12);
  grid.black.pop_back();
  EXPECT_THROW(MakeBitGridMarker("g", grid, 40.0, 0, 1.0, 0.0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::pattern
