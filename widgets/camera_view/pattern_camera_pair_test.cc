// SPDX-License-Identifier: GPL-3.0-or-later
// PatternCameraPair (the stand-in until SimulatedCameraPair): deterministic, moving, the right
// image is the left one shifted by the disparity, exposure scales brightness, bad options are
// named.
#include "widgets/camera_view/pattern_camera_pair.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "engine/core/errors.h"

namespace waymark::widgets {
namespace {

PatternCameraPairOptions Small() {
  PatternCameraPairOptions options;
  options.width = 320;
  options.height = 256;
  options.disparity_px = 24;
  return options;
}

std::uint64_t DecodeCounter(const Image8& image) {
  std::uint64_t value = 0;
  const int b = PatternCameraPair::kCounterBlockPx;
  for (int bit = 0; bit < PatternCameraPair::kCounterBits; ++bit) {
    if (image.at(bit * b + b / 2, b / 2) > 128) value |= (1ULL << bit);
  }
  return value;
}

TEST(PatternCameraPair, GrabRequiresOpen) {
  PatternCameraPair pair(Small());
  EXPECT_EQ(pair.Status().state, CameraPairState::kClosed);
  EXPECT_THROW(pair.Grab(), EnvironmentError);
  pair.Open();
  EXPECT_EQ(pair.Status().state, CameraPairState::kOpen);
  EXPECT_NE(pair.Status().description.find("stand-in"), std::string::npos);
}

TEST(PatternCameraPair, FramesMoveAndCarryTheirCounter) {
  PatternCameraPair pair(Small());
  pair.Open();
  const FramePair first = pair.Grab();
  const FramePair second = pair.Grab();
  ASSERT_EQ(first.left.width, 320);
  ASSERT_EQ(first.left.height, 256);
  EXPECT_EQ(second.pair_id, first.pair_id + 1);
  EXPECT_EQ(DecodeCounter(first.left), first.pair_id);
  EXPECT_EQ(DecodeCounter(second.right), second.pair_id);
  EXPECT_NE(first.left.pixels, second.left.pixels);
}

TEST(PatternCameraPair, IsDeterministicPerPairId) {
  PatternCameraPair a(Small());
  PatternCameraPair b(Small());
  a.Open();
  b.Open();
  EXPECT_EQ(a.Grab().left.pixels, b.Grab().left.pixels);
}

TEST(PatternCameraPair, RightImageIsTheLeftShiftedByTheDisparity) {
  PatternCameraPair pair(Small());
  pair.Open();
  const FramePair frames = pair.Grab();
  // Below the counter blocks and away from the disk, right(x) = left(x + disparity).
  int compared = 0;
  int equal = 0;
  for (int y = 20; y < 256; y += 7) {
    for (int x = 0; x + 24 < 320; x += 5) {
      ++compared;
      if (frames.right.at(x, y) == frames.left.at(x + 24, y)) ++equal;
    }
  }
  EXPECT_GT(equal, compared * 9 / 10);  // the disk covers well under 10 % of the samples
}

TEST(PatternCameraPair, ExposureScalesBrightness) {
  PatternCameraPair pair(Small());
  pair.Open();
  const FramePair nominal = pair.Grab();
  pair.SetExposureUs(5000.0);
  const FramePair half = pair.Grab();
  double sum_nominal = 0.0;
  double sum_half = 0.0;
  for (int y = 20; y < 256; ++y) {
    for (int x = 0; x < 320; ++x) {
      sum_nominal += nominal.left.at(x, y);
      sum_half += half.left.at(x, y);
    }
  }
  EXPECT_NEAR(sum_half / sum_nominal, 0.5, 0.03);
  EXPECT_THROW(pair.SetExposureUs(0.0), std::invalid_argument);
}

TEST(PatternCameraPairOptions, ValidateNamesEveryBadField) {
  PatternCameraPairOptions options;
  options.width = 10;
  options.height = 0;
  options.max_rate_hz = -1.0;
  options.motion_px_per_frame = -2;
  const std::vector<std::string> problems = options.Validate();
  ASSERT_EQ(problems.size(), 5U);  // width, height, max_rate_hz, disparity_px, motion
  const std::string all = problems[0] + problems[1] + problems[2] + problems[3] + problems[4];
  for (const char* field : {"width", "height", "max_rate_hz", "disparity_px", "motion_px"}) {
    EXPECT_NE(all.find(field), std::string::npos) << field;
  }
  EXPECT_THROW(PatternCameraPair{options}, std::invalid_argument);
  EXPECT_TRUE(PatternCameraPairOptions{}.Validate().empty());
}

}  // namespace
}  // namespace waymark::widgets
