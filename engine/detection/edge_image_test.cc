// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/detection/edge_image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "engine/core/errors.h"

namespace waymark::detection {
namespace {

// A straight step edge rendered with exact-ish area sampling (32 x 32 samples per pixel): the
// half-plane n . (p - c) > 0 is bright. Returns the image; the true line is n . (p - c) = 0.
Image8 RenderStepEdge(int w, int h, const Eigen::Vector2d& n, const Eigen::Vector2d& c, double dark,
                      double bright, double noise_sigma = 0.0, std::uint32_t seed = 1) {
  Image8 image(w, h);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  constexpr int kSub = 32;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      int inside = 0;
      for (int j = 0; j < kSub; ++j) {
        for (int i = 0; i < kSub; ++i) {
          const Eigen::Vector2d p(x - 0.5 + (i + 0.5) / kSub, y - 0.5 + (j + 0.5) / kSub);
          if (n.dot(p - c) > 0.0) ++inside;
        }
      }
      const double coverage = static_cast<double>(inside) / (kSub * kSub);
      double v = dark + (bright - dark) * coverage + noise_sigma * noise(rng);
      image.at(x, y) = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  return image;
}

TEST(EdgeOptions, BadOptionsAreRefusedWithEveryProblem) {
  EdgeOptions bad;
  bad.min_amplitude = 0.0;
  bad.smoothing_sigma_px = -1.0;
  const auto problems = bad.Validate();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("min_amplitude"), std::string::npos);
  EXPECT_NE(problems[1].find("smoothing_sigma_px"), std::string::npos);
  EXPECT_TRUE(EdgeOptions{}.Validate().empty());
  EXPECT_THROW(EdgeImage(Image8(8, 8), bad), BadInput);
  Image8 broken(8, 8);
  broken.pixels.pop_back();
  EXPECT_THROW(EdgeImage{broken}, std::invalid_argument);
}

TEST(EdgeImage, SubpixelPositionOfAStraightEdgeIsUnbiased) {
  // Over angles 0..45° and subpixel offsets, the signed distance of every edge point from the
  // true line. Noiseless 8-bit: the quantisation alone moves an edge by < 0.01 px at 100 DN
  // contrast, so the bias must stay well below 0.05 px.
  double worst_bias = 0.0;
  double worst_abs = 0.0;
  for (double angle_deg : {0.0, 7.0, 22.5, 37.0, 45.0, 60.0, 90.0}) {
    const double a = angle_deg * M_PI / 180.0;
    const Eigen::Vector2d n(std::cos(a), std::sin(a));
    for (double offset : {0.0, 0.13, 0.25, 0.37, 0.5, 0.71, 0.9}) {
      const Eigen::Vector2d c(20.0 + offset, 20.0 + 0.3 * offset);
      const Image8 image = RenderStepEdge(40, 40, n, c, 60.0, 180.0);
      const EdgeImage edges(image);
      double sum = 0.0;
      int count = 0;
      for (const EdgePoint& p : edges.points()) {
        if ((p.pixel - c).norm() > 12.0) continue;  // away from the image border
        const double d = n.dot(p.pixel - c);
        sum += d;
        worst_abs = std::max(worst_abs, std::abs(d));
        ++count;
        EXPECT_GT(p.direction.dot(n), 0.99);  // dark -> bright
      }
      ASSERT_GT(count, 15) << angle_deg << " " << offset;
      const double bias = sum / count;
      worst_bias = std::max(worst_bias, std::abs(bias));
    }
  }
  std::printf("[ measured ] straight edge: worst mean bias %.4f px, worst point %.4f px\n",
              worst_bias, worst_abs);
  EXPECT_LT(worst_bias, 0.05);
  EXPECT_LT(worst_abs, 0.08);
}

TEST(EdgeImage, NoisyEdgeScatterMatchesTheNoise) {
  // 2 DN noise on a 60 DN step: a per-point position noise of about
  // sigma_noise / gradient * (smoothing gain) ~ 0.05 px; the mean over ~30 points must stay
  // within 4 standard errors of zero plus the noiseless bias bound.
  const Eigen::Vector2d n(std::cos(0.3), std::sin(0.3));
  const Eigen::Vector2d c(20.2, 19.7);
  const Image8 image = RenderStepEdge(40, 40, n, c, 80.0, 140.0, 2.0, 11);
  const EdgeImage edges(image);
  std::vector<double> d;
  for (const EdgePoint& p : edges.points()) {
    if ((p.pixel - c).norm() > 12.0 || std::abs(n.dot(p.pixel - c)) > 2.0) continue;
    d.push_back(n.dot(p.pixel - c));
  }
  ASSERT_GT(d.size(), 15u);
  double mean = 0.0, var = 0.0;
  for (double v : d) mean += v;
  mean /= d.size();
  for (double v : d) var += (v - mean) * (v - mean);
  const double sigma = std::sqrt(var / (d.size() - 1));
  std::printf("[ measured ] noisy edge: %zu points, mean %.4f px, sigma %.4f px\n", d.size(), mean,
              sigma);
  EXPECT_LT(sigma, 0.15);
  EXPECT_LT(std::abs(mean), 0.02 + 4.0 * sigma / std::sqrt(static_cast<double>(d.size())));
}

TEST(EdgeImage, SearchAlongFindsTheNearestEdgeWithinRangeAndAngle) {
  const Eigen::Vector2d n(1.0, 0.0);
  const Image8 image = RenderStepEdge(40, 40, n, Eigen::Vector2d(20.3, 0.0), 50.0, 150.0);
  const EdgeImage edges(image);
  const auto found = edges.SearchAlong({17.0, 20.0}, n, 6.0, 0.5);
  ASSERT_TRUE(found.has_value());
  EXPECT_NEAR(found->pixel.x(), 20.3, 0.05);
  EXPECT_NEAR(found->pixel.y(), 20.0, 1.0);
  // Polarity-free: the opposite normal finds it too.
  EXPECT_TRUE(edges.SearchAlong({17.0, 20.0}, -n, 6.0, 0.5).has_value());
  // Out of range.
  EXPECT_FALSE(edges.SearchAlong({17.0, 20.0}, n, 2.0, 0.5).has_value());
  // A search line along the edge: the gradient is 90° off the normal.
  EXPECT_FALSE(edges.SearchAlong({20.3, 20.0}, Eigen::Vector2d(0.0, 1.0), 6.0, 0.5).has_value());
  // Tilted normal within the angle tolerance still finds it.
  EXPECT_TRUE(edges.SearchAlong({18.0, 20.0}, Eigen::Vector2d(1.0, 0.3).normalized(), 6.0, 0.5)
                  .has_value());
}

TEST(EdgeImage, UniformImageHasNoEdges) {
  const EdgeImage edges(Image8(64, 48, 120));
  EXPECT_TRUE(edges.points().empty());
  EXPECT_FALSE(edges.SearchAlong({30.0, 20.0}, {1.0, 0.0}, 10.0, 1.0).has_value());
  EXPECT_EQ(edges.Gradient(-1, 3), Eigen::Vector2d::Zero());
}

}  // namespace
}  // namespace waymark::detection
