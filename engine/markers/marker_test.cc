// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/marker.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace waymark::markers {
namespace {

TEST(MarkerTypeTest, NamesRoundTripAndAreUnique) {
  std::set<std::string> seen;
  for (const MarkerType type : AllMarkerTypes()) {
    const std::string_view name = MarkerTypeName(type);
    EXPECT_NE(name, "unknown");
    EXPECT_TRUE(seen.insert(std::string(name)).second) << name;
    const auto parsed = ParseMarkerType(name);
    ASSERT_TRUE(parsed.has_value()) << name;
    EXPECT_EQ(*parsed, type);
  }
  EXPECT_EQ(seen.size(), 6u);
}

TEST(MarkerTypeTest, UnknownNameIsRejected) {
  EXPECT_FALSE(ParseMarkerType("FPM").has_value());  // names are lower case
  EXPECT_FALSE(ParseMarkerType("").has_value());
  EXPECT_FALSE(ParseMarkerType("artm").has_value());
}

TEST(MarkerLayoutTest, SquareCornersAreCounterClockwiseFromMinusMinus) {
  const MarkerLayout l = SquareCornerLayout(MarkerType::kAruco, 7, 0.06);
  EXPECT_EQ(l.type, MarkerType::kAruco);
  EXPECT_EQ(l.id, 7);
  EXPECT_DOUBLE_EQ(l.size_m, 0.06);
  ASSERT_EQ(l.points.size(), 4u);
  const double expected[4][2] = {{-0.03, -0.03}, {0.03, -0.03}, {0.03, 0.03}, {-0.03, 0.03}};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(l.points[k].name, "corner_" + std::to_string(k));
    EXPECT_DOUBLE_EQ(l.points[k].position_m.x(), expected[k][0]);
    EXPECT_DOUBLE_EQ(l.points[k].position_m.y(), expected[k][1]);
  }
}

}  // namespace
}  // namespace waymark::markers
