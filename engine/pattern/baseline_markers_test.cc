// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/baseline_markers.h"

#include <gtest/gtest.h>

namespace waymark::pattern {
namespace {

TEST(BaselineMarkersTest, NamesAndSizesOfTheFamiliesAndDictionaries) {
  EXPECT_EQ(AprilTag36h11Count(), 587);
  EXPECT_EQ(AprilTagFamilySize(AprilTagFamily::kTag36h11), 587);
  EXPECT_EQ(ParseAprilTagFamily("tag36h11"), AprilTagFamily::kTag36h11);
  EXPECT_FALSE(ParseAprilTagFamily("tag25h9").has_value());
  EXPECT_EQ(AprilTagFamilyNames(), std::vector<std::string>{"tag36h11"});
  const std::vector<std::pair<ArucoDictionary, int>> sizes = {{ArucoDictionary::k4x4_50, 50},
                                                              {ArucoDictionary::k5x5_100, 100},
                                                              {ArucoDictionary::k6x6_250, 250}};
  for (const auto& [dictionary, size] : sizes) {
    EXPECT_EQ(ArucoDictionarySize(dictionary), size);
    EXPECT_EQ(ParseArucoDictionary(ArucoDictionaryName(dictionary)), dictionary);
  }
  EXPECT_EQ(ArucoDictionaryName(ArucoDictionary::k6x6_250), "DICT_6X6_250");
  EXPECT_FALSE(ParseArucoDictionary("DICT_6X6_1000").has_value());
  EXPECT_EQ(SupportedArucoDictionaryNames().size(), 3u);
}

TEST(BaselineMarkersTest, BlackBorderCornersAtHalfTheSizeAndCellsFromTheTables) {
  const PlanarPattern tag = MakeAprilTagPattern(0, 60.0, 0.0, 0);
  const auto c0 = tag.FindFeaturePoint("corner_0");
  ASSERT_TRUE(c0.has_value());
  EXPECT_NEAR(c0->nominal.x(), -0.03, 1e-12);
  EXPECT_NEAR(c0->nominal.y(), -0.03, 1e-12);
  // 10 cells of 7.5 mm with the white ring: the body reaches 1.5 cells beyond the border
  // (the ring and one cell of quiet zone).
  EXPECT_NEAR(tag.extent_max().x(), 0.03 + 2 * 0.0075, 1e-12);
  // Just inside the border corner is black, just outside (in the white ring) is white.
  EXPECT_LT(*tag.Reflectance({-0.0299, -0.0299}), 0.1);
  EXPECT_GT(*tag.Reflectance({-0.0301, -0.0301}), 0.8);
  const PlanarPattern aruco = MakeArucoPattern(ArucoDictionary::k4x4_50, 3, 48.0, 0.0, 0);
  const auto c2 = aruco.FindFeaturePoint("corner_2");
  ASSERT_TRUE(c2.has_value());
  EXPECT_NEAR(c2->nominal.x(), 0.024, 1e-12);
  EXPECT_LT(*aruco.Reflectance({0.0239, 0.0239}), 0.1);
  // Different ids are different cells: 4x4 codes of one dictionary differ in several of the 16
  // code cells (8 mm each, centres at +-4 and +-12 mm).
  const PlanarPattern other = MakeArucoPattern(ArucoDictionary::k4x4_50, 4, 48.0, 0.0, 0);
  int differing = 0;
  for (int row = 0; row < 4; ++row) {
    for (int col = 0; col < 4; ++col) {
      const Eigen::Vector2d p(-0.012 + 0.008 * col, 0.012 - 0.008 * row);
      differing += (*aruco.Reflectance(p) < 0.5) != (*other.Reflectance(p) < 0.5);
    }
  }
  EXPECT_GE(differing, 2);
}

TEST(BaselineMarkersTest, IdsOutsideTheTablesAreProgrammingErrors) {
  EXPECT_THROW(MakeAprilTagPattern(587, 60.0, 0.0, 0), std::invalid_argument);
  EXPECT_THROW(MakeAprilTagPattern(-1, 60.0, 0.0, 0), std::invalid_argument);
  EXPECT_THROW(MakeAprilTagPattern(0, 0.0, 0.0, 0), std::invalid_argument);
  EXPECT_THROW(MakeArucoPattern(ArucoDictionary::k4x4_50, 50, 60.0, 0.0, 0), std::invalid_argument);
  EXPECT_THROW(MakeArucoPattern(ArucoDictionary::k6x6_250, 0, -1.0, 0.0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::pattern
