// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include "engine/detection/stereo_detection.h"

namespace waymark::detection {
namespace {

TEST(StereoMethod, NamesRoundTripAndUnknownNamesAreRefused) {
  for (StereoMethod method :
       {StereoMethod::kSbm, StereoMethod::kSot, StereoMethod::kEct, StereoMethod::kJoint}) {
    const auto parsed = StereoMethodFromString(ToString(method));
    ASSERT_TRUE(parsed.has_value()) << ToString(method);
    EXPECT_EQ(*parsed, method);
  }
  EXPECT_EQ(std::string(ToString(StereoMethod::kEct)), "sbm-ect");
  EXPECT_FALSE(StereoMethodFromString("ect").has_value());
  EXPECT_FALSE(StereoMethodFromString("").has_value());
}

}  // namespace
}  // namespace waymark::detection
