// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/detection/contours.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "engine/core/errors.h"
#include "engine/detection/edge_image.h"
#include "engine/detection/refinement_test_scene.h"

namespace waymark::detection {
namespace {

using testing::MakeTestScene;
using testing::TestScene;
using testing::TestSceneOptions;

cad::Mesh DemoCad() { return cad::MakeDemoPart(cad::DemoCadPartOptions()); }

// Every triangle with its own three vertices (as an STL file gives them).
cad::Mesh Unwelded(const cad::Mesh& mesh) {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<cad::Triangle> triangles;
  for (const cad::Triangle& t : mesh.triangles()) {
    const auto base = static_cast<std::uint32_t>(vertices.size());
    vertices.push_back(mesh.vertices()[t.a]);
    vertices.push_back(mesh.vertices()[t.b]);
    vertices.push_back(mesh.vertices()[t.c]);
    triangles.push_back({base, base + 1, base + 2});
  }
  return cad::Mesh(std::move(vertices), std::move(triangles));
}

struct EdgeDistances {
  double mean_abs_px = 0.0;
  double support = 0.0;
  int samples = 0;
};

// Distance along the normal from each projected sample to the nearest subpixel image edge.
EdgeDistances DistancesToImageEdges(const std::vector<ContourSample>& samples,
                                    const EdgeImage& edges, double max_distance_px) {
  EdgeDistances d;
  int found = 0;
  for (const ContourSample& s : samples) {
    const auto e = edges.SearchAlong(s.pixel, s.normal, max_distance_px, 30.0 * M_PI / 180.0);
    if (!e) continue;
    d.mean_abs_px += std::abs((e->pixel - s.pixel).dot(s.normal));
    ++found;
  }
  d.samples = static_cast<int>(samples.size());
  d.mean_abs_px = found > 0 ? d.mean_abs_px / found : 1e9;
  d.support = samples.empty() ? 0.0 : static_cast<double>(found) / samples.size();
  return d;
}

TEST(ContourOptions, BadOptionsAreRefusedWithEveryProblem) {
  ContourOptions bad;
  bad.feature_angle_deg = 0.0;
  bad.sample_step_px = -1.0;
  bad.occlusion_epsilon_m = 0.0;
  const auto problems = bad.Validate();
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_NE(problems[0].find("feature_angle_deg"), std::string::npos);
  EXPECT_NE(problems[1].find("sample_step_px"), std::string::npos);
  EXPECT_NE(problems[2].find("occlusion_epsilon_m"), std::string::npos);
  EXPECT_TRUE(ContourOptions{}.Validate().empty());
  EXPECT_THROW(ContourProjector(DemoCad(), bad), BadInput);
  EXPECT_THROW(ContourProjector(cad::Mesh()), std::invalid_argument);
}

TEST(ContourProjector, ProjectedContoursLieOnTheRenderedEdges) {
  // The CAD model itself drawn, noiseless and in focus: the projected contours must coincide
  // with the image's subpixel edges up to the edge extractor's own bias.
  TestSceneOptions o;
  o.width_px = 1280;
  o.height_px = 1024;
  const TestScene scene = MakeTestScene(o);
  const ContourProjector projector(DemoCad());
  const auto samples = projector.Samples(scene.left_camera, scene.left_from_object, 1.0);
  ASSERT_GT(samples.size(), 500u);
  EdgeOptions edge_options;
  edge_options.min_amplitude = 4.0;
  const EdgeImage edges(scene.left, edge_options);
  const EdgeDistances d = DistancesToImageEdges(samples, edges, 2.0);
  std::printf("[ measured ] 1280x1024, CAD drawn: %d samples, support %.3f, mean |d| %.3f px\n",
              d.samples, d.support, d.mean_abs_px);
  EXPECT_GT(d.support, 0.85);
  EXPECT_LT(d.mean_abs_px, 0.3);
  // The same at a 1 px wrong pose is clearly off: the check can fail.
  const Pose shifted =
      Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.4e-3, 0.0, 0.0)) * scene.left_from_object;
  const EdgeDistances off =
      DistancesToImageEdges(projector.Samples(scene.left_camera, shifted, 1.0), edges, 2.0);
  EXPECT_GT(off.mean_abs_px, 0.3);
}

TEST(ContourProjector, HiddenEdgesAreNotReturned) {
  // Tilted 35° about the part's y axis: the hole's bottom rim and the block's far bottom edges
  // are behind the material.
  TestSceneOptions o;
  o.tilt_deg = 35.0;
  const TestScene scene = MakeTestScene(o);
  const cad::DemoPartOptions part = cad::DemoCadPartOptions();
  const double bottom_z = -part.thickness_mm * 1e-3;
  const double max_x = (part.length_mm - part.hole_x_mm) * 1e-3;
  const double cut_start_x = max_x - part.corner_cut_mm * 1e-3;
  const auto count = [&](const std::vector<ContourSample>& samples, int* bottom_far,
                         int* bottom_near, int* hole_deep) {
    *bottom_far = *bottom_near = *hole_deep = 0;
    for (const ContourSample& s : samples) {
      const Eigen::Vector3d& p = s.point_object_m;
      if (std::abs(p.z() - bottom_z) < 1e-6 && p.head<2>().norm() > 0.005) {
        // Seen from +x: only the bottom edges of the +x face and of the corner cut are visible.
        (p.x() >= cut_start_x - 1e-6 ? *bottom_near : *bottom_far) += 1;
      }
      if (p.z() < -1.1e-3 && p.head<2>().norm() < 0.005) ++*hole_deep;
    }
  };
  ContourOptions all;
  all.remove_hidden = false;
  int far = 0, near = 0, deep = 0;
  count(ContourProjector(DemoCad(), all).Samples(scene.left_camera, scene.left_from_object), &far,
        &near, &deep);
  // Without hidden-line removal the hole's bottom rim is there: the check below can fail.
  EXPECT_GT(deep, 10);
  const ContourProjector projector(DemoCad());
  const auto samples = projector.Samples(scene.left_camera, scene.left_from_object);
  count(samples, &far, &near, &deep);
  std::printf("[ measured ] tilted 35 deg: %zu samples, bottom near %d / far %d, hole deep %d\n",
              samples.size(), near, far, deep);
  EXPECT_EQ(deep, 0);
  EXPECT_EQ(far, 0);
  EXPECT_GT(near, 50);  // the visible bottom edge is kept
  // What is returned is on the image's edges (the CAD drawn).
  EdgeOptions edge_options;
  edge_options.min_amplitude = 4.0;
  const EdgeDistances d = DistancesToImageEdges(samples, EdgeImage(scene.left, edge_options), 2.0);
  std::printf("[ measured ] tilted 35 deg, 640x512: support %.3f, mean |d| %.3f px\n", d.support,
              d.mean_abs_px);
  EXPECT_GT(d.support, 0.85);
  EXPECT_LT(d.mean_abs_px, 0.3);
}

TEST(ContourProjector, UnweldedMeshGivesTheSameContours) {
  const TestScene scene = MakeTestScene();
  const auto welded =
      ContourProjector(DemoCad()).Samples(scene.left_camera, scene.left_from_object);
  const auto unwelded =
      ContourProjector(Unwelded(DemoCad())).Samples(scene.left_camera, scene.left_from_object);
  ASSERT_GT(welded.size(), 100u);
  ASSERT_EQ(welded.size(), unwelded.size());
  for (std::size_t i = 0; i < welded.size(); i += 17) {
    EXPECT_LT((welded[i].pixel - unwelded[i].pixel).norm(), 1e-9);
  }
}

TEST(ContourProjector, PolylinesJoinTheSamplesOfChainedEdges) {
  const TestScene scene = MakeTestScene();
  ContourOptions options;
  options.sample_step_px = 1.0;
  const ContourProjector projector(DemoCad(), options);
  const auto polylines = projector.Project(scene.left_camera, scene.left_from_object);
  const auto samples = projector.Samples(scene.left_camera, scene.left_from_object);
  std::size_t points = 0;
  int edges_seen = 0;
  {
    std::vector<int> edges;
    for (const auto& s : samples) edges.push_back(s.edge);
    std::sort(edges.begin(), edges.end());
    edges_seen = static_cast<int>(std::unique(edges.begin(), edges.end()) - edges.begin());
  }
  for (const auto& p : polylines) {
    ASSERT_GE(p.points_px.size(), 2u);
    points += p.points_px.size();
    // Consecutive points are about one sample step apart (no jumps across the image).
    for (std::size_t i = 1; i < p.points_px.size(); ++i) {
      EXPECT_LT((p.points_px[i] - p.points_px[i - 1]).norm(), 1.5);
    }
  }
  std::printf("[ measured ] %zu polylines (%zu points) from %d visible edges\n", polylines.size(),
              points, edges_seen);
  // The hole rims (64 edges each) and the outline chain: far fewer polylines than edges.
  EXPECT_GT(edges_seen, 100);
  EXPECT_LT(static_cast<int>(polylines.size()), edges_seen / 4);
  // Every polyline point is on the contour: near a sample.
  for (const auto& p : polylines) {
    for (std::size_t i = 0; i < p.points_px.size(); i += 5) {
      double nearest = 1e9;
      for (const auto& s : samples) nearest = std::min(nearest, (s.pixel - p.points_px[i]).norm());
      EXPECT_LT(nearest, 1.0);
    }
  }
}

}  // namespace
}  // namespace waymark::detection
