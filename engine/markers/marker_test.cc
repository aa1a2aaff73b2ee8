// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/marker.h"

#include <set>
#include <string>

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace waymark::markers
