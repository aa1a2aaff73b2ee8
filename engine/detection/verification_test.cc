// SPDX-License-Identifier: GPL-3.0-or-later
// The verification of search candidates (verification.h) on simulator renders at 640 x 512: the
// contour support of the true pose against a pose a few pixels off and against the same pose
// without the part; end to end (ObjectDetector::Attempt), candidates of a lowered search
// threshold on a scene without the part (the scenario's markers and plate) are all rejected with
// a reason, and the true part is kept.
#include "engine/detection/verification.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "engine/cad/cad_model.h"
#include "engine/core/errors.h"
#include "engine/detection/refinement_test_scene.h"
#include "engine/detection/stereo_detection.h"

namespace waymark::detection {
namespace {

testing::TestSceneOptions RealPart() {
  testing::TestSceneOptions o;  // 640 x 512
  o.draw_cad = false;
  o.noise = true;
  o.shadows = true;
  return o;
}

struct Fixture {
  testing::TestScene scene;  // the part
  testing::TestScene empty;  // the same workstation without the part, markers and plate in view
  std::unique_ptr<ObjectDetector> detector;
};

// Longitude, latitude (deg) and distance (m) of a camera seen from the reference point.
Eigen::Vector3d Spherical(const Pose& camera_from_object, const Eigen::Vector3d& reference) {
  const Eigen::Vector3d eye = camera_from_object.inverse().translation() - reference;
  const double d = eye.norm();
  return {std::atan2(eye.y(), eye.x()) * 180.0 / M_PI, std::asin(eye.z() / d) * 180.0 / M_PI, d};
}

const Fixture& Shared() {
  static const Fixture fixture = [] {
    Fixture f;
    f.scene = testing::MakeTestScene(RealPart());
    testing::TestSceneOptions o = RealPart();
    o.draw_part = false;
    o.patterns = true;
    f.empty = testing::MakeTestScene(o);
    cad::CadModel cad =
        cad::ModelFromMesh(cad::MakeDemoPart(cad::DemoCadPartOptions()), "demo_part");
    const Eigen::Vector3d reference = 0.5 * (cad.mesh.BoundsMin() + cad.mesh.BoundsMax());
    const Eigen::Vector3d l = Spherical(f.scene.left_from_object, reference);
    const Eigen::Vector3d r =
        Spherical(f.scene.rig.right_from_left() * f.scene.left_from_object, reference);
    // A small pose range about both cameras keeps the model quick to build.
    ShapeModelOptions options;
    PoseRange& range = options.range;
    range.longitude_min_deg = std::max(-180.0, std::min(l[0], r[0]) - 8.0);
    range.longitude_max_deg = std::min(180.0, std::max(l[0], r[0]) + 8.0);
    range.latitude_min_deg = std::min(l[1], r[1]) - 4.0;
    range.latitude_max_deg = std::min(90.0, std::max(l[1], r[1]) + 4.0);
    range.distance_min_m = std::min(l[2], r[2]) - 0.01;
    range.distance_max_m = std::max(l[2], r[2]) + 0.01;
    const ShapeModel left =
        CreateShapeModel(cad.mesh, cad.fingerprint, f.scene.left_camera, options);
    const ShapeModel right =
        CreateShapeModel(cad.mesh, cad.fingerprint, f.scene.right_camera, options);
    f.detector = std::make_unique<ObjectDetector>(std::move(cad), left, right, f.scene.rig);
    return f;
  }();
  return fixture;
}

FramePair Pair(const testing::TestScene& scene) {
  FramePair frames;
  frames.left = scene.left;
  frames.right = scene.right;
  return frames;
}

TEST(Verification, ContourSupportOfTheTruePoseAgainstAShiftedPoseAndNoPart) {
  const Fixture& f = Shared();
  const ContourProjector& projector = f.detector->projector();
  const VerifyOptions options;
  const EdgeImage edges(f.scene.left, RefineOptions{}.edges);
  const EdgeImage empty_edges(f.empty.left, RefineOptions{}.edges);
  const Pose truth = f.scene.left_from_object;
  const ContourSupport at_truth =
      MeasureContourSupport(projector, f.scene.left_camera, edges, truth, options);
  // 4 mm sideways at 0.47 m is about 5 px at 640 x 512: beyond the 2 px support distance.
  const Pose shifted = Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.004, 0.0, 0.0)) * truth;
  const ContourSupport off =
      MeasureContourSupport(projector, f.scene.left_camera, edges, shifted, options);
  const ContourSupport no_part =
      MeasureContourSupport(projector, f.scene.left_camera, empty_edges, truth, options);
  std::printf("[ info ] contour support: truth %.2f (%d samples), 4 mm off %.2f, no part %.2f\n",
              at_truth.fraction(), at_truth.samples, off.fraction(), no_part.fraction());
  EXPECT_GT(at_truth.samples, 100);
  EXPECT_GE(at_truth.fraction(), options.min_support + 0.2);
  EXPECT_LT(off.fraction(), options.min_support);
  EXPECT_LT(no_part.fraction(), options.min_support);
}

TEST(Verification, FalseCandidatesWithoutThePartAreRejectedWithTheReason) {
  const Fixture& f = Shared();
  StereoDetectionOptions options;
  options.method = StereoMethod::kSot;
  // A search threshold low enough that the markers, the plate and the shadows give candidates.
  options.search.min_score = 0.4;
  const DetectionAttempt attempt = f.detector->Attempt(Pair(f.empty), options);
  for (const DetectionFlag& r : attempt.rejections) {
    std::printf("[ info ] rejected: %s — %s\n", r.rule.c_str(), r.message.c_str());
  }
  ASSERT_FALSE(attempt.candidates.empty()) << "no candidate to verify: lower min_score";
  EXPECT_FALSE(attempt.detection.has_value());
  ASSERT_EQ(attempt.rejections.size(), attempt.candidates.size());
  for (const DetectionFlag& r : attempt.rejections) {
    EXPECT_TRUE(r.rule == "low_contour_support" || r.rule == "no_right_match" ||
                r.rule == "left_right_mismatch" || r.rule == "depth_mismatch" ||
                r.rule == "low_right_support")
        << r.rule;
    EXPECT_FALSE(r.message.empty());
  }
  // Without the verification the same search reports one of them as the part.
  options.verify.enabled = false;
  options.method = StereoMethod::kSbm;
  EXPECT_TRUE(f.detector->Detect(Pair(f.empty), options).has_value());
}

TEST(Verification, TheTruePartIsKept) {
  const Fixture& f = Shared();
  for (StereoMethod method : {StereoMethod::kSbm, StereoMethod::kSot, StereoMethod::kEct}) {
    StereoDetectionOptions options;
    options.method = method;
    const DetectionAttempt attempt = f.detector->Attempt(Pair(f.scene), options);
    ASSERT_TRUE(attempt.detection.has_value()) << ToString(method);
    const PoseDifference d =
        Difference(f.scene.left_from_object, attempt.detection->camera_from_object);
    // The part, not something near it: within the unrefined match's sampling (shape_search_test:
    // ~2 px ≈ 1.5 mm sideways, 2 % of the distance ≈ 9 mm mono depth); a false candidate on the
    // markers or the plate is centimetres off.
    EXPECT_LT(d.translation_m, 0.01) << ToString(method);
    ASSERT_FALSE(attempt.candidates.empty());
    EXPECT_TRUE(attempt.candidates.front().accepted) << ToString(method);
    EXPECT_GE(attempt.candidates.front().support_left, options.verify.min_support);
    EXPECT_GE(attempt.candidates.front().support_right, options.verify.min_right_support);
  }
}

TEST(Verification, BadOptionsAreRefused) {
  VerifyOptions o;
  EXPECT_TRUE(o.Validate().empty());
  o.candidates = 0;
  o.min_support = 1.5;
  o.support_angle_deg = 0.0;
  const std::vector<std::string> problems = o.Validate();
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_NE(problems[0].find("candidates"), std::string::npos) << problems[0];
  StereoDetectionOptions s;
  s.verify.max_depth_ratio = -1.0;
  ASSERT_EQ(s.Validate().size(), 1u);
  EXPECT_NE(s.Validate()[0].find("verify.max_depth_ratio"), std::string::npos);
  EXPECT_THROW(Shared().detector->Detect(Pair(Shared().scene), s), BadInput);
}

}  // namespace
}  // namespace waymark::detection
