// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/text.h"

#include <gtest/gtest.h>

namespace waymark {
namespace {

TEST(TextTest, FixedRoundsToTheDigitsAsked) {
  EXPECT_EQ(Fixed(0.0714, 3), "0.071");
  EXPECT_EQ(Fixed(-2.5, 0), "-2");  // printf rounds half to even
  EXPECT_EQ(Fixed(12.0, 2), "12.00");
}

TEST(TextTest, JoinPutsTheSeparatorBetweenParts) {
  EXPECT_EQ(Join({}), "");
  EXPECT_EQ(Join({"a"}), "a");
  EXPECT_EQ(Join({"a", "b", "c"}), "a, b, c");
  EXPECT_EQ(Join({"x", "y"}, "; "), "x; y");
}

}  // namespace
}  // namespace waymark
