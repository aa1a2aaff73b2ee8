// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/detection/pose_refinement.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "engine/core/errors.h"
#include "engine/detection/refinement_test_scene.h"

namespace waymark::detection {
namespace {

using testing::MakeTestScene;
using testing::TestScene;
using testing::TestSceneOptions;

cad::Mesh DemoCad() { return cad::MakeDemoPart(cad::DemoCadPartOptions()); }

// The true pose moved by `mm` along a fixed direction and rotated by `deg` about a fixed axis
// through the part's origin (left-multiplied in the camera frame, as the refinement does).
Pose Perturbed(const Pose& truth, double mm, double deg, int variant = 0) {
  const Eigen::Vector3d dirs[3] = {Eigen::Vector3d(0.6, -0.5, 0.62).normalized(),
                                   Eigen::Vector3d(-0.3, 0.8, -0.5).normalized(),
                                   Eigen::Vector3d(0.7, 0.7, 0.1).normalized()};
  const Eigen::Vector3d axes[3] = {Eigen::Vector3d(0.3, 0.8, -0.5).normalized(),
                                   Eigen::Vector3d(0.9, -0.2, 0.4).normalized(),
                                   Eigen::Vector3d(-0.4, 0.3, 0.87).normalized()};
  const Eigen::Vector3d origin = truth.translation();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, axes[variant % 3]).toRotationMatrix();
  t.translation() = origin - t.linear() * origin + 1e-3 * mm * dirs[variant % 3];
  return Pose(t * truth.isometry());
}

struct PoseError {
  double translation_mm;
  double rotation_deg;
  double depth_mm;  // along the left camera's optical axis
};
PoseError ErrorOf(const Pose& estimate, const Pose& truth) {
  const PoseDifference d = Difference(truth, estimate);
  return {d.translation_m * 1e3, d.rotation_rad * 180.0 / M_PI,
          std::abs(estimate.translation().z() - truth.translation().z()) * 1e3};
}

TEST(RefineOptions, BadOptionsAreRefusedWithEveryProblem) {
  RefineOptions bad;
  bad.search_distance_px = 0.0;
  bad.max_angle_deg = 120.0;
  bad.huber_px = -1.0;
  bad.max_iterations = 0;
  bad.sample_step_px = 0.0;
  bad.converged_px = 0.0;
  bad.min_support = 1.5;
  bad.edges.min_amplitude = -3.0;
  const auto problems = bad.Validate();
  ASSERT_EQ(problems.size(), 8u);
  EXPECT_NE(problems.back().find("edges.min_amplitude"), std::string::npos);
  EXPECT_TRUE(RefineOptions{}.Validate().empty());
  const TestScene scene = MakeTestScene();
  const ContourProjector projector(DemoCad());
  const EdgeImage edges(scene.left);
  EXPECT_THROW(RefinePose(projector, scene.left_camera, edges, scene.left_from_object, bad),
               BadInput);
  // An edge image of another size than the camera is a programming error.
  const EdgeImage small(Image8(32, 32, 0));
  EXPECT_THROW(RefinePose(projector, scene.left_camera, small, scene.left_from_object),
               std::invalid_argument);
}

// Standard deviations the covariance predicts for the errors ErrorOf measures: rotation angle,
// object-frame translation, and the depth of the object origin in the camera.
struct PredictedSigma {
  double rotation_deg, translation_mm, depth_mm;
};
PredictedSigma Predicted(const RefinedPose& r) {
  const Eigen::Vector3d t = r.camera_from_object.translation();
  Eigen::Matrix3d skew;
  skew << 0.0, -t.z(), t.y(), t.z(), 0.0, -t.x(), -t.y(), t.x(), 0.0;
  Eigen::Matrix<double, 3, 6> j_camera;  // origin shift in the camera: δr × t + δt
  j_camera << -skew, Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d c = j_camera * r.covariance * j_camera.transpose();
  return {std::sqrt(r.covariance.topLeftCorner<3, 3>().trace()) * 180.0 / M_PI,
          std::sqrt(c.trace()) * 1e3, std::sqrt(c(2, 2)) * 1e3};
}

// 1280 x 1024 (f = 1250 px), the CAD model drawn with sensor noise, no cast shadows (see
// TestSceneOptions::shadows). At 640 x 512 the hole's rims (1 mm apart) merge into one blurred
// ring and mono tilt is too weakly observed to test convergence to the truth.
TestSceneOptions ExactScene() {
  TestSceneOptions o;
  o.width_px = 1280;
  o.height_px = 1024;
  o.noise = true;
  return o;
}

TEST(RefinePose, ConvergesFromAPerturbedPoseToTheTruePose) {
  const TestScene scene = MakeTestScene(ExactScene());
  const ContourProjector projector(DemoCad());
  const EdgeImage edges(scene.left);
  const RefinedPose from_truth =
      RefinePose(projector, scene.left_camera, edges, scene.left_from_object);
  for (int variant = 0; variant < 3; ++variant) {
    const Pose start = Perturbed(scene.left_from_object, 1.0, 1.0, variant);
    const RefinedPose r = RefinePose(projector, scene.left_camera, edges, start);
    const PoseError e = ErrorOf(r.camera_from_object, scene.left_from_object);
    const PredictedSigma sigma = Predicted(r);
    const PoseDifference spread = Difference(r.camera_from_object, from_truth.camera_from_object);
    std::printf(
        "[ measured ] mono 1280x1024 start 1 mm 1 deg (variant %d): %d it, converged %d, "
        "support %.3f (%d/%d), residual %.3f px, error %.4f mm %.4f deg (depth %.4f mm); "
        "predicted sigma %.4f mm %.4f deg; from the truth-start optimum %.5f mm\n",
        variant, r.iterations, r.converged, r.edge_support, r.supported, r.samples, r.residual_px,
        e.translation_mm, e.rotation_deg, e.depth_mm, sigma.translation_mm, sigma.rotation_deg,
        spread.translation_m * 1e3);
    EXPECT_TRUE(r.converged);
    EXPECT_GT(r.edge_support, 0.9);
    EXPECT_LT(r.residual_px, 0.5);
    EXPECT_EQ(r.residual_left_px, r.residual_px);
    EXPECT_EQ(r.support_left, r.edge_support);
    EXPECT_EQ(r.support_right, 0.0);
    // Converged: the same optimum as when starting at the truth (re-found correspondences may
    // differ by a sample or two).
    EXPECT_LT(spread.translation_m * 1e3, 0.01);
    EXPECT_LT(spread.rotation_rad * 180.0 / M_PI, 0.01);
    // At the truth within the noise: 4 predicted sigmas. The covariance ignores that
    // neighbouring samples share pixels (about 2 samples per smoothing width), hence x sqrt(2).
    EXPECT_LT(e.translation_mm, 4.0 * std::sqrt(2.0) * sigma.translation_mm);
    EXPECT_LT(e.rotation_deg, 4.0 * std::sqrt(2.0) * sigma.rotation_deg);
  }
}

TEST(RefinePoseStereo, BeatsMonoInDepth) {
  const TestScene scene = MakeTestScene(ExactScene());
  const ContourProjector projector(DemoCad());
  const EdgeImage left(scene.left);
  const EdgeImage right(scene.right);
  double mono_depth = 0.0, stereo_depth = 0.0;
  for (int variant = 0; variant < 3; ++variant) {
    const Pose start = Perturbed(scene.left_from_object, 1.0, 1.0, variant);
    const RefinedPose mono = RefinePose(projector, scene.left_camera, left, start);
    // The CAD model itself is drawn: its edges are exact, so no edge deviations are estimated
    // (they cost about 0.03 mm of depth here; the real part needs them, see below).
    RefineOptions exact;
    exact.edge_deviation_mm = 0.0;
    const RefinedPose stereo =
        RefinePoseStereo(projector, scene.rig, left, right, start, std::nullopt, exact);
    const PoseError em = ErrorOf(mono.camera_from_object, scene.left_from_object);
    const PoseError es = ErrorOf(stereo.camera_from_object, scene.left_from_object);
    const PredictedSigma sm = Predicted(mono);
    const PredictedSigma ss = Predicted(stereo);
    std::printf(
        "[ measured ] variant %d: mono depth error %.4f mm (sigma %.4f), stereo depth error "
        "%.4f mm (sigma %.4f); stereo error %.4f mm %.4f deg, %d it, support L %.3f R %.3f, "
        "residual L %.3f R %.3f px\n",
        variant, em.depth_mm, sm.depth_mm, es.depth_mm, ss.depth_mm, es.translation_mm,
        es.rotation_deg, stereo.iterations, stereo.support_left, stereo.support_right,
        stereo.residual_left_px, stereo.residual_right_px);
    EXPECT_TRUE(stereo.converged);
    EXPECT_GT(stereo.support_left, 0.9);
    EXPECT_GT(stereo.support_right, 0.9);
    EXPECT_EQ(stereo.samples, static_cast<int>(std::lround(stereo.supported /
                                                           std::max(stereo.edge_support, 1e-9))));
    EXPECT_LT(ss.depth_mm, 0.7 * sm.depth_mm);  // the baseline adds depth information
    EXPECT_LT(es.translation_mm, 4.0 * std::sqrt(2.0) * ss.translation_mm);
    EXPECT_LT(es.rotation_deg, 4.0 * std::sqrt(2.0) * ss.rotation_deg);
    mono_depth += em.depth_mm;
    stereo_depth += es.depth_mm;
  }
  EXPECT_LT(stereo_depth, mono_depth);
}

TEST(RefinePoseStereo, HoleRimTermKeepsThePose) {
  const TestScene scene = MakeTestScene(ExactScene());
  const ContourProjector projector(DemoCad());
  const EdgeImage left(scene.left);
  const EdgeImage right(scene.right);
  // The rim seen sharply is the chamfer's lower edge: Ø 7 mm, 1 mm below the top face. Its
  // image points stand in for the fitted ellipse's edge points: edge points within 1 px of the
  // projected circle.
  HoleObservation hole;
  hole.centre_object_m = Eigen::Vector3d(0.0, 0.0, -0.001);
  hole.radius_m = 0.0035;
  const auto rim_points = [&](const EdgeImage& edges, const CameraModel& camera,
                              const Pose& camera_from_object) {
    std::vector<Eigen::Vector2d> rim;
    std::vector<Eigen::Vector2d> circle;
    for (int i = 0; i < 360; ++i) {
      const double a = i * M_PI / 180.0;
      circle.push_back(*camera.Project(
          camera_from_object *
          (hole.centre_object_m + hole.radius_m * Eigen::Vector3d(std::cos(a), std::sin(a), 0))));
    }
    for (const EdgePoint& p : edges.points()) {
      double nearest = 1e9;
      for (const auto& c : circle) nearest = std::min(nearest, (c - p.pixel).norm());
      if (nearest < 1.0) rim.push_back(p.pixel);
    }
    return rim;
  };
  hole.rim_left_px = rim_points(left, scene.left_camera, scene.left_from_object);
  hole.rim_right_px =
      rim_points(right, scene.right_camera, scene.rig.right_from_left() * scene.left_from_object);
  ASSERT_GT(hole.rim_left_px.size(), 25u);
  ASSERT_GT(hole.rim_right_px.size(), 25u);
  const Pose start = Perturbed(scene.left_from_object, 1.0, 1.0, 0);
  const RefinedPose with_hole = RefinePoseStereo(projector, scene.rig, left, right, start, hole);
  const RefinedPose without = RefinePoseStereo(projector, scene.rig, left, right, start);
  const PoseError e = ErrorOf(with_hole.camera_from_object, scene.left_from_object);
  const PoseError e0 = ErrorOf(without.camera_from_object, scene.left_from_object);
  const PredictedSigma sigma = Predicted(with_hole);
  std::printf(
      "[ measured ] stereo + hole rim (%zu + %zu points): error %.4f mm %.4f deg (without "
      "%.4f mm %.4f deg), predicted sigma %.4f mm %.4f deg\n",
      hole.rim_left_px.size(), hole.rim_right_px.size(), e.translation_mm, e.rotation_deg,
      e0.translation_mm, e0.rotation_deg, sigma.translation_mm, sigma.rotation_deg);
  EXPECT_TRUE(with_hole.converged);
  EXPECT_LT(e.translation_mm, 4.0 * std::sqrt(2.0) * sigma.translation_mm);
  EXPECT_LT(e.rotation_deg, 4.0 * std::sqrt(2.0) * sigma.rotation_deg);
  // The rim points take part: the optimum moves.
  EXPECT_GT(Difference(with_hole.camera_from_object, without.camera_from_object).translation_m,
            1e-7);
  // A rim of the wrong size (the top edge, 1 mm = 2.8 px larger): its points are outside the
  // outlier gate, so the result is the contour-only one.
  HoleObservation wrong = hole;
  wrong.radius_m = 0.0045;
  wrong.centre_object_m.z() = 0.0;
  const RefinedPose gated = RefinePoseStereo(projector, scene.rig, left, right, start, wrong);
  EXPECT_LT(Difference(gated.camera_from_object, without.camera_from_object).translation_m, 1e-6);
}

// The "real part" (rounded top edges r = 0.8 mm, outline +0.05 mm) rendered with shadows,
// defocus and noise, the algorithm given the CAD model. The pose should stay within the model
// mismatch (0.8 mm, 0.8 mm / 50 mm ~ 0.9°). The rounding darkens the top face's rim, so the
// outline's image edges lie 0.3-1.0 px inside the sharp CAD contour, by an amount that depends
// on the edge's side (the light) but is about the same in both cameras (DiagnoseRealPart-
// Residuals). Mono cannot tell that from depth (2.3 mm 0.7° here); stereo estimates one rounding
// per straight edge line with the pose (RefineOptions::edge_deviation_mm; without it 1.37 mm
// 1.02°, with it 0.54 mm 0.13° at 1280 x 1024, the rest mostly depth: cast shadows, see
// TestSceneOptions::shadows).
TEST(RefinePose, RealPartStaysWithinItsDeviationFromTheCad) {
  TestSceneOptions o = ExactScene();
  o.draw_cad = false;
  o.shadows = true;
  o.defocus = true;
  const TestScene scene = MakeTestScene(o);
  const ContourProjector projector(DemoCad());
  const EdgeImage left(scene.left);
  const EdgeImage right(scene.right);
  const Pose start = Perturbed(scene.left_from_object, 1.0, 1.0, 1);
  const RefinedPose mono = RefinePose(projector, scene.left_camera, left, start);
  const RefinedPose stereo = RefinePoseStereo(projector, scene.rig, left, right, start);
  const PoseError em = ErrorOf(mono.camera_from_object, scene.left_from_object);
  const PoseError es = ErrorOf(stereo.camera_from_object, scene.left_from_object);
  std::printf(
      "[ measured ] real part: mono %.4f mm %.4f deg (support %.3f, residual %.3f px), stereo "
      "%.4f mm %.4f deg (support %.3f / %.3f, residual %.3f px)\n",
      em.translation_mm, em.rotation_deg, mono.edge_support, mono.residual_px, es.translation_mm,
      es.rotation_deg, stereo.support_left, stereo.support_right, stereo.residual_px);
  EXPECT_TRUE(mono.converged);
  EXPECT_TRUE(stereo.converged);
  EXPECT_LT(es.translation_mm, 0.8);
  EXPECT_LT(es.rotation_deg, 0.9);
  EXPECT_LT(em.translation_mm, 0.8 * 3.0);  // mono: depth is weakly observed
  EXPECT_LT(em.rotation_deg, 0.9);
}

// Diagnosis (run with --gtest_also_run_disabled_tests): signed edge residuals at the true pose
// of the real part, per mesh edge, positive = the image edge lies outside the projected CAD
// contour (away from the part's projected centre).
TEST(RefinePose, DISABLED_DiagnoseRealPartResiduals) {
  for (int real = 0; real < 2; ++real) {
    TestSceneOptions o = ExactScene();
    o.draw_cad = real == 0;
    o.shadows = std::getenv("DIAG_SHADOWS") != nullptr;
    const TestScene scene = MakeTestScene(o);
    const ContourProjector projector(DemoCad());
    for (int v = 0; v < 2; ++v) {
      const EdgeImage edges(v == 0 ? scene.left : scene.right);
      const CameraModel& cam = v == 0 ? scene.left_camera : scene.right_camera;
      const Pose pose =
          v == 0 ? scene.left_from_object : scene.rig.right_from_left() * scene.left_from_object;
      const auto samples = projector.Samples(cam, pose, 2.0);
      Eigen::Vector2d centre = Eigen::Vector2d::Zero();
      for (const auto& s : samples) centre += s.pixel;
      centre /= double(samples.size());
      struct Acc {
        double sum = 0;
        int n = 0;
        int total = 0;
        Eigen::Vector3d mid = Eigen::Vector3d::Zero();
        int kind = 0;
      };
      std::map<int, Acc> per;
      for (const auto& s : samples) {
        Acc& a = per[s.edge];
        a.total++;
        a.mid += s.point_object_m;
        a.kind = s.kind == ContourKind::kSilhouette;
        const auto e = edges.SearchAlong(s.pixel, s.normal, 3.0, 30.0 * M_PI / 180.0);
        if (!e) continue;
        Eigen::Vector2d out = s.normal;
        if (out.dot(s.pixel - centre) < 0) out = -out;
        a.sum += out.dot(e->pixel - s.pixel);
        a.n++;
      }
      std::printf("=== %s, %s camera\n", real ? "REAL" : "CAD", v ? "right" : "left");
      for (auto& [edge, a] : per) {
        if (a.total < 4) continue;
        const Eigen::Vector3d m = 1e3 * a.mid / a.total;
        std::printf("edge %5d %s mid (%7.2f %7.2f %7.2f) mm  n %3d/%3d  mean %+.3f px\n", edge,
                    a.kind ? "sil" : "fea", m.x(), m.y(), m.z(), a.n, a.total,
                    a.n ? a.sum / a.n : 0.0);
      }
    }
  }
}

// Measurement (run with --gtest_also_run_disabled_tests): the stereo refinement on the real part
// started at the true pose and perturbed, with and without the edge-group deviations.
TEST(RefinePoseStereo, DISABLED_MeasureRealPart) {
  TestSceneOptions o = ExactScene();
  o.draw_cad = std::getenv("MEASURE_CAD") != nullptr;
  o.shadows = std::getenv("MEASURE_NO_SHADOWS") == nullptr;
  o.defocus = std::getenv("MEASURE_NO_DEFOCUS") == nullptr;
  if (std::getenv("MEASURE_FULL")) {
    o.width_px = 2560;
    o.height_px = 2048;
  }
  const TestScene scene = MakeTestScene(o);
  const ContourProjector projector(DemoCad());
  const EdgeImage left(scene.left);
  const EdgeImage right(scene.right);
  for (double sigma : {0.0, 0.5}) {
    RefineOptions options;
    options.edge_deviation_mm = sigma;
    for (int variant = -1; variant < 3; ++variant) {
      const Pose start = variant < 0 ? scene.left_from_object
                                     : Perturbed(scene.left_from_object, 1.0, 1.0, variant);
      const RefinedPose r =
          RefinePoseStereo(projector, scene.rig, left, right, start, std::nullopt, options);
      const PoseError e = ErrorOf(r.camera_from_object, scene.left_from_object);
      std::printf(
          "[ measured ] sigma %.1f start %d: %.4f mm %.4f deg depth %.4f, conv %d, res %.3f px, "
          "deviations",
          sigma, variant, e.translation_mm, e.rotation_deg, e.depth_mm, r.converged, r.residual_px);
      for (const auto& [g, d] : r.edge_deviations) std::printf(" %d:%.3f", g, d * 1e3);
      std::printf("\n");
    }
  }
}

TEST(RefinePose, FarOffPoseOrEmptyImageIsNotConverged) {
  TestSceneOptions o;
  o.noise = true;
  o.patterns = true;  // markers and plate: edges to be wrongly attracted to
  const TestScene scene = MakeTestScene(o);
  const ContourProjector projector(DemoCad());
  const EdgeImage edges(scene.left);
  // 25 mm and 20° off: far outside the correspondence search range.
  const RefinedPose far = RefinePose(projector, scene.left_camera, edges,
                                     Perturbed(scene.left_from_object, 25.0, 20.0));
  const PoseError e = ErrorOf(far.camera_from_object, scene.left_from_object);
  std::printf("[ measured ] far off: converged %d, support %.3f, error %.2f mm %.2f deg\n",
              far.converged, far.edge_support, e.translation_mm, e.rotation_deg);
  EXPECT_FALSE(far.converged);
  EXPECT_LT(far.edge_support, 0.5);
  // No part in the image.
  TestSceneOptions empty = o;
  empty.draw_part = false;
  const TestScene no_part = MakeTestScene(empty);
  const RefinedPose none =
      RefinePose(projector, no_part.left_camera, EdgeImage(no_part.left), scene.left_from_object);
  std::printf("[ measured ] no part: converged %d, support %.3f\n", none.converged,
              none.edge_support);
  EXPECT_FALSE(none.converged);
  EXPECT_LT(none.edge_support, 0.5);
  const RefinedPose blank = RefinePose(projector, scene.left_camera,
                                       EdgeImage(Image8(scene.left.width, scene.left.height, 90)),
                                       scene.left_from_object);
  EXPECT_FALSE(blank.converged);
  EXPECT_EQ(blank.supported, 0);
  EXPECT_EQ(blank.edge_support, 0.0);
  EXPECT_EQ(blank.iterations, 0);
}

}  // namespace
}  // namespace waymark::detection
