// SPDX-License-Identifier: GPL-3.0-or-later
// ARTM detector on small images drawn here by point sampling the vector pattern (4 x 4 samples
// per pixel, no blur, optional Gaussian noise); the simulator-rendered tests are in
// tests/integration/artm_sim_test.cc.
#include "engine/markers/artm_detector.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/units.h"
#include "engine/markers/marker_test_drawing.h"
#include "engine/pattern/artm_marker.h"

namespace waymark::markers {
namespace {

CameraModel SmallCamera() {
  return CameraModel(320, 256, {400.0, 400.0, 160.0, 128.0, 0.0}, {-0.08, 0.02, 0.0, 0.0, 0.0});
}

Pose Looking(double tilt_deg, double spin_deg, double z_m) {
  Vector6d p;
  p << 4.0, -3.0, MmFromM(z_m), 180.0 + tilt_deg, 0.0, spin_deg;
  return Pose::FromXyzMmEulerDeg(p);
}

TEST(ArtmDetectorTest, FindsIdCornersAndOrientationOnADrawnMarker) {
  const CameraModel camera = SmallCamera();
  ArtmDetectorOptions o;
  o.ids = {3, 4, 11};
  const ArtmDetector detector(o);
  const pattern::PlanarPattern marker = pattern::MakeArtmMarker(11, {}, 1);
  for (const double spin : {0.0, 80.0, 200.0}) {
    const Pose truth = Looking(20.0, spin, 0.35);
    const ImageDetections d = detector.Detect(Draw(marker, camera, truth, 1.5, 3), camera);
    ASSERT_EQ(d.markers.size(), 1u) << "spin " << spin;
    EXPECT_EQ(d.markers[0].id, 11);
    const MarkerLayout layout = detector.Layout(11);
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector2d& xy = layout.points[k].position_m;
      const Eigen::Vector2d expected =
          *camera.Project(truth * Eigen::Vector3d(xy.x(), xy.y(), 0.0));
      // No blur here: an Eq. 65 corner on 16-sample pixels is within a few hundredths of a pixel
      // up to the 1/16 coverage quantisation; 0.3 px leaves room for 1.5 DN noise.
      EXPECT_LT((*d.markers[0].points_px[k] - expected).norm(), 0.3)
          << "spin " << spin << " corner " << k;
    }
  }
}

TEST(ArtmDetectorTest, MarkerOfAnotherIdIsRejectedWithTheScore) {
  const CameraModel camera = SmallCamera();
  ArtmDetectorOptions o;
  o.ids = {3, 4};
  const ArtmDetector detector(o);
  const ImageDetections d = detector.Detect(
      Draw(pattern::MakeArtmMarker(12, {}, 1), camera, Looking(10.0, 30.0, 0.35), 1.0, 4), camera);
  EXPECT_TRUE(d.markers.empty());
  // The light sheet on the darker background is a candidate of its own; find the marker's.
  int named = 0;
  for (const auto& r : d.rejected) {
    if (r.reason.find("best template score") != std::string::npos &&
        r.reason.find("not trained") != std::string::npos)
      ++named;
  }
  EXPECT_EQ(named, 1);
}

TEST(ArtmDetectorTest, DarkSquareWithoutCodeIsRejectedForContrast) {
  const CameraModel camera = SmallCamera();
  pattern::PlanarPattern blank("blank", {-0.04, -0.04}, {0.04, 0.04}, 0.85);
  blank.Add(pattern::Rectangle({-0.03, -0.03}, {0.03, 0.03}, 0.05));
  blank.Prepare();
  const ImageDetections d =
      ArtmDetector().Detect(Draw(blank, camera, Looking(0.0, 0.0, 0.35), 1.0, 5), camera);
  EXPECT_TRUE(d.markers.empty());
  int named = 0;
  for (const auto& r : d.rejected)
    named += r.reason.find("inner pattern has no contrast") != std::string::npos;
  EXPECT_EQ(named, 1);
}

TEST(ArtmDetectorTest, SubpixelCornerOfAnExactCorner) {
  // A dark quadrant with its corner at (20.3, 17.6), drawn with exact area coverage.
  Image8 image(40, 40);
  const Eigen::Vector2d corner(20.3, 17.6);
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 40; ++x) {
      const double cx = std::clamp(corner.x() - (x - 0.5), 0.0, 1.0);
      const double cy = std::clamp(corner.y() - (y - 0.5), 0.0, 1.0);
      image.at(x, y) = static_cast<std::uint8_t>(std::lround(220.0 - 200.0 * cx * cy));
    }
  }
  const auto q = RefineCornerSubpixel(image, {21.4, 16.5}, 5);
  ASSERT_TRUE(q.has_value());
  EXPECT_LT((*q - corner).norm(), 0.05);
  // Only one edge in the window: not a corner.
  EXPECT_FALSE(RefineCornerSubpixel(image, {30.0, 5.0}, 4).has_value());
  // Window off the image.
  EXPECT_FALSE(RefineCornerSubpixel(image, {2.0, 20.0}, 5).has_value());
}

TEST(ArtmDetectorTest, BadOptionsAndInputsNameTheProblem) {
  ArtmDetectorOptions o;
  o.type = MarkerType::kFpm;
  o.ids = {1000};
  o.threshold_window_px = 4;
  o.min_template_score = 1.5;
  const auto problems = o.Validate();
  ASSERT_EQ(problems.size(), 4u);
  EXPECT_NE(problems[0].find("type"), std::string::npos);
  EXPECT_NE(problems[1].find("ids: must be in [0, 999], got 1000"), std::string::npos);
  EXPECT_NE(problems[2].find("threshold_window_px"), std::string::npos);
  EXPECT_NE(problems[3].find("min_template_score"), std::string::npos);
  EXPECT_THROW(ArtmDetector{o}, std::invalid_argument);
  EXPECT_THROW(ArtmDetector().Detect(Image8(10, 10), SmallCamera()), std::invalid_argument);
  EXPECT_FALSE(ArtmDetectorOptions::ForType(MarkerType::kArtmMono).refine_corners);
  EXPECT_TRUE(ArtmDetectorOptions::ForType(MarkerType::kArtmBinocular).refine_corners);
  const MarkerLayout l = ArtmDetector().Layout(4);
  ASSERT_EQ(l.points.size(), 4u);
  EXPECT_EQ(l.points[2].name, "corner_2");
  EXPECT_NEAR(l.points[2].position_m.x(), 0.03, 1e-15);
}

}  // namespace
}  // namespace waymark::markers
