// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/artm_marker.h"

#include <gtest/gtest.h>

#include <bit>

#include "engine/core/units.h"

namespace waymark::pattern {
namespace {

TEST(ArtmCodeTest, CodesAreFarFromEachOtherAndFromTheirOwnRotations) {
  // Checked over the first 200 ids against each other (the table guarantees it for all).
  for (int a = 0; a < 200; ++a) {
    const std::uint32_t ca = ArtmCode(a);
    EXPECT_GE(std::popcount(ca), 7);
    EXPECT_LE(std::popcount(ca), 18);
    for (int r = 1; r < 4; ++r)
      EXPECT_GE(ArtmCodeDistance(ca, RotateArtmCode(ca, r)), kArtmMinDistance);
    for (int b = a + 1; b < 200; ++b) {
      for (int r = 0; r < 4; ++r) {
        ASSERT_GE(ArtmCodeDistance(RotateArtmCode(ca, r), ArtmCode(b)), kArtmMinDistance)
            << a << " " << b;
      }
    }
  }
  EXPECT_NO_THROW(ArtmCode(kArtmMaxId));
  EXPECT_THROW(ArtmCode(kArtmMaxId + 1), std::invalid_argument);
  EXPECT_THROW(ArtmCode(-1), std::invalid_argument);
}

TEST(ArtmCodeTest, FourQuarterTurnsAreTheIdentityAndOneTurnMovesCells) {
  const std::uint32_t c = ArtmCode(17);
  EXPECT_EQ(RotateArtmCode(c, 4), c);
  EXPECT_EQ(RotateArtmCode(RotateArtmCode(c, 1), 3), c);
  // Cell (0, 0) (bottom-left) goes to (4, 0) (bottom-right) on a counter-clockwise quarter turn.
  EXPECT_EQ(RotateArtmCode(1u, 1), 1u << 4);
}

TEST(ArtmMarkerTest, GeometryMatchesTheCodeAndTheBorder) {
  ArtmMarkerOptions o;
  o.size_mm = 80.0;
  const PlanarPattern p = MakeArtmMarker(42, o, 1);
  const std::uint32_t code = ArtmCode(42);
  const double h = 0.04;
  EXPECT_NEAR(
      (p.FindFeaturePoint("corner_2")->truth - p.FindFeaturePoint("corner_0")->truth).norm(),
      2.0 * h * std::sqrt(2.0), 1e-12);
  // Border: dark everywhere in the outer quarter; margin light.
  EXPECT_NEAR(*p.Reflectance({-h + 0.001, 0.0}), o.dark_reflectance, 1e-12);
  EXPECT_NEAR(*p.Reflectance({0.0, h - 0.019}), o.dark_reflectance, 1e-12);
  EXPECT_NEAR(*p.Reflectance({h + 0.002, 0.0}), o.light_reflectance, 1e-12);
  // Cells: 5 x 5 of 8 mm in the inner 40 mm square.
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 5; ++i) {
      const Eigen::Vector2d centre(-0.02 + (i + 0.5) * 0.008, -0.02 + (j + 0.5) * 0.008);
      const bool dark = (code >> (j * 5 + i)) & 1u;
      EXPECT_NEAR(*p.Reflectance(centre), dark ? o.dark_reflectance : o.light_reflectance, 1e-12);
    }
  }
}

TEST(ArtmMarkerTest, ToleranceMovesCornersWithinHalfOfIt) {
  ArtmMarkerOptions o;
  o.tolerance_mm = 0.2;
  const PlanarPattern p = MakeArtmMarker(3, o, 9);
  const auto c0 = *p.FindFeaturePoint("corner_0");
  EXPECT_LE(MmFromM((c0.truth - c0.nominal).norm()), 0.1 + 1e-12);
  EXPECT_GT(MmFromM((c0.truth - c0.nominal).norm()), 0.0);
}

TEST(ArtmMarkerTest, BadOptionsNameTheField) {
  ArtmMarkerOptions o;
  o.size_mm = 0.0;
  o.tolerance_mm = -1.0;
  o.dark_reflectance = 0.9;
  const auto problems = o.Validate();
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_NE(problems[0].find("size_mm: must be > 0, got 0"), std::string::npos);
  EXPECT_NE(problems[1].find("tolerance_mm"), std::string::npos);
  EXPECT_NE(problems[2].find("light_reflectance: must be above dark_reflectance"),
            std::string::npos);
  EXPECT_THROW(MakeArtmMarker(1, o, 1), std::invalid_argument);
  EXPECT_THROW(MakeArtmMarker(1000, ArtmMarkerOptions{}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::pattern
