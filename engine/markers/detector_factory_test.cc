// SPDX-License-Identifier: GPL-3.0-or-later
// Every marker type gets a detector from the factory, and that detector finds a marker of its
// type; ids not asked for are reported as rejected; bad requests name every problem.
#include "engine/markers/detector_factory.h"

#include <gtest/gtest.h>

#include <map>
#include <utility>

#include "engine/core/units.h"
#include "engine/markers/apriltag_detector.h"
#include "engine/markers/fpm_detector.h"
#include "engine/markers/marker_sheet.h"
#include "engine/markers/marker_test_drawing.h"

namespace waymark::markers {
namespace {

constexpr double kSizeMm = 60.0;

// 400 x 320 with a long lens: the 60 mm marker spans ~200 px at 0.3 m, as on the thesis's
// sensor (fx 2500 px) from 0.75 m.
CameraModel Camera() {
  return CameraModel(400, 320, {1000.0, 1000.0, 200.0, 160.0, 0.0}, {-0.05, 0.01, 0.0, 0.0, 0.0});
}

Pose Looking(double tilt_deg, double spin_deg, double z_m) {
  Vector6d p;
  p << 4.0, -3.0, MmFromM(z_m), 180.0 + tilt_deg, 0.0, spin_deg;
  return Pose::FromXyzMmEulerDeg(p);
}

// Marker `id` of `type`, tilted by 12° and spun by 25°, 1 DN noise; drawn once per type and id.
const Image8& DrawMarker(MarkerType type, int id) {
  static std::map<std::pair<MarkerType, int>, Image8> drawn;
  const auto key = std::make_pair(type, id);
  if (const auto it = drawn.find(key); it != drawn.end()) return it->second;
  const MarkerPatternResult pattern = MarkerPattern(type, id, kSizeMm);
  EXPECT_TRUE(pattern.pattern) << pattern.failure;
  Image8 image;
  if (pattern.pattern) image = Draw(*pattern.pattern, Camera(), Looking(12.0, 25.0, 0.3), 1.0, 7);
  return drawn.emplace(key, std::move(image)).first->second;
}

TEST(DetectorFactory, EveryMarkerTypeGetsADetectorThatFindsItsMarker) {
  constexpr int kId = 5;  // valid for every type (FPM's first marker id)
  for (const MarkerType type : AllMarkerTypes()) {
    SCOPED_TRACE(std::string(MarkerTypeName(type)));
    DetectorRequest request;
    request.type = type;
    request.size_mm = kSizeMm;
    request.image_width_px = Camera().width();
    const DetectorResult made = MakeDetector(request);
    ASSERT_TRUE(made.detector) << made.failure;
    EXPECT_TRUE(made.failure.empty());
    EXPECT_EQ(made.detector->type(), type);
    if (type == MarkerType::kFpm) {  // no ids: the type's own class (DetectWithSubmarkers)
      EXPECT_NE(dynamic_cast<const FpmDetector*>(made.detector.get()), nullptr);
    }
    const MarkerLayout layout = made.detector->Layout(kId);
    EXPECT_NEAR(layout.size_m, MFromMm(kSizeMm), 1e-12);
    ASSERT_FALSE(layout.points.empty());

    const ImageDetections found = made.detector->Detect(DrawMarker(type, kId), Camera());
    ASSERT_EQ(found.markers.size(), 1u);
    EXPECT_EQ(found.markers[0].type, type);
    EXPECT_EQ(found.markers[0].id, kId);
    ASSERT_EQ(found.markers[0].points_px.size(), layout.points.size());
    for (const auto& p : found.markers[0].points_px) EXPECT_TRUE(p.has_value());
  }
}

TEST(DetectorFactory, MarkersOfIdsNotAskedForAreRejectedWithTheReason) {
  for (const MarkerType type : {MarkerType::kFpm, MarkerType::kAprilTag, MarkerType::kAruco}) {
    SCOPED_TRACE(std::string(MarkerTypeName(type)));
    DetectorRequest request;
    request.type = type;
    request.ids = {6, 7};
    request.image_width_px = Camera().width();
    const DetectorResult made = MakeDetector(request);
    ASSERT_TRUE(made.detector) << made.failure;
    const ImageDetections found = made.detector->Detect(DrawMarker(type, 5), Camera());
    EXPECT_TRUE(found.markers.empty());
    int named = 0;
    for (const auto& r : found.rejected) {
      if (r.reason == "id 5 is not among the requested ids") {
        ++named;
        // Rejected where the marker is: near the image centre (the marker is 4 mm off axis).
        EXPECT_LT((r.position_px - Eigen::Vector2d(200.0, 160.0)).norm(), 40.0);
      }
    }
    EXPECT_EQ(named, 1);
  }
}

TEST(DetectorFactoryBadInput, EveryProblemOfTheRequestIsNamed) {
  DetectorRequest request;
  request.type = MarkerType::kFpm;
  request.size_mm = 0.0;
  request.image_width_px = -1;
  request.ids = {3, 5};  // 1..4 are FPM's corner sub-markers, not marker ids
  const auto problems = request.Validate();
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_EQ(problems[0], "size_mm: must be > 0, got 0");
  EXPECT_EQ(problems[1], "image_width_px: must be > 0, got -1");
  EXPECT_NE(problems[2].find("ids: must be in [5, "), std::string::npos) << problems[2];
  EXPECT_NE(problems[2].find("] for fpm, got 3"), std::string::npos) << problems[2];
  const DetectorResult made = MakeDetector(request);
  EXPECT_FALSE(made.detector);
  EXPECT_EQ(made.failure, problems[0] + "; " + problems[1] + "; " + problems[2]);

  DetectorRequest apriltag;
  apriltag.type = MarkerType::kAprilTag;
  apriltag.ids = {AprilTag36h11Count()};  // one past the last tag36h11 id
  EXPECT_FALSE(MakeDetector(apriltag).detector);
}

}  // namespace
}  // namespace waymark::markers
