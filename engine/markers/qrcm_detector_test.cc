// SPDX-License-Identifier: GPL-3.0-or-later
// QRCM detector on small drawn images (marker_test_drawing.h) and the Eq. 70–72 shape measures.
#include "engine/markers/qrcm_detector.h"

#include <gtest/gtest.h>

#include <iostream>

#include "engine/core/units.h"
#include "engine/markers/marker_test_drawing.h"
#include "engine/pattern/qrcm_marker.h"

namespace waymark::markers {
namespace {

CameraModel Camera() {
  return CameraModel(480, 400, {1000.0, 1000.0, 240.0, 200.0, 0.0}, {-0.05, 0.0, 0.0, 0.0, 0.0});
}

Pose Looking(double tilt_deg, double spin_deg) {
  Vector6d p;
  p << 3.0, -2.0, 380.0, 180.0 + tilt_deg, 0.0, spin_deg;
  return Pose::FromXyzMmEulerDeg(p);
}

pattern::PlanarPattern Marker(int id) {
  pattern::QrcmMarkerOptions o;
  o.size_mm = 90.0;
  return pattern::MakeQrcmMarker(id, o, 1);
}

QrcmDetectorOptions Options() {
  QrcmDetectorOptions o;
  o.marker_size_mm = 90.0;
  return o;
}

TEST(RectangularityTest, OneForRectanglesLessForOtherShapes) {
  EXPECT_NEAR(Rectangularity({{0, 0}, {40, 0}, {40, 10}, {0, 10}}), 1.0, 1e-9);
  // Rotated square.
  EXPECT_NEAR(Rectangularity({{0, -20}, {20, 0}, {0, 20}, {-20, 0}}), 1.0, 1e-9);
  const double trapezoid = Rectangularity({{0, 0}, {40, 0}, {30, 30}, {10, 30}});
  EXPECT_LT(trapezoid, 0.95);
  EXPECT_GT(trapezoid, 0.7);
  const double ell = Rectangularity({{0, 0}, {30, 0}, {30, 10}, {10, 10}, {10, 30}, {0, 30}});
  EXPECT_LT(ell, trapezoid);
}

TEST(QrcmDetectorTest, DecodesTheFiveCodesAndLocatesTheirCentres) {
  const CameraModel camera = Camera();
  const QrcmDetector detector(Options());
  const MarkerLayout layout = detector.Layout(42);
  for (const double spin : {0.0, 35.0}) {
    const Pose truth = Looking(15.0, spin);
    const ImageDetections d = detector.Detect(Draw(Marker(42), camera, truth, 1.0, 2), camera);
    ASSERT_EQ(d.markers.size(), 1u) << (d.rejected.empty() ? "" : d.rejected[0].reason);
    EXPECT_EQ(d.markers[0].id, 42);
    int located = 0;
    for (std::size_t k = 0; k < 5; ++k) {
      if (!d.markers[0].points_px[k]) continue;
      ++located;
      const Eigen::Vector2d& xy = layout.points[k].position_m;
      const Eigen::Vector2d expected =
          *camera.Project(truth * Eigen::Vector3d(xy.x(), xy.y(), 0.0));
      // Tile centres from four fitted lines (~25 px sides) on drawn images without blur: the
      // line offsets carry the threshold contour's quantisation (< 0.5 px), which cancels
      // between opposite sides; 0.3 px.
      std::cout << layout.points[k].name << " error "
                << (*d.markers[0].points_px[k] - expected).norm() << " px\n";
      EXPECT_LT((*d.markers[0].points_px[k] - expected).norm(), 0.3) << layout.points[k].name;
    }
    EXPECT_GE(located, 4) << "spin " << spin;
    ASSERT_TRUE(d.markers[0].points_px[4].has_value());  // CodeX always, or no detection
  }
}

TEST(QrcmDetectorTest, UnexpectedIdIsRejectedAndNamed) {
  const CameraModel camera = Camera();
  QrcmDetectorOptions o = Options();
  o.ids = {1, 2};
  const ImageDetections d =
      QrcmDetector(o).Detect(Draw(Marker(42), camera, Looking(0.0, 10.0), 1.0, 3), camera);
  EXPECT_TRUE(d.markers.empty());
  ASSERT_FALSE(d.rejected.empty());
  bool named = false;
  for (const auto& r : d.rejected) named = named || r.reason == "id 42 not among the expected ids";
  EXPECT_TRUE(named);
}

TEST(QrcmDetectorTest, HiddenCodeXIsRejectedNotGuessed) {
  const CameraModel camera = Camera();
  pattern::PlanarPattern covered = Marker(42);
  covered.Add(pattern::Rectangle({-0.008, -0.008}, {0.008, 0.008}, 0.85));  // label over CodeX
  covered.Prepare();
  const ImageDetections d =
      QrcmDetector(Options()).Detect(Draw(covered, camera, Looking(0.0, 10.0), 1.0, 4), camera);
  EXPECT_TRUE(d.markers.empty());
  bool named = false;
  for (const auto& r : d.rejected)
    named = named || r.reason.find("CodeX unreadable") != std::string::npos;
  EXPECT_TRUE(named);
}

TEST(QrcmDetectorTest, BadOptionsNameTheField) {
  QrcmDetectorOptions o;
  o.min_convexity = 0.0;
  o.ids = {-3};
  const auto problems = o.Validate();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("ids: must be in [0, 99999], got -3"), std::string::npos);
  EXPECT_NE(problems[1].find("min_convexity"), std::string::npos);
  EXPECT_THROW(QrcmDetector{o}, std::invalid_argument);
  EXPECT_THROW(QrcmDetector().Detect(Image8(8, 8), Camera()), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::markers
