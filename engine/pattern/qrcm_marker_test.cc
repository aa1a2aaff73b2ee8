// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/qrcm_marker.h"

#include <gtest/gtest.h>

#include "engine/core/units.h"

namespace waymark::pattern {
namespace {

TEST(QrcmMarkerTest, IdTextsRoundTripAndOtherTextsAreNotIds) {
  EXPECT_EQ(QrcmIdText(5), "WM:ID:5");
  EXPECT_EQ(ParseQrcmIdText(QrcmIdText(12345)), 12345);
  for (const char* bad : {"WM:ID:", "WM:ID:05", "WM:ID:12a", "WM:ID:123456", "ID:5", "WM:REF"}) {
    EXPECT_FALSE(ParseQrcmIdText(bad).has_value()) << bad;
  }
  EXPECT_THROW(QrcmIdText(-1), std::invalid_argument);
  EXPECT_THROW(QrcmIdText(kQrcmMaxId + 1), std::invalid_argument);
}

TEST(QrcmMarkerTest, QrSymbolsAreVersionOneWithFinderPatterns) {
  for (const std::string& text :
       {std::string(kQrcmRefText), std::string(kQrcmDiagText), QrcmIdText(99999)}) {
    const QrModules m = EncodeQr(text);
    ASSERT_EQ(m.size, 21);
    // Finder pattern: 7 x 7 dark ring with a light ring and a 3 x 3 dark core, top-left corner.
    const auto dark = [&](int r, int c) {
      return bool(m.dark[static_cast<std::size_t>(r * 21 + c)]);
    };
    for (int k = 0; k < 7; ++k) {
      EXPECT_TRUE(dark(0, k) && dark(6, k) && dark(k, 0) && dark(k, 6));
      EXPECT_TRUE(dark(0, 20 - k) && dark(20 - k, 0));  // top-right and bottom-left finders
    }
    EXPECT_FALSE(dark(1, 1));
    EXPECT_TRUE(dark(3, 3));
    EXPECT_FALSE(dark(20, 20) && dark(14, 20) && dark(20, 14));  // no finder bottom-right
  }
  EXPECT_NE(EncodeQr(QrcmIdText(5)).dark, EncodeQr(QrcmIdText(6)).dark);
}

TEST(QrcmMarkerTest, FiveTilesAtTheLayoutPositions) {
  QrcmMarkerOptions o;
  o.size_mm = 100.0;
  const PlanarPattern p = MakeQrcmMarker(7, o, 1);
  const double a = kQrcmCornerOffsetFraction * 0.1;
  EXPECT_NEAR(a, 0.03, 1e-12);
  const std::pair<const char*, Eigen::Vector2d> expected[] = {{"ref", {-a, -a}},
                                                              {"x_axis", {a, -a}},
                                                              {"y_axis", {-a, a}},
                                                              {"diag", {a, a}},
                                                              {"code", {0, 0}}};
  for (const auto& [name, position] : expected) {
    const auto f = p.FindFeaturePoint(name);
    ASSERT_TRUE(f.has_value()) << name;
    EXPECT_LT((f->truth - position).norm(), 1e-12);
  }
  // Border dark, the gap between tiles dark, quiet zone light.
  EXPECT_NEAR(*p.Reflectance({-0.047, 0.0}), o.dark_reflectance, 1e-12);
  EXPECT_NEAR(*p.Reflectance({0.0, 0.03}), o.dark_reflectance, 1e-12);
  const double module = 0.028 / 25.0;
  EXPECT_NEAR(*p.Reflectance({-a - 0.014 + 0.5 * module, -a}), o.light_reflectance, 1e-12);
  // Top-left module of the Ref symbol (a finder pattern corner) is dark.
  EXPECT_NEAR(*p.Reflectance({-a - 10.0 * module, -a + 10.0 * module}), o.dark_reflectance, 1e-12);
}

TEST(QrcmMarkerTest, BadOptionsNameTheField) {
  QrcmMarkerOptions o;
  o.size_mm = -1.0;
  o.light_reflectance = 0.01;
  const auto problems = o.Validate();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("size_mm"), std::string::npos);
  EXPECT_NE(problems[1].find("light_reflectance"), std::string::npos);
  EXPECT_THROW(MakeQrcmMarker(1, o, 1), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::pattern
