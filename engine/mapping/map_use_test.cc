// SPDX-License-Identifier: GPL-3.0-or-later
// Using a map on synthetic sightings: accuracy over 70 static detections, a marker moved by
// 1 mm (or turned) after the map was built is dropped every time and the rest stays accurate,
// too few markers is a status, the map check, and bad options.
#include "engine/mapping/map_use.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "engine/core/errors.h"
#include "engine/mapping/map_build.h"
#include "engine/mapping/mapping_test_util.h"

namespace waymark::mapping {
namespace {

using testing::Fpm;
using testing::ObjectNoise;
using testing::SyntheticScene;
using testing::Xyz;

class MapUse : public ::testing::Test {
 protected:
  MapUse() : scene_({5, 6, 7, 8}, 21) {
    const MapBuildResult result = BuildMap(scene_.M2oInput(10, 5, ObjectNoise{}));
    EXPECT_TRUE(result.IsUsable()) << result.message;
    map_ = result.map;
  }

  std::vector<markers::MarkerPose3d> See(const Pose& camera_from_object,
                                         const std::vector<int>& only = {}) {
    return scene_.SeeMarkers(camera_from_object, only).markers;
  }

  SyntheticScene scene_;
  MarkerMap map_;
};

TEST_F(MapUse, SeventyStaticDetectionsMeetTheTarget) {
  const Pose truth = SyntheticScene::ViewPose(5, 9);
  double sum_mm = 0.0, sum_deg = 0.0;
  std::vector<double> z_mm;
  for (int k = 0; k < 70; ++k) {
    const LocateResult r = LocateObject(map_, scene_.rig(), See(truth));
    ASSERT_TRUE(r.located()) << r.message;
    EXPECT_TRUE(r.dropped.empty()) << r.message;
    const PoseDifference d = Difference(truth, *r.camera_from_object);
    sum_mm += MmFromM(d.translation_m) / 70.0;
    sum_deg += DegFromRad(d.rotation_rad) / 70.0;
    z_mm.push_back(MmFromM(r.camera_from_object->translation().z()));
    // The reported uncertainty covers the error (the relation part dominates and is common).
    EXPECT_LT(MmFromM(d.translation_m),
              5.0 * MmFromM(std::sqrt(r.covariance.bottomRightCorner<3, 3>().trace())));
  }
  double mean = 0.0, var = 0.0;
  for (const double z : z_mm) mean += z / 70.0;
  for (const double z : z_mm) var += (z - mean) * (z - mean) / 69.0;
  std::printf(
      "through the map, 70 static detections: true error mean %.4f mm / %.4f deg, "
      "Z sd %.4f mm (tol_rep = 5.01 sd = ±%.4f mm)\n",
      sum_mm, sum_deg, std::sqrt(var), 5.01 * std::sqrt(var));
  EXPECT_LT(sum_mm, 0.10);  // issue target 0.10 mm / 0.05°
  EXPECT_LT(sum_deg, 0.05);
  EXPECT_LT(5.01 * std::sqrt(var), 0.05);  // M2O tol_rep Z target ±0.05 mm
}

TEST_F(MapUse, AMarkerMovedByOneMillimetreIsDroppedEveryTime) {
  const Pose original = scene_.object_from_marker(7);
  Random directions(77);
  double worst_rest_mm = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Vector3d dir(directions.Normal(), directions.Normal(), directions.Normal());
    dir = dir.normalized() * 1.0;  // mm
    scene_.object_from_marker(7) = original * Xyz(dir.x(), dir.y(), dir.z(), 0, 0, 0);
    const Pose truth = SyntheticScene::ViewPose(trial, 50);
    const LocateResult r = LocateObject(map_, scene_.rig(), See(truth));
    ASSERT_TRUE(r.located()) << r.message;
    ASSERT_EQ(r.dropped.size(), 1u) << "trial " << trial << ": " << r.message;
    EXPECT_EQ(r.dropped[0], Fpm(7));
    const MarkerUse& use = r.markers[2];
    ASSERT_EQ(use.marker, Fpm(7));
    EXPECT_FALSE(use.used);
    EXPECT_NEAR(use.moved_mm, 1.0, 0.2) << "trial " << trial;
    EXPECT_NE(use.message.find("marker fpm 7 has moved"), std::string::npos) << use.message;
    EXPECT_NE(r.message.find("marker fpm 7 has moved"), std::string::npos);
    const double rest_mm = MmFromM(Difference(truth, *r.camera_from_object).translation_m);
    worst_rest_mm = std::max(worst_rest_mm, rest_mm);
    EXPECT_LT(rest_mm, 0.10) << "trial " << trial;
  }
  std::printf("moved 1 mm: dropped 50 of 50; worst object error from the rest %.4f mm\n",
              worst_rest_mm);
  scene_.object_from_marker(7) = original;
}

TEST_F(MapUse, AMarkerTurnedInPlaceIsDropped) {
  scene_.object_from_marker(6) = scene_.object_from_marker(6) * Xyz(0, 0, 0, 0.4, 0, 0);
  const LocateResult r = LocateObject(map_, scene_.rig(), See(SyntheticScene::ViewPose(2, 9)));
  ASSERT_TRUE(r.located()) << r.message;
  ASSERT_EQ(r.dropped.size(), 1u) << r.message;
  EXPECT_EQ(r.dropped[0], Fpm(6));
  EXPECT_NEAR(r.markers[1].moved_deg, 0.4, 0.08);
}

TEST_F(MapUse, UnmovedMarkersAreNotDropped) {
  int false_drops = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const LocateResult r =
        LocateObject(map_, scene_.rig(), See(SyntheticScene::ViewPose(trial, 100)));
    ASSERT_TRUE(r.located()) << r.message;
    false_drops += static_cast<int>(r.dropped.size());
  }
  std::printf("unmoved markers dropped: %d in 100 sightings of 4\n", false_drops);
  EXPECT_LE(false_drops, 1);
}

TEST_F(MapUse, AnySubsetOfTheMarkersGivesThePose) {
  const Pose truth = SyntheticScene::ViewPose(1, 9);
  LocateOptions one;
  one.min_markers = 1;
  for (const std::vector<int>& subset : std::vector<std::vector<int>>{{5}, {6, 8}, {5, 7, 8}}) {
    const LocateResult r = LocateObject(map_, scene_.rig(), See(truth, subset), one);
    ASSERT_TRUE(r.located()) << r.message;
    EXPECT_LT(MmFromM(Difference(truth, *r.camera_from_object).translation_m), 0.15);
  }
}

TEST_F(MapUse, TooFewMarkersIsAStatusNotAGuess) {
  const Pose truth = SyntheticScene::ViewPose(3, 9);
  const LocateResult one = LocateObject(map_, scene_.rig(), See(truth, {5}));
  EXPECT_EQ(one.status, LocateStatus::kTooFewMarkers);
  EXPECT_FALSE(one.camera_from_object.has_value());
  EXPECT_NE(one.message.find("1 map marker(s) seen (need 2)"), std::string::npos);

  // Two markers, one moved: nothing says which; no pose.
  scene_.object_from_marker(8) = scene_.object_from_marker(8) * Xyz(1.0, 0, 0, 0, 0, 0);
  const LocateResult two = LocateObject(map_, scene_.rig(), See(truth, {5, 8}));
  EXPECT_EQ(two.status, LocateStatus::kTooFewConsistent);
  EXPECT_FALSE(two.camera_from_object.has_value());
  EXPECT_EQ(two.dropped.size(), 2u);
  EXPECT_NE(two.markers[0].message.find("one of them has moved"), std::string::npos);

  // A marker the map does not know is reported and ignored.
  SyntheticScene other({9}, 3);
  std::vector<markers::MarkerPose3d> seen = See(truth, {5, 6});
  seen.push_back(other.SeeMarkers(truth).markers.front());
  const LocateResult unknown = LocateObject(map_, scene_.rig(), seen);
  ASSERT_TRUE(unknown.located());
  ASSERT_EQ(unknown.markers.size(), 3u);
  EXPECT_FALSE(unknown.markers[2].in_map);
}

TEST_F(MapUse, MapCheckSaysWhetherTheMapHolds) {
  const Pose view = SyntheticScene::ViewPose(4, 9);
  std::vector<markers::StereoDetections> grabs;
  for (int k = 0; k < 5; ++k) grabs.push_back(scene_.SeeMarkers(view));
  const MapCheckResult holds = CheckMap(map_, scene_.rig(), grabs);
  EXPECT_EQ(holds.status, MapCheckStatus::kHolds) << holds.message;
  EXPECT_TRUE(holds.holds());
  ASSERT_EQ(holds.markers.size(), 4u);
  for (const MarkerCheck& m : holds.markers) EXPECT_LT(m.moved_mm, 0.1);

  scene_.object_from_marker(6) = scene_.object_from_marker(6) * Xyz(0, 1.2, 0, 0, 0, 0);
  grabs.clear();
  for (int k = 0; k < 5; ++k) grabs.push_back(scene_.SeeMarkers(view));
  const MapCheckResult moved = CheckMap(map_, scene_.rig(), grabs);
  EXPECT_EQ(moved.status, MapCheckStatus::kMarkersMoved) << moved.message;
  EXPECT_TRUE(moved.markers[1].moved);
  EXPECT_NEAR(moved.markers[1].moved_mm, 1.2, 0.2);
  EXPECT_NE(moved.message.find("marker fpm 6 has moved 1."), std::string::npos) << moved.message;

  grabs.clear();
  for (int k = 0; k < 5; ++k) grabs.push_back(scene_.SeeMarkers(view, {5, 7, 8}));
  const MapCheckResult missing = CheckMap(map_, scene_.rig(), grabs);
  EXPECT_EQ(missing.status, MapCheckStatus::kMarkersMissing) << missing.message;
  EXPECT_FALSE(missing.markers[1].seen);
  EXPECT_NE(missing.message.find("fpm 6 not seen"), std::string::npos) << missing.message;
}

TEST(MapUseBadInput, OptionsNameEveryBadField) {
  LocateOptions options;
  options.min_markers = 0;
  options.max_mahalanobis = 0.0;
  const std::vector<std::string> problems = options.Validate();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("min_markers"), std::string::npos);
  EXPECT_NE(problems[1].find("max_mahalanobis"), std::string::npos);
  EXPECT_THROW(LocateObject(MarkerMap{}, testing::ThesisRig(), {}, options), BadInput);
  EXPECT_THROW(CheckMap(MarkerMap{}, testing::ThesisRig(), {}, options), BadInput);
  EXPECT_TRUE(LocateOptions{}.Validate().empty());
}

}  // namespace
}  // namespace waymark::mapping
