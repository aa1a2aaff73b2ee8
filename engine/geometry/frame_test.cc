// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/frame.h"

#include <gtest/gtest.h>

namespace waymark {
namespace {

TEST(Frame, NamesAndEquality) {
  EXPECT_EQ(ToString(Frame::Base()), "base");
  EXPECT_EQ(ToString(Frame::Marker(7)), "marker_7");
  EXPECT_EQ(ToString(Frame::Unspecified()), "unspecified");
  EXPECT_NE(Frame::Marker(1), Frame::Marker(2));
  EXPECT_EQ(Frame::Camera(), Frame::Camera());
  EXPECT_FALSE(Frame::Unspecified().IsSpecified());
  EXPECT_TRUE(Frame::Object().IsSpecified());
}

}  // namespace
}  // namespace waymark
