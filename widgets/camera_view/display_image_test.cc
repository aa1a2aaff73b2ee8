// SPDX-License-Identifier: GPL-3.0-or-later
// Display scaling: the reduction factor fits the view, the box filter averages blocks exactly,
// and a wrapped QImage shares (and keeps alive) the camera image's pixels.
#include "widgets/camera_view/display_image.h"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>

namespace waymark::widgets {
namespace {

TEST(DisplayReductionFactor, FitsTheMaximumSize) {
  EXPECT_EQ(DisplayReductionFactor(2560, 2048, QSize(640, 512)), 4);
  EXPECT_EQ(DisplayReductionFactor(2560, 2048, QSize(641, 2000)), 4);
  EXPECT_EQ(DisplayReductionFactor(2560, 2048, QSize(639, 2000)), 5);
  EXPECT_EQ(DisplayReductionFactor(2560, 2048, QSize(4000, 4000)), 1);
  EXPECT_EQ(DisplayReductionFactor(2560, 2048, QSize()), 1);
}

TEST(DownscaleForDisplay, AveragesEachBlock) {
  std::mt19937 rng(8);
  std::uniform_int_distribution<int> value(0, 255);
  Image8 image(96, 64);
  for (auto& p : image.pixels) p = static_cast<std::uint8_t>(value(rng));
  const QImage out = DownscaleForDisplay(image, QSize(32, 32));  // k = 3 -> 32 x 21
  ASSERT_EQ(out.format(), QImage::Format_Grayscale8);
  ASSERT_EQ(out.width(), 32);
  ASSERT_EQ(out.height(), 21);
  for (int oy = 0; oy < out.height(); ++oy) {
    for (int ox = 0; ox < out.width(); ++ox) {
      int sum = 0;
      for (int dy = 0; dy < 3; ++dy) {
        for (int dx = 0; dx < 3; ++dx) sum += image.at(ox * 3 + dx, oy * 3 + dy);
      }
      const int expected = (sum + 4) / 9;  // rounded mean
      ASSERT_EQ(out.constScanLine(oy)[ox], expected) << ox << ", " << oy;
    }
  }
}

TEST(DownscaleForDisplay, RejectsInconsistentImages) {
  Image8 image(10, 10);
  image.pixels.resize(50);
  EXPECT_THROW(DownscaleForDisplay(image, QSize(5, 5)), std::invalid_argument);
  EXPECT_THROW(DownscaleForDisplay(Image8(), QSize(5, 5)), std::invalid_argument);
}

TEST(PrepareForDisplay, FitsTheTargetExactlyAndKeepsBrightness) {
  Image8 image(2560, 2048, 0);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x)
      image.at(x, y) = static_cast<std::uint8_t>(x * 255 / 2559);
  }
  QSize covered;
  const QImage out = PrepareForDisplay(image, QSize(700, 500), &covered);
  EXPECT_EQ(out.format(), QImage::Format_RGB32);
  // k = 5 -> 512 x 409 blocks covering 2560 x 2045 raw pixels, then scaled to fit 700 x 500.
  EXPECT_EQ(covered, QSize(2560, 2045));
  EXPECT_EQ(out.height(), 500);
  EXPECT_NEAR(out.width(), 500.0 * 2560 / 2045, 1.0);
  // The ramp survives: left edge dark, middle mid-grey, right edge bright.
  EXPECT_LT(qGray(out.pixel(2, 250)), 10);
  EXPECT_NEAR(qGray(out.pixel(out.width() / 2, 250)), 128, 4);
  EXPECT_GT(qGray(out.pixel(out.width() - 3, 250)), 245);
}

TEST(WrapImage, SharesPixelsAndKeepsThemAlive) {
  auto image = std::make_shared<Image8>(20, 10, 7);
  image->at(3, 4) = 200;
  const std::uint8_t* pixels = image->pixels.data();
  QImage wrapped = WrapImage(image);
  std::weak_ptr<Image8> weak = image;
  image.reset();
  ASSERT_FALSE(weak.expired());  // the QImage holds it
  EXPECT_EQ(wrapped.constBits(), pixels);
  EXPECT_EQ(qGray(wrapped.pixel(3, 4)), 200);
  EXPECT_EQ(qGray(wrapped.pixel(0, 0)), 7);
  wrapped = QImage();
  EXPECT_TRUE(weak.expired());
}

}  // namespace
}  // namespace waymark::widgets
