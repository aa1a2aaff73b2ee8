// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/detection/pose_refinement.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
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

TEST(RefinePose, ConvergesFromAPerturbedPoseToTheTruePose) {
  // The CAD model drawn with sensor noise, 640 x 512 (f = 625 px). Start 1 mm and 1° off.
  TestSceneOptions o;
  o.noise = true;
  const TestScene scene = MakeTestScene(o);
  const ContourProjector projector(DemoCad());
  const EdgeImage edges(scene.left);
  for (int variant = 0; variant < 3; ++variant) {
    const Pose start = Perturbed(scene.left_from_object, 1.0, 1.0, variant);
    const RefinedPose r = RefinePose(projector, scene.left_camera, edges, start);
    const PoseError e = ErrorOf(r.camera_from_object, scene.left_from_object);
    const Eigen::Vector<double, 6> sigma = r.covariance.diagonal().cwiseSqrt();
    std::printf(
        "[ measured ] mono 640x512 variant %d: %d it, converged %d, support %.3f (%d/%d), "
        "residual %.3f px, error %.4f mm %.4f deg (depth %.4f mm); sigma t %.4f %.4f %.4f mm, "
        "r %.4f deg\n",
        variant, r.iterations, r.converged, r.edge_support, r.supported, r.samples, r.residual_px,
        e.translation_mm, e.rotation_deg, e.depth_mm, sigma[3] * 1e3, sigma[4] * 1e3,
        sigma[5] * 1e3, sigma.head<3>().norm() * 180.0 / M_PI);
    EXPECT_TRUE(r.converged);
    EXPECT_GT(r.edge_support, 0.8);
    EXPECT_LT(r.residual_px, 0.5);
    EXPECT_EQ(r.residual_left_px, r.residual_px);
    EXPECT_EQ(r.support_right, 0.0);
    EXPECT_LT(e.translation_mm, 0.2);
    EXPECT_LT(e.rotation_deg, 0.1);
  }
}

TEST(RefinePoseStereo, BeatsMonoInDepth) {
  TestSceneOptions o;
  o.noise = true;
  const TestScene scene = MakeTestScene(o);
  const ContourProjector projector(DemoCad());
  const EdgeImage left(scene.left);
  const EdgeImage right(scene.right);
  double mono_depth = 0.0, stereo_depth = 0.0;
  for (int variant = 0; variant < 3; ++variant) {
    const Pose start = Perturbed(scene.left_from_object, 1.0, 1.0, variant);
    const RefinedPose mono = RefinePose(projector, scene.left_camera, left, start);
    const RefinedPose stereo = RefinePoseStereo(projector, scene.rig, left, right, start);
    const PoseError em = ErrorOf(mono.camera_from_object, scene.left_from_object);
    const PoseError es = ErrorOf(stereo.camera_from_object, scene.left_from_object);
    std::printf(
        "[ measured ] variant %d: mono depth %.4f mm (sigma %.4f), stereo depth %.4f mm (sigma "
        "%.4f), stereo %.4f mm %.4f deg, support L %.3f R %.3f, residual L %.3f R %.3f px\n",
        variant, em.depth_mm, std::sqrt(mono.covariance(5, 5)) * 1e3, es.depth_mm,
        std::sqrt(stereo.covariance(5, 5)) * 1e3, es.translation_mm, es.rotation_deg,
        stereo.support_left, stereo.support_right, stereo.residual_left_px,
        stereo.residual_right_px);
    EXPECT_TRUE(stereo.converged);
    EXPECT_GT(stereo.support_right, 0.8);
    EXPECT_LT(stereo.covariance(5, 5), mono.covariance(5, 5));
    mono_depth += em.depth_mm;
    stereo_depth += es.depth_mm;
  }
  EXPECT_LT(stereo_depth, mono_depth);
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
  EXPECT_FALSE(far.converged && e.translation_mm > 1.0);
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
}

}  // namespace
}  // namespace waymark::detection
namespace waymark::detection {
TEST(RefineDebug, FromTruth) {
  for (int w : {640, 1280}) {
    const bool noise = true;
    TestSceneOptions o;
    o.width_px = w;
    o.height_px = w * 4 / 5;
    o.noise = noise;
    const TestScene scene = MakeTestScene(o);
    const ContourProjector projector(DemoCad());
    const EdgeImage edges(scene.left);
    for (int it : {1, 2, 3, 5, 10}) {
      RefineOptions ro;
      ro.max_iterations = it;
      const RefinedPose r =
          RefinePose(projector, scene.left_camera, edges, scene.left_from_object, ro);
      const PoseError e = ErrorOf(r.camera_from_object, scene.left_from_object);
      std::printf("noise %d it %d: support %.3f residual %.3f err %.4f mm %.4f deg\n", noise, it,
                  r.edge_support, r.residual_px, e.translation_mm, e.rotation_deg);
    }
  }
}
}  // namespace waymark::detection
namespace waymark::detection {
TEST(RefineDebug, ResidualsAtTruth) {
  TestSceneOptions o;
  o.width_px = 1280;
  o.height_px = 1024;
  o.noise = true;
  const TestScene scene = MakeTestScene(o);
  const ContourProjector projector(DemoCad());
  const EdgeImage edges(scene.left);
  const auto samples = projector.Samples(scene.left_camera, scene.left_from_object, 2.0);
  int hist[8] = {0};
  for (const auto& s : samples) {
    const auto e = edges.SearchAlong(s.pixel, s.normal, 6.0, 30 * M_PI / 180);
    if (!e) continue;
    const double d = std::abs((e->pixel - s.pixel).dot(s.normal));
    hist[std::min(7, int(d / 0.5))]++;
    if (d > 1.0 && std::getenv("FAR"))
      std::printf("far: p (%.1f %.1f) obj (%.4f %.4f %.4f) d %.2f kind %d\n", s.pixel.x(),
                  s.pixel.y(), s.point_object_m.x(), s.point_object_m.y(), s.point_object_m.z(), d,
                  int(s.kind));
  }
  for (int i = 0; i < 8; ++i) std::printf("hist %.1f: %d\n", i * 0.5, hist[i]);
}
}  // namespace waymark::detection
namespace waymark::detection {
TEST(RefineDebug, Groups) {
  TestSceneOptions o;
  o.width_px = 1280;
  o.height_px = 1024;
  const TestScene scene = MakeTestScene(o);
  const ContourProjector projector(DemoCad());
  EdgeOptions eo;
  eo.min_amplitude = 4;
  const EdgeImage edges(scene.left, eo);
  const auto samples = projector.Samples(scene.left_camera, scene.left_from_object, 1.0);
  std::map<std::string, std::vector<double>> g;
  for (const auto& s : samples) {
    const auto e = edges.SearchAlong(s.pixel, s.normal, 2.0, 30 * M_PI / 180);
    const auto& p = s.point_object_m;
    std::string name =
        p.head<2>().norm() < 0.006
            ? "hole"
            : (std::abs(p.z()) < 1e-6 ? "top"
                                      : (std::abs(p.z() + 0.02) < 1e-6 ? "bottom" : "vertical"));
    name += s.kind == ContourKind::kSilhouette ? "-sil" : "-feat";
    if (!e) {
      g[name + "-missing"].push_back(0);
      continue;
    }
    static int shown = 0;
    if (name == "bottom-sil" && shown++ % 40 == 0) {
      std::printf("sample (%.2f %.2f) n (%.2f %.2f) edge (%.2f %.2f) obj (%.4f %.4f)\n",
                  s.pixel.x(), s.pixel.y(), s.normal.x(), s.normal.y(), e->pixel.x(), e->pixel.y(),
                  p.x(), p.y());
      const bool horiz = std::abs(s.normal.x()) > std::abs(s.normal.y());
      for (int k = -5; k <= 5; ++k) {
        const int x = int(std::lround(s.pixel.x())) + (horiz ? k : 0);
        const int y = int(std::lround(s.pixel.y())) + (horiz ? 0 : k);
        std::printf("  %s=%d: %d\n", horiz ? "x" : "y", horiz ? x : y, scene.left.at(x, y));
      }
    }
    // signed along the direction of the image gradient (dark->bright)
    const double d = (e->pixel - s.pixel).dot(e->direction);
    g[name].push_back(d);
  }
  for (auto& [k, v] : g) {
    double m = 0, a = 0;
    for (double x : v) {
      m += x;
      a += std::abs(x);
    }
    std::printf("%-22s n %4zu mean %+.3f mean|d| %.3f\n", k.c_str(), v.size(), m / v.size(),
                a / v.size());
  }
}
}  // namespace waymark::detection
