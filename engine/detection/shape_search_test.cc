// SPDX-License-Identifier: GPL-3.0-or-later
// FindShapeModel on rendered images of the demo part (320 x 256 and 640 x 512: small, the
// search's logic does not depend on the size) against the simulator's ground truth.
//
// The search is tested on its own here: the test builds its shape model directly from the
// contour projector (views on a narrow sphere patch around "seen from above", a two-level view
// tree), so a search failure cannot hide behind a model-creation problem.

#include "engine/detection/shape_search.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <set>

#include "engine/cad/mesh.h"
#include "engine/core/errors.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace waymark::detection {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Latitude/longitude sampling of the test model, degrees (at level 0 of a 640 px image a step
// of 3° moves the part's outline by about 2 px: the model's view_step_px).
constexpr double kLatStepDeg = 3.0;
constexpr double kLatMinDeg = 75.0;
constexpr double kDistances[] = {0.42, 0.43, 0.44, 0.45, 0.46, 0.47, 0.48};

Pose ViewPose(const Eigen::Vector3d& reference, double lon_deg, double lat_deg, double d) {
  const double lon = lon_deg * kDeg, lat = lat_deg * kDeg;
  const Eigen::Vector3d u(std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon),
                          std::sin(lat));
  const Eigen::Vector3d z = -u;
  const Eigen::Vector3d x(-std::sin(lon), std::cos(lon), 0.0);
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d object_from_camera;
  object_from_camera << x, y, z;
  const Eigen::Vector3d c = reference + d * u;
  const Eigen::Matrix3d r = object_from_camera.transpose();
  return Pose(r, -r * c);
}

// Edge points of one view at each level: the visible contour samples, about one level pixel
// apart, relative to the reference point's projection (the principal point).
std::vector<std::vector<ModelPoint>> ViewLevels(const ContourProjector& projector,
                                                const CameraModel& camera, const Pose& pose,
                                                int levels) {
  std::vector<std::vector<ModelPoint>> out(levels);
  const Eigen::Vector2d c(camera.intrinsics().cx, camera.intrinsics().cy);
  for (int l = 0; l < levels; ++l) {
    const double scale = std::ldexp(1.0, l);
    std::set<std::pair<long, long>> taken;  // one point per level pixel
    for (const ContourSample& s : projector.Samples(camera, pose, 0.5 * scale)) {
      const Eigen::Vector2d p = (s.pixel - c) / scale;
      if (!taken.insert({std::lround(p.x()), std::lround(p.y())}).second) continue;
      out[l].push_back({static_cast<float>(p.x()), static_cast<float>(p.y()),
                        static_cast<float>(s.normal.x()), static_cast<float>(s.normal.y())});
    }
  }
  return out;
}

// A narrow model: latitude 75..90°, all longitudes (seen from above, longitude is nearly an
// in-plane rotation), three distances; leaves grouped by latitude band under two roots.
ShapeModel MakeTestModel(const ContourProjector& projector, const CameraModel& camera,
                         int levels) {
  ShapeModel model;
  model.camera = camera;
  model.options.pyramid_levels = levels;
  model.options.range.latitude_min_deg = kLatMinDeg;
  model.options.range.latitude_max_deg = 90.0;
  model.options.range.longitude_min_deg = -180.0;
  model.options.range.longitude_max_deg = 180.0;
  model.options.range.distance_min_m = kDistances[0];
  model.options.range.distance_max_m = kDistances[6];
  const Eigen::Vector3d lo = projector.mesh().BoundsMin(), hi = projector.mesh().BoundsMax();
  model.reference_object_m = 0.5 * (lo + hi);
  const auto add_view = [&](double lon, double lat, double d, int hierarchy) {
    ShapeView v;
    v.camera_from_object = ViewPose(model.reference_object_m, lon, lat, d);
    v.longitude_deg = lon;
    v.latitude_deg = lat;
    v.distance_m = d;
    v.levels = ViewLevels(projector, camera, v.camera_from_object, levels);
    v.hierarchy_level = hierarchy;
    model.views.push_back(std::move(v));
    return static_cast<int>(model.views.size()) - 1;
  };
  // Roots (hierarchy level 2): latitude bands [75, 84) and [84, 90] at the middle distance;
  // below them (level 1) one view per latitude ring and distance triple; leaves (level 0) all
  // longitudes of the ring at each distance.
  const int root_low = add_view(0.0, 79.5, kDistances[3], 2);
  const int root_high = add_view(0.0, 87.0, kDistances[3], 2);
  model.roots = {root_low, root_high};
  for (double lat = kLatMinDeg; lat <= 90.0 + 1e-9; lat += kLatStepDeg) {
    const int root = lat < 84.0 ? root_low : root_high;
    const int n_lon = std::max(
        1, static_cast<int>(std::ceil(360.0 * std::cos(lat * kDeg) / kLatStepDeg)));
    for (int group = 0; group < 3; ++group) {
      const int mid = add_view(0.0, lat, kDistances[1 + 2 * group], 1);
      model.views[mid].parent = root;
      model.views[root].children.push_back(mid);
      for (int di = 2 * group; di <= 2 * group + 2 && di < 7; ++di) {
        if (group > 0 && di == 2 * group) continue;  // each distance under one group
        for (int k = 0; k < n_lon; ++k) {
          const double lon = -180.0 + (k + 0.5) * 360.0 / n_lon;
          const int leaf = add_view(lon, lat, kDistances[di], 0);
          model.views[leaf].parent = mid;
          model.views[mid].children.push_back(leaf);
        }
      }
    }
  }
  return model;
}

struct Cell {
  sim::Scenario scenario;
  CameraModel camera;        // the true (calibrated) camera
  CameraModel model_camera;  // pinhole, for the model
};

Cell MakeCell(int width) {
  Cell c;
  c.scenario = sim::DefaultScenario();
  sim::SetResolution(c.scenario, width, width * 2048 / 2560);
  c.scenario.render.defocus = false;
  c.camera = c.scenario.rig.left.Model();
  c.model_camera = CameraModel(c.camera.width(), c.camera.height(), c.camera.intrinsics());
  return c;
}

// The demo part at (x, y) mm on the table, turned by yaw degrees.
void PlacePart(sim::Scenario& s, double x_mm, double y_mm, double yaw_deg) {
  Vector6d v;
  v << x_mm, y_mm, 20.0, 0.0, 0.0, yaw_deg;
  s.workstation.parts.at(0).world_from_object = Pose::FromXyzMmEulerDeg(v);
}

Image8 Render(const sim::Scenario& s) {
  const sim::Scene scene = sim::BuildScene(s);
  const sim::Renderer renderer(scene, s.render);
  const sim::RadianceImage radiance =
      renderer.RenderOptics(s.rig.left.Model(), s.rig.left, s.world_from_camera_view);
  return sim::ExposeImage(radiance, s.noise, s.exposure.exposure_us, s.exposure.gain_db,
                          s.exposure.electrons_per_us, s.seed);
}

Pose TruePose(const sim::Scenario& s) {
  return s.world_from_camera_view.inverse() * s.workstation.parts.at(0).world_from_object;
}

class ShapeSearchTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    mesh_ = new cad::Mesh(cad::MakeDemoPart(cad::DemoCadPartOptions()));
    projector_ = new ContourProjector(*mesh_);
    cell_ = new Cell(MakeCell(640));
    if (std::getenv("WAYMARK_TEST_MODEL")) {
      model_ = new ShapeModel(MakeTestModel(*projector_, cell_->model_camera, 3));
    } else {
      ShapeModelOptions o;
      o.range.longitude_min_deg = -180.0;
      o.range.longitude_max_deg = 180.0;
      o.range.latitude_min_deg = 70.0;
      o.range.latitude_max_deg = 90.0;
      o.range.distance_min_m = 0.44;
      o.range.distance_max_m = 0.48;
      o.pyramid_levels = 3;
      o.view_step_px = std::getenv("VSTEP") ? std::atof(std::getenv("VSTEP")) : 4.0;
      o.distance_step_px = 8.0;
      const auto t0 = std::chrono::steady_clock::now();
      model_ = new ShapeModel(CreateShapeModel(*mesh_, "demo-cad", cell_->model_camera, o));
      std::printf("model: %zu views, %zu roots, %zu points, %.2f s\n", model_->views.size(),
                  model_->roots.size(), model_->PointCount(),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  static void TearDownTestSuite() {
    delete model_;
    delete cell_;
    delete projector_;
    delete mesh_;
  }
  static cad::Mesh* mesh_;
  static ContourProjector* projector_;
  static Cell* cell_;
  static ShapeModel* model_;
};
cad::Mesh* ShapeSearchTest::mesh_ = nullptr;
ContourProjector* ShapeSearchTest::projector_ = nullptr;
Cell* ShapeSearchTest::cell_ = nullptr;
ShapeModel* ShapeSearchTest::model_ = nullptr;

SearchOptions Unrefined() {
  SearchOptions o;
  o.refine = false;
  return o;
}

TEST_F(ShapeSearchTest, FindsThePartAtSeveralPlacementsAndRotations) {
  struct Placement {
    double x_mm, y_mm, yaw_deg;
  };
  for (const Placement& p : {Placement{-20.0, -10.0, 10.0}, Placement{-60.0, 10.0, 95.0},
                             Placement{-40.0, -20.0, -150.0}, Placement{40.0, 0.0, 30.0}, Placement{-150.0, 40.0, 0.0}}) {
    sim::Scenario s = cell_->scenario;
    PlacePart(s, p.x_mm, p.y_mm, p.yaw_deg);
    const Image8 image = Render(s);
    const auto matches = FindShapeModel(*model_, *projector_, image, cell_->camera, Unrefined());
    ASSERT_EQ(matches.size(), 1u) << "placement " << p.x_mm << ", " << p.y_mm << ", " << p.yaw_deg;
    const Pose truth = TruePose(s);
    const PoseDifference e = Difference(truth, matches[0].camera_from_object);
    std::printf("placement (%.0f, %.0f, %.0f°): score %.3f, view %d, roll %.1f°, %.1f ms, error %.2f mm "
                "%.2f°\n",
                p.x_mm, p.y_mm, p.yaw_deg, matches[0].score, matches[0].view, matches[0].roll_deg,
                matches[0].search_seconds * 1e3, e.translation_m * 1e3, e.rotation_rad / kDeg);
    const Eigen::AngleAxisd err(truth.rotation().transpose() * matches[0].camera_from_object.rotation());
    const Eigen::Vector3d dir_true = (truth.inverse().translation() - model_->reference_object_m).normalized();
    const Eigen::Vector3d dir_found = (matches[0].camera_from_object.inverse().translation() - model_->reference_object_m).normalized();
    std::printf("  true lon %.1f, found direction lat %.1f lon %.1f\n", std::atan2(dir_true.y(), dir_true.x()) / kDeg,
                std::asin(dir_found.z()) / kDeg, std::atan2(dir_found.y(), dir_found.x()) / kDeg);
    std::printf("  error axis (object) %.2f %.2f %.2f, true view lat %.1f, matched lat %.1f lon %.1f d %.3f, true d %.3f\n",
                err.axis().x(), err.axis().y(), err.axis().z(),
                std::asin((truth.inverse().translation() - model_->reference_object_m).normalized().z()) / kDeg,
                model_->views[matches[0].view].latitude_deg, model_->views[matches[0].view].longitude_deg,
                model_->views[matches[0].view].distance_m, (truth * model_->reference_object_m).norm());
    EXPECT_GT(matches[0].score, 0.7);
    EXPECT_LT(e.rotation_rad / kDeg, 3.0);
    EXPECT_LT(e.translation_m * 1e3, 20.0);
  }
}

}  // namespace
}  // namespace waymark::detection
