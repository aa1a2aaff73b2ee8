// SPDX-License-Identifier: GPL-3.0-or-later
// The demo workstation agrees with itself (issue 12): what the simulated cameras render, what
// the summary describes (app::LoadDemoWorkstation, the text of `waymark-cli demo` and the
// Workstations page) and what the 3D view shows (gui::BuildDemoCellSnapshot) are the same FPM
// markers 5-8 at the same poses. The demo scenario is rendered at 1280 x 1024 (half the thesis
// sensor; the sub-marker discs are still ~45 px, above the FPM detector's proportional lower
// bound) and searched with the FPM detector.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <set>
#include <stdexcept>

#include "app/common/demo_devices.h"
#include "app/common/demo_workstation.h"
#include "app/common/resources.h"
#include "app/gui/demo_cell_scene.h"
#include "engine/markers/fpm_detector.h"
#include "engine/pattern/fpm_pattern.h"
#include "engine/sim/simulated_camera_pair.h"

namespace waymark {
namespace {

constexpr int kWidthPx = 1280;  // half the thesis sensor
constexpr int kHeightPx = 1024;

// Accuracy of the FPM detector's sub-marker centres (saddle point, Eq. 75): fpm_detector_test
// holds it to 0.08 px on rasterised markers with 2 DN noise. The render adds defocus (under one
// pixel inside the depth of field, Eq. 12), Poisson noise and the renderer's edge sampling; this
// test measures the error against the renderer's as-built features (MEASURED line: 0.044 px at
// 1280 x 1024) and holds it to the same bound.
constexpr double kDetectorAccuracyPx = 0.08;

app::DemoWorkstation Demo() {
  return app::LoadDemoWorkstation(app::ResourceDirectory() / "demo" / "workstation.json");
}

markers::FpmDetector DetectorFor(double marker_size_mm, int width_px) {
  markers::FpmDetectorOptions o;
  o.marker_size_m = marker_size_mm / 1000.0;
  // The default 40 px lower bound is for the full 2560 px sensor; kept in proportion (as the
  // marker experiments do).
  o.min_submarker_diameter_px *= width_px / 2560.0;
  o.max_submarker_diameter_px *= width_px / 2560.0;
  return markers::FpmDetector(o);
}

// The rendered pair of the demo, with its ground truth (through the one place that builds the
// demo's devices).
struct RenderedDemo {
  FramePair frames;
  sim::GroundTruth truth;
  double print_tolerance_mm = 0.0;  // ± between two features of a marker, as the scenario prints
};

RenderedDemo Render(const app::DemoWorkstation& ws) {
  app::DemoCameraOptions options;
  options.width_px = kWidthPx;
  options.height_px = kHeightPx;
  const std::shared_ptr<CameraPair> pair = app::MakeDemoCameraPair(ws, options);
  auto* simulated = dynamic_cast<sim::SimulatedCameraPair*>(pair.get());
  if (simulated == nullptr) throw std::logic_error("the demo camera pair is not the simulator");
  pair->Open();
  RenderedDemo rendered;
  rendered.frames = pair->Grab();
  rendered.truth = simulated->Truth();
  for (const auto& p : simulated->scenario().workstation.patterns) {
    if (p.kind == sim::PatternKind::kFpm) {
      rendered.print_tolerance_mm = std::max(rendered.print_tolerance_mm, p.marker_tolerance_mm);
    }
  }
  return rendered;
}

const RenderedDemo& SharedRender() {
  static const RenderedDemo rendered = Render(Demo());
  return rendered;
}

const sim::PlaneTruth* FindPlane(const sim::GroundTruth& truth, const std::string& name) {
  for (const auto& plane : truth.planes) {
    if (plane.name == name) return &plane;
  }
  return nullptr;
}

TEST(DemoLayout, DescriptionIsTheRenderedScenario) {
  const app::DemoWorkstation ws = Demo();
  const sim::GroundTruth& truth = SharedRender().truth;
  ASSERT_EQ(ws.markers.size(), 4u);
  for (std::size_t i = 0; i < ws.markers.size(); ++i) {
    const app::DemoMarker& m = ws.markers[i];
    EXPECT_EQ(m.type, "fpm");
    EXPECT_EQ(m.id, static_cast<int>(5 + i));
    const sim::PlaneTruth* plane = FindPlane(truth, m.name);
    ASSERT_NE(plane, nullptr) << m.name;
    EXPECT_LT(
        (plane->world_from_plane.isometry().matrix() - m.world_from_marker.isometry().matrix())
            .norm(),
        1e-12)
        << m.name;
    ASSERT_EQ(plane->features.size(), 5u) << m.name;  // FPM: four corner sub-markers + the id
  }
  ASSERT_EQ(truth.parts.size(), 1u);
  EXPECT_LT((truth.parts[0].world_from_object.isometry().matrix() -
             ws.world_from_part.isometry().matrix())
                .norm(),
            1e-12);
}

// Markers 5-8 are found in both rendered images, every sub-marker where the description puts it.
TEST(DemoLayout, RenderedImagesShowFpmMarkers5To8WhereDescribed) {
  const app::DemoWorkstation ws = Demo();
  const RenderedDemo& rendered = SharedRender();
  const markers::FpmDetector detector = DetectorFor(ws.markers.at(0).size_mm, kWidthPx);
  double worst_vs_truth_px = 0.0;
  double worst_vs_described_px = 0.0;
  for (int side = 0; side < 2; ++side) {
    const Image8& image = side == 0 ? rendered.frames.left : rendered.frames.right;
    const CameraModel& camera = side == 0 ? rendered.truth.left : rendered.truth.right;
    const Pose camera_from_world =
        (side == 0 ? rendered.truth.world_from_left : rendered.truth.world_from_right).inverse();
    ASSERT_EQ(image.width, kWidthPx);
    const markers::ImageDetections found = detector.Detect(image, camera);
    std::set<int> ids;
    for (const auto& d : found.markers) ids.insert(d.id);
    std::string reasons;
    for (const auto& r : found.rejected) reasons += r.reason + "\n";
    ASSERT_EQ(ids, (std::set<int>{5, 6, 7, 8})) << "side " << side << "\n" << reasons;

    for (const app::DemoMarker& m : ws.markers) {
      const auto d = std::find_if(found.markers.begin(), found.markers.end(),
                                  [&](const markers::Detection2d& x) { return x.id == m.id; });
      const markers::MarkerLayout layout = detector.Layout(m.id);
      const sim::PlaneTruth* plane = FindPlane(rendered.truth, m.name);
      ASSERT_NE(plane, nullptr);
      ASSERT_EQ(d->points_px.size(), layout.points.size());
      for (std::size_t k = 0; k < layout.points.size(); ++k) {
        ASSERT_TRUE(d->points_px[k].has_value())
            << "marker " << m.id << " " << layout.points[k].name;
        const Eigen::Vector2d& seen = *d->points_px[k];
        // Described: the layout point on the marker's pose from the summary (nominal geometry).
        const Eigen::Vector3d described_in_camera =
            camera_from_world *
            (m.world_from_marker * Eigen::Vector3d(layout.points[k].position_m.x(),
                                                   layout.points[k].position_m.y(), 0.0));
        const auto described = camera.Project(described_in_camera);
        ASSERT_TRUE(described.has_value());
        // Rendered: the as-built feature (moved by the print tolerance).
        const auto feature = std::find_if(
            plane->features.begin(), plane->features.end(),
            [&](const sim::FeatureTruth& f) { return f.name == layout.points[k].name; });
        ASSERT_NE(feature, plane->features.end()) << layout.points[k].name;
        const auto as_built = camera.Project(camera_from_world * feature->true_in_world);
        ASSERT_TRUE(as_built.has_value());

        // A feature moves by at most half the ± print tolerance from its nominal place
        // (fpm_scenario_test), which the camera sees at fx / z px per metre.
        const double print_px = 0.5 * rendered.print_tolerance_mm / 1000.0 *
                                camera.intrinsics().fx / described_in_camera.z();
        const double vs_truth = (seen - *as_built).norm();
        const double vs_described = (seen - *described).norm();
        worst_vs_truth_px = std::max(worst_vs_truth_px, vs_truth);
        worst_vs_described_px = std::max(worst_vs_described_px, vs_described);
        EXPECT_LE(vs_truth, kDetectorAccuracyPx)
            << "side " << side << " marker " << m.id << " " << layout.points[k].name;
        EXPECT_LE(vs_described, kDetectorAccuracyPx + print_px)
            << "side " << side << " marker " << m.id << " " << layout.points[k].name << ": seen "
            << seen.transpose() << ", described " << described->transpose();
      }
    }
  }
  std::printf(
      "MEASURED demo layout at %d x %d: FPM centres vs as-built %.3f px, vs described "
      "%.3f px (worst of 40 points)\n",
      kWidthPx, kHeightPx, worst_vs_truth_px, worst_vs_described_px);
}

// The 3D view shows the described markers: ids, sizes, poses, and the FPM pattern of each id as
// its texture (the FPM detector reads the id from the texture itself).
TEST(DemoLayout, View3dShowsTheDescribedFpmMarkers) {
  const app::DemoWorkstation ws = Demo();
  const widgets::view3d::CellSnapshot cell = gui::BuildDemoCellSnapshot(ws);
  ASSERT_EQ(cell.markers.markers.size(), ws.markers.size());
  EXPECT_LT(
      (cell.part.world_from_object.isometry().matrix() - ws.world_from_part.isometry().matrix())
          .norm(),
      1e-12);
  for (std::size_t i = 0; i < ws.markers.size(); ++i) {
    const auto& quad = cell.markers.markers[i];
    const app::DemoMarker& m = ws.markers[i];
    EXPECT_EQ(quad.id, m.id);
    EXPECT_DOUBLE_EQ(quad.size_m, m.size_mm / 1000.0);
    EXPECT_LT((quad.world_from_marker.isometry().matrix() - m.world_from_marker.isometry().matrix())
                  .norm(),
              1e-12)
        << m.id;

    // The texture spans the black square; surround it with the printed quiet zone and detect.
    const int n = gui::kMarkerTexturePx;
    ASSERT_EQ(quad.pattern.width, n);
    ASSERT_EQ(quad.pattern.height, n);
    const int pad = static_cast<int>(pattern::FpmGeometry::kQuietZone * n);
    Image8 sheet(n + 2 * pad, n + 2 * pad, 255);
    for (int row = 0; row < n; ++row) {
      for (int col = 0; col < n; ++col) sheet.at(col + pad, row + pad) = quad.pattern.at(col, row);
    }
    markers::FpmDetectorOptions o;
    o.marker_size_m = quad.size_m;
    o.min_submarker_diameter_px = 0.5 * 2.0 * pattern::FpmGeometry::kDiscRadius * n;
    const markers::FpmDetector detector(o);
    const markers::ImageDetections found = detector.Detect(sheet, CameraModel());
    ASSERT_EQ(found.markers.size(), 1u) << "marker " << m.id << " texture";
    EXPECT_EQ(found.markers[0].id, m.id);
    // Sub-marker centres where the texture convention puts them (row 0 = +y edge, point
    // sampled once per texel: a centre is good to a fraction of a texel).
    const double step = quad.size_m / n;
    const markers::MarkerLayout layout = detector.Layout(m.id);
    for (std::size_t k = 0; k < layout.points.size(); ++k) {
      ASSERT_TRUE(found.markers[0].points_px[k].has_value());
      const Eigen::Vector2d expected(
          pad + (layout.points[k].position_m.x() + quad.size_m / 2.0) / step - 0.5,
          pad + (quad.size_m / 2.0 - layout.points[k].position_m.y()) / step - 0.5);
      EXPECT_LT((*found.markers[0].points_px[k] - expected).norm(), 0.5)
          << "marker " << m.id << " " << layout.points[k].name;
    }
  }
}

}  // namespace
}  // namespace waymark
