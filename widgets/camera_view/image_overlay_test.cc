// SPDX-License-Identifier: GPL-3.0-or-later
// ClipLineToImage: lines are clipped to the image's pixel area [-0.5, w - 0.5] x [-0.5, h - 0.5].
#include "widgets/camera_view/image_overlay.h"

#include <gtest/gtest.h>

namespace waymark::widgets {
namespace {

TEST(ClipLineToImage, HorizontalLineSpansTheWidth) {
  // v = 10  <=>  0*u + 1*v - 10 = 0
  const auto clipped = ClipLineToImage({0.0, 1.0, -10.0}, 100, 50);
  ASSERT_TRUE(clipped.has_value());
  EXPECT_DOUBLE_EQ(std::min(clipped->x1(), clipped->x2()), -0.5);
  EXPECT_DOUBLE_EQ(std::max(clipped->x1(), clipped->x2()), 99.5);
  EXPECT_DOUBLE_EQ(clipped->y1(), 10.0);
  EXPECT_DOUBLE_EQ(clipped->y2(), 10.0);
}

TEST(ClipLineToImage, DiagonalEndpointsLieOnTheLineAndBorders) {
  const OverlayEpipolarLine line{1.0, -2.0, 5.0};  // u - 2v + 5 = 0
  const auto clipped = ClipLineToImage(line, 64, 48);
  ASSERT_TRUE(clipped.has_value());
  for (const QPointF& p : {clipped->p1(), clipped->p2()}) {
    EXPECT_NEAR(line.a * p.x() + line.b * p.y() + line.c, 0.0, 1e-9);
    const bool on_border = std::abs(p.x() + 0.5) < 1e-9 || std::abs(p.x() - 63.5) < 1e-9 ||
                           std::abs(p.y() + 0.5) < 1e-9 || std::abs(p.y() - 47.5) < 1e-9;
    EXPECT_TRUE(on_border) << p.x() << ", " << p.y();
  }
  EXPECT_GT(clipped->length(), 10.0);
}

TEST(ClipLineToImage, LineOutsideTheImageIsRejected) {
  EXPECT_FALSE(ClipLineToImage({0.0, 1.0, 100.0}, 100, 50).has_value());   // v = -100
  EXPECT_FALSE(ClipLineToImage({1.0, 0.0, -200.0}, 100, 50).has_value());  // u = 200
}

TEST(ClipLineToImage, DegenerateCoefficientsAreRejected) {
  EXPECT_FALSE(ClipLineToImage({0.0, 0.0, 1.0}, 100, 50).has_value());
  EXPECT_FALSE(ClipLineToImage({0.0, 1.0, -10.0}, 0, 50).has_value());
}

TEST(ClipLineToImage, LineThroughACornerKeepsTheLongestChord) {
  // Through (-0.5, -0.5) and (99.5, 49.5): v = u/2 - 0.25  <=>  0.5u - v - 0.25 = 0
  const auto clipped = ClipLineToImage({0.5, -1.0, -0.25}, 100, 50);
  ASSERT_TRUE(clipped.has_value());
  EXPECT_NEAR(clipped->length(), std::hypot(100.0, 50.0), 1e-9);
}

}  // namespace
}  // namespace waymark::widgets
