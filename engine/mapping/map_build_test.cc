// SPDX-License-Identifier: GPL-3.0-or-later
// Building maps on synthetic observations (mapping_test_util.h): Eq. 52 against the joint
// estimate against the truth, the automatic proposals (a wrong object detection, flagged grabs,
// a marker that moved during the build), the technician's override, M2M, and bad input.
#include "engine/mapping/map_build.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "engine/core/errors.h"
#include "engine/mapping/map_use.h"
#include "engine/mapping/mapping_test_util.h"
#include "engine/mapping/pose_uncertainty.h"

namespace waymark::mapping {
namespace {

using testing::Fpm;
using testing::ObjectNoise;
using testing::SyntheticScene;

struct RelationErrors {
  double mean_mm = 0.0, max_mm = 0.0, mean_deg = 0.0;
  double mean_mahalanobis2 = 0.0;  // of the error under the relation's covariance
};

RelationErrors Errors(const std::vector<MarkerRelation>& relations, const SyntheticScene& scene) {
  RelationErrors e;
  for (const MarkerRelation& r : relations) {
    const Pose truth = scene.TrueMarkerFromObject(r.marker.id);
    const PoseDifference d = Difference(truth, r.marker_from_object);
    e.mean_mm += MmFromM(d.translation_m) / relations.size();
    e.max_mm = std::max(e.max_mm, MmFromM(d.translation_m));
    e.mean_deg += DegFromRad(d.rotation_rad) / relations.size();
    const Vector6d xi = Local(r.marker_from_object, truth);
    e.mean_mahalanobis2 += xi.dot(r.covariance.ldlt().solve(xi)) / relations.size();
  }
  return e;
}

// The true error of the object pose found through `map` from one new grab.
PoseDifference ThroughMap(const std::vector<MarkerRelation>& relations, SyntheticScene& scene,
                          const Pose& camera_from_object) {
  MarkerMap map;
  map.relations = relations;
  const LocateResult located =
      LocateObject(map, scene.rig(), scene.SeeMarkers(camera_from_object).markers);
  EXPECT_TRUE(located.located()) << located.message;
  if (!located.located()) return {1.0, 1.0};
  return Difference(camera_from_object, *located.camera_from_object);
}

TEST(MapBuild, JointIsNoWorseThanTheEq52MeanAndBothMeetTheTarget) {
  const ObjectNoise noise;
  double eq52_mm = 0.0, joint_mm = 0.0, eq52_deg = 0.0, joint_deg = 0.0;
  double eq52_pose_mm = 0.0, joint_pose_mm = 0.0, joint_m2 = 0.0;
  const int seeds = 6;
  for (int seed = 1; seed <= seeds; ++seed) {
    SyntheticScene scene({5, 6, 7, 8}, seed);
    const MapBuildInput input = scene.M2oInput(10, 5, noise);
    const MapBuildResult result = BuildMap(input);
    ASSERT_TRUE(result.IsUsable()) << result.message;
    ASSERT_EQ(result.joint.size(), 4u) << result.joint_report;
    EXPECT_EQ(result.map.method, RelationMethod::kJoint);
    int rejected = 0;
    for (const ViewRecord& v : result.views) rejected += v.accepted ? 0 : 1;
    EXPECT_LE(rejected, 1) << "seed " << seed;  // target: at most one good view in 10
    const RelationErrors e52 = Errors(result.view_mean, scene);
    const RelationErrors ej = Errors(result.joint, scene);
    eq52_mm += e52.mean_mm / seeds;
    joint_mm += ej.mean_mm / seeds;
    eq52_deg += e52.mean_deg / seeds;
    joint_deg += ej.mean_deg / seeds;
    joint_m2 += ej.mean_mahalanobis2 / seeds;
    const Pose fresh = SyntheticScene::ViewPose(3, 7);
    eq52_pose_mm += MmFromM(ThroughMap(result.view_mean, scene, fresh).translation_m) / seeds;
    joint_pose_mm += MmFromM(ThroughMap(result.joint, scene, fresh).translation_m) / seeds;
  }
  std::printf(
      "relation error vs truth, mean over %d seeds: Eq.52 %.4f mm / %.4f deg, joint %.4f mm / "
      "%.4f deg (joint Mahalanobis^2 %.2f, expected 6); object through the map: Eq.52 %.4f mm, "
      "joint %.4f mm\n",
      seeds, eq52_mm, eq52_deg, joint_mm, joint_deg, joint_m2, eq52_pose_mm, joint_pose_mm);
  EXPECT_LE(joint_mm, eq52_mm);
  EXPECT_LE(joint_pose_mm, eq52_pose_mm);
  // Issue target for the object through the map: 0.10 mm / 0.05°.
  EXPECT_LT(joint_pose_mm, 0.10);
  EXPECT_LT(eq52_pose_mm, 0.10);
  EXPECT_LT(joint_deg, 0.05);
  // The joint covariance describes the error (chi-square with 6 dof: mean 6; 3x is far out).
  EXPECT_LT(joint_m2, 18.0);
  EXPECT_GT(joint_m2, 1.0);
}

TEST(MapBuild, ViewsWithAWrongObjectDetectionAreRejected) {
  const ObjectNoise noise;
  int good_rejected = 0, good_views = 0, bad_views = 0, planted_rejected = 0;
  for (int seed = 1; seed <= 5; ++seed) {
    SyntheticScene scene({5, 6, 7, 8}, 100 + seed);
    MapBuildInput input;
    input.rig = scene.rig();
    input.layouts = scene.Layouts();
    Vector6d lateral = Vector6d::Zero(), depth = Vector6d::Zero();
    lateral[3] = MFromMm(0.6);
    depth[5] = MFromMm(-0.6);
    std::vector<Pose> truth;
    for (int j = 0; j < 10; ++j) {
      truth.push_back(SyntheticScene::ViewPose(j, 10));
      input.views.push_back(scene.View(truth.back(), 5, noise, true,
                                       j == 2 ? lateral : (j == 7 ? depth : Vector6d::Zero())));
    }
    const MapBuildResult result = BuildMap(input);
    ASSERT_TRUE(result.IsUsable()) << result.message;
    for (int j = 0; j < 10; ++j) {
      const ViewRecord& v = result.views[j];
      const double off_mm =
          MmFromM(Difference(truth[j], v.summary.camera_from_object->mean).translation_m);
      if (j == 2 || j == 7) planted_rejected += v.proposal.accept ? 0 : 1;
      // Judged by the true error: a planted offset plus the view's own noise can come out small.
      if (off_mm > 0.5) {
        ++bad_views;
        // Target: every view more than 0.5 mm off is rejected automatically.
        EXPECT_FALSE(v.proposal.accept) << "seed " << seed << " view " << j << " off " << off_mm;
        ASSERT_FALSE(v.proposal.reasons.empty());
        EXPECT_EQ(v.proposal.reasons.front().rule, "inconsistent_view");
        EXPECT_NE(v.proposal.reasons.front().message.find("object detection"), std::string::npos);
        EXPECT_FALSE(v.accepted);
      } else if (off_mm < 0.3) {
        ++good_views;
        good_rejected += v.proposal.accept ? 0 : 1;
      }
    }
    EXPECT_LT(MmFromM(ThroughMap(result.map.relations, scene, truth[4]).translation_m), 0.10);
  }
  std::printf(
      "views > 0.5 mm off: %d, all rejected; planted 0.6 mm offsets rejected: %d of 10; "
      "good views (< 0.3 mm off) rejected: %d of %d\n",
      bad_views, planted_rejected, good_rejected, good_views);
  EXPECT_GE(bad_views, 8);
  EXPECT_LE(good_rejected * 10, good_views);  // at most one good view in 10
}

TEST(MapBuild, FlaggedGrabsAreLeftOutAndAFlaggedViewIsRejectedWithTheFlag) {
  SyntheticScene scene({5, 6, 7, 8}, 3);
  MapBuildInput input = scene.M2oInput(6, 5, ObjectNoise{});
  const detection::DetectionFlag low{"low_edge_support", 0.41, 0.6, "%",
                                     "41 % of the contour has image edges (need 60 %)"};
  const detection::DetectionFlag lr{"left_right_disagreement", 0.8, 0.5, "mm",
                                    "left and right detections 0.8 mm apart"};
  for (GrabObservation& g : input.views[1].grabs) g.object->flags = {low};
  input.views[3].grabs[0].object->flags = {lr};
  input.views[3].grabs[4].object->flags = {lr};
  const MapBuildResult result = BuildMap(input);
  ASSERT_TRUE(result.IsUsable()) << result.message;
  const ViewRecord& flagged = result.views[1];
  EXPECT_FALSE(flagged.proposal.accept);
  ASSERT_EQ(flagged.proposal.reasons.size(), 1u);
  EXPECT_EQ(flagged.proposal.reasons[0].rule, "low_edge_support");
  EXPECT_NE(flagged.proposal.reasons[0].message.find("5 of 5 grabs flagged"), std::string::npos);
  EXPECT_FALSE(flagged.accepted);
  // Two flagged grabs of five: left out, the view still has three and is accepted.
  EXPECT_EQ(result.views[3].summary.object_grabs, 3);
  EXPECT_EQ(result.views[3].summary.flagged_grabs.at("left_right_disagreement"), 2);
  EXPECT_TRUE(result.views[3].accepted);

  // The technician overrides: accepts the flagged view, rejects a good one with a note.
  std::vector<ViewVerdict> verdicts(6);
  verdicts[1].decision = ViewDecision::kAccept;
  verdicts[0] = {ViewDecision::kReject, "marker 6 half in shadow"};
  const MapBuildResult overridden = BuildMap(input, verdicts);
  EXPECT_TRUE(overridden.views[1].accepted);
  EXPECT_FALSE(overridden.views[1].proposal.accept);  // the proposal is kept beside it
  EXPECT_FALSE(overridden.views[0].accepted);
  EXPECT_TRUE(overridden.views[0].proposal.accept);
  EXPECT_EQ(overridden.views[0].verdict.note, "marker 6 half in shadow");
  EXPECT_EQ(overridden.map.relations.front().views, 5);
}

TEST(MapBuild, AMarkerThatMovedInOneViewIsNamed) {
  SyntheticScene scene({5, 6, 7, 8}, 4);
  MapBuildInput input = scene.M2oInput(10, 5, ObjectNoise{});
  // View 6 sees marker 7 displaced by 1 mm (bumped, then put back).
  const Pose original = scene.object_from_marker(7);
  scene.object_from_marker(7) = original * testing::Xyz(0.8, -0.6, 0.0, 0, 0, 0);
  input.views[6] = scene.View(SyntheticScene::ViewPose(6, 10), 5, ObjectNoise{});
  scene.object_from_marker(7) = original;
  const std::vector<ViewRecord> records = ProposeViews(input);
  for (int j = 0; j < 10; ++j) {
    if (j != 6) {
      EXPECT_TRUE(records[j].proposal.accept) << "view " << j;
      continue;
    }
    ASSERT_FALSE(records[j].proposal.accept);
    const ViewReason& reason = records[j].proposal.reasons.front();
    EXPECT_EQ(reason.rule, "marker_relation_moved");
    ASSERT_TRUE(reason.marker.has_value());
    EXPECT_EQ(*reason.marker, Fpm(7));
    EXPECT_NEAR(reason.value, 1.0, 0.3);  // mm the object moves through marker 7
    EXPECT_NE(reason.message.find("marker fpm 7"), std::string::npos);
  }
}

TEST(MapBuild, MarkerToMarkerMapWithAReferenceMarker) {
  // Thesis 5.6, M2M: marker 13 in the middle is the object, 10, 11, 12 and 14 map it.
  SyntheticScene scene({10, 11, 12, 13, 14}, 5);
  scene.object_from_marker(13) = Pose::Identity(Frame::Object(), Frame::Marker(13));
  MapBuildInput input;
  input.kind = MapKind::kMarkerToMarker;
  input.reference_marker = Fpm(13);
  input.rig = scene.rig();
  input.layouts = scene.Layouts();
  for (int j = 0; j < 10; ++j) {
    input.views.push_back(scene.View(SyntheticScene::ViewPose(j, 10), 5, ObjectNoise{}, false));
  }
  const MapBuildResult result = BuildMap(input);
  ASSERT_TRUE(result.IsUsable()) << result.message;
  ASSERT_EQ(result.joint.size(), 4u) << result.joint_report;
  EXPECT_EQ(result.map.Find(Fpm(13)), nullptr);
  const RelationErrors e52 = Errors(result.view_mean, scene);
  const RelationErrors ej = Errors(result.joint, scene);
  std::printf("M2M relation error: Eq.52 %.4f mm / %.4f deg, joint %.4f mm / %.4f deg\n",
              e52.mean_mm, e52.mean_deg, ej.mean_mm, ej.mean_deg);
  EXPECT_LE(ej.mean_mm, e52.mean_mm * 1.05);
  EXPECT_LT(e52.max_mm, 0.03);  // M2M target ±0.03 mm
  EXPECT_LT(ej.max_mm, 0.03);
  // Found through the other four markers, without seeing 13.
  const Pose fresh = SyntheticScene::ViewPose(2, 7);
  const LocateResult located =
      LocateObject(result.map, scene.rig(), scene.SeeMarkers(fresh, {10, 11, 12, 14}).markers);
  ASSERT_TRUE(located.located()) << located.message;
  EXPECT_LT(MmFromM(Difference(fresh, *located.camera_from_object).translation_m), 0.03);
}

TEST(MapBuild, MarkerToMarkerMapWithAVirtualFrame) {
  SyntheticScene scene({10, 11, 12, 14}, 6);
  MapBuildInput input;
  input.kind = MapKind::kMarkerToMarker;
  input.virtual_frame_markers = {Fpm(10), Fpm(11), Fpm(12), Fpm(14)};
  input.rig = scene.rig();
  input.layouts = scene.Layouts();
  for (int j = 0; j < 8; ++j) {
    input.views.push_back(scene.View(SyntheticScene::ViewPose(j, 8), 5, ObjectNoise{}, false));
  }
  const MapBuildResult result = BuildMap(input);
  ASSERT_TRUE(result.IsUsable()) << result.message;
  EXPECT_EQ(result.map.method, RelationMethod::kViewMean);  // no joint for a virtual frame
  EXPECT_TRUE(result.joint.empty());
  EXPECT_NE(result.message.find("Eq. 52 mean is used"), std::string::npos);
  // The virtual frame of the true marker poses, seen from a new view, against the map's pose.
  const Pose fresh = SyntheticScene::ViewPose(1, 5);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const int id : {10, 11, 12, 14}) {
    centroid += (fresh * scene.object_from_marker(id)).translation() / 4.0;
  }
  const Pose truth((fresh * scene.object_from_marker(10)).rotation(), centroid);
  const LocateResult located =
      LocateObject(result.map, scene.rig(), scene.SeeMarkers(fresh, {11, 12}).markers);
  ASSERT_TRUE(located.located()) << located.message;
  EXPECT_LT(MmFromM(Difference(truth, *located.camera_from_object).translation_m), 0.05);
}

TEST(MapBuild, TooFewViewsIsAStatus) {
  SyntheticScene scene({5, 6, 7, 8}, 8);
  const MapBuildResult result = BuildMap(scene.M2oInput(1, 5, ObjectNoise{}));
  EXPECT_EQ(result.status, MapBuildStatus::kTooFewViews);
  EXPECT_FALSE(result.IsUsable());
  EXPECT_TRUE(result.map.relations.empty());
  EXPECT_NE(result.message.find("1 of 1 views accepted (need 2)"), std::string::npos);
}

TEST(MapBuild, ObjectNotFoundInEnoughGrabs) {
  SyntheticScene scene({5, 6, 7, 8}, 9);
  MapBuildInput input = scene.M2oInput(4, 5, ObjectNoise{});
  for (int k = 0; k < 3; ++k) input.views[2].grabs[k].object.reset();
  const std::vector<ViewRecord> records = ProposeViews(input);
  EXPECT_FALSE(records[2].proposal.accept);
  EXPECT_EQ(records[2].proposal.reasons.front().rule, "object_not_found");
  EXPECT_DOUBLE_EQ(records[2].proposal.reasons.front().value, 2.0);
}

TEST(MapBuildBadInput, OptionsNameEveryBadField) {
  MapBuildOptions options;
  options.min_grabs = 0;
  options.max_view_error_mm = -1.0;
  options.marker_sigma_px = 0.0;
  const std::vector<std::string> problems = options.Validate();
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_NE(problems[0].find("min_grabs"), std::string::npos);
  EXPECT_NE(problems[1].find("max_view_error_mm"), std::string::npos);
  EXPECT_NE(problems[2].find("marker_sigma_px"), std::string::npos);
  EXPECT_THROW(BuildMap(MapBuildInput{}, {}, options), BadInput);
  EXPECT_TRUE(MapBuildOptions{}.Validate().empty());
}

TEST(MapBuildBadInput, VerdictsAndKindsAreChecked) {
  SyntheticScene scene({5, 6}, 10);
  MapBuildInput input = scene.M2oInput(3, 3, ObjectNoise{});
  EXPECT_THROW(BuildMap(input, std::vector<ViewVerdict>(2)), BadInput);
  input.reference_marker = Fpm(5);
  EXPECT_THROW(BuildMap(input), BadInput);
  input.kind = MapKind::kMarkerToMarker;
  input.virtual_frame_markers = {Fpm(6)};
  EXPECT_THROW(BuildMap(input), BadInput);  // both a reference and a virtual frame
  input.reference_marker.reset();
  input.virtual_frame_markers.clear();
  EXPECT_THROW(BuildMap(input), BadInput);  // neither
}

}  // namespace
}  // namespace waymark::mapping
