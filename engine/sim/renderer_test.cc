// SPDX-License-Identifier: GPL-3.0-or-later
// Renderer accuracy against the exact projection (small images, fixed seeds).
#include "engine/sim/renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "engine/core/units.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace waymark::sim {
namespace {

constexpr double kBackground = 0.8;

Pose TiltedPlane(double ax_deg, double ay_deg, const Eigen::Vector3d& centre_m) {
  // Plane z axis towards the camera (camera frame = world here), tilted about x and y.
  Vector6d p;
  p << MmFromM(centre_m.x()), MmFromM(centre_m.y()), MmFromM(centre_m.z()), 180.0 + ax_deg, ay_deg,
      7.0;
  return Pose::FromXyzMmEulerDeg(p);
}

Scene PlaneScene(pattern::PlanarPattern pattern, const Pose& world_from_plane) {
  Scene scene;
  pattern.Prepare();
  scene.planes.push_back({"target", world_from_plane, std::move(pattern)});
  LightOptions light;
  light.direction = Eigen::Vector3d(0.1, -0.2, -1.0).normalized();  // towards the camera side
  light.intensity = 0.7;
  scene.lights.push_back(light);
  scene.ambient = 0.3;
  return scene;
}

CameraOptions SmallCamera() {
  Scenario s = DefaultScenario();
  SetResolution(s, 320, 256);
  return s.rig.left;
}

RenderOptions NoDefocus() {
  RenderOptions o;
  o.defocus = false;
  return o;
}

// Exact centroid of the image of a disc on a plane: its boundary is projected densely through
// the lens model and the centroid of the resulting polygon is taken (shoelace formula).
Eigen::Vector2d ExactImageCentroid(const CameraModel& camera, const Pose& camera_from_plane,
                                   const Eigen::Vector2d& centre, double radius) {
  const int n = 20000;
  std::vector<Eigen::Vector2d> poly;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * i / n;
    const Eigen::Vector3d p(centre.x() + radius * std::cos(a), centre.y() + radius * std::sin(a),
                            0.0);
    poly.push_back(*camera.Project(camera_from_plane * p));
  }
  double area = 0.0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d& p = poly[static_cast<std::size_t>(i)];
    const Eigen::Vector2d& q = poly[static_cast<std::size_t>((i + 1) % n)];
    const double cross = p.x() * q.y() - q.x() * p.y();
    area += cross;
    c += (p + q) * cross;
  }
  return c / (3.0 * area);
}

TEST(RendererTest, DiscCentroidsMatchTheExactProjectedCentroid) {
  const CameraOptions optics = SmallCamera();
  const CameraModel camera = optics.Model();
  const Pose world_from_plane = TiltedPlane(25.0, -15.0, {0.01, -0.005, 0.45});
  const double radius = 0.015;
  std::vector<Eigen::Vector2d> centres = {
      {0.0, 0.0}, {0.09, 0.07}, {-0.09, 0.07}, {0.09, -0.07}, {-0.09, -0.07}};
  pattern::PlanarPattern pattern("discs", {-0.16, -0.13}, {0.16, 0.13}, kBackground);
  for (const auto& c : centres) pattern.Add(pattern::Circle(c, radius, 0.0));
  const Scene scene = PlaneScene(pattern, world_from_plane);
  const Renderer renderer(scene, NoDefocus());
  RenderStats stats;
  const RadianceImage image = renderer.RenderRadiance(camera, Pose(), &stats);
  EXPECT_GT(stats.refined_pixels, 0);
  EXPECT_LT(stats.refined_pixels, stats.pixels / 5);

  double max_error = 0.0;
  for (const auto& c : centres) {
    const Eigen::Vector2d exact = ExactImageCentroid(camera, world_from_plane, c, radius);
    // Window: the projected disc's bounding box plus a margin of background.
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = -lo;
    for (int i = 0; i < 64; ++i) {
      const double a = 2.0 * kPi * i / 64;
      const Eigen::Vector2d p =
          *camera.Project(world_from_plane * Eigen::Vector3d(c.x() + radius * std::cos(a),
                                                             c.y() + radius * std::sin(a), 0.0));
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    // The background radiance is uniform (plane under a directional light): read it at a corner.
    const int x0 = static_cast<int>(lo.x()) - 3, x1 = static_cast<int>(hi.x()) + 4;
    const int y0 = static_cast<int>(lo.y()) - 3, y1 = static_cast<int>(hi.y()) + 4;
    ASSERT_GE(x0, 0);
    ASSERT_LT(x1, camera.width());
    ASSERT_GE(y0, 0);
    ASSERT_LT(y1, camera.height());
    const double background = image.at(x0, y0);
    EXPECT_NEAR(image.at(x1, y1), background, 1e-5);
    double sum = 0.0;
    Eigen::Vector2d moment = Eigen::Vector2d::Zero();
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const double weight = (background - image.at(x, y)) / background;
        sum += weight;
        moment += weight * Eigen::Vector2d(x, y);
      }
    }
    const Eigen::Vector2d rendered = moment / sum;
    const double error = (rendered - exact).norm();
    max_error = std::max(max_error, error);
    EXPECT_LT(error, 0.02) << "disc at " << c.transpose() << ": rendered " << rendered.transpose()
                           << ", exact " << exact.transpose();
    // The projected centre differs from the image centroid (perspective): the test would see it.
    const Eigen::Vector2d centre_projection =
        *camera.Project(world_from_plane * Eigen::Vector3d(c.x(), c.y(), 0.0));
    EXPECT_GT((centre_projection - exact).norm(), 0.02);
  }
  std::printf("[ measured ] disc centroid max error %.4f px (5 discs, r ~ %.1f px)\n", max_error,
              radius / 0.45 * camera.intrinsics().fx);
}

TEST(RendererTest, StraightEdgeLiesWhereTheProjectionPutsIt) {
  const CameraOptions optics = SmallCamera();
  const CameraModel camera = optics.Model();
  // Edge along the plane's y axis at x = 0.03; dark for x < 0.03.
  const Pose world_from_plane = TiltedPlane(-20.0, 18.0, {-0.02, 0.01, 0.46});
  pattern::PlanarPattern pattern("edge", {-0.2, -0.15}, {0.2, 0.15}, kBackground);
  pattern.Add(pattern::Rectangle({-0.2, -0.15}, {0.03, 0.15}, 0.0));
  const Scene scene = PlaneScene(pattern, world_from_plane);
  const Renderer renderer(scene, NoDefocus());
  const RadianceImage image = renderer.RenderRadiance(camera, Pose());
  double max_error = 0.0;
  double sum_sq = 0.0;
  int rows = 0;
  for (int y = 20; y < camera.height() - 20; y += 3) {
    // Exact edge position at v = y: bisection along the edge line.
    double a = -0.15, b = 0.15;
    const auto v_at = [&](double t) {
      return camera.Project(world_from_plane * Eigen::Vector3d(0.03, t, 0.0))->y();
    };
    const bool increasing = v_at(b) > v_at(a);
    for (int it = 0; it < 80; ++it) {
      const double m = 0.5 * (a + b);
      if ((v_at(m) < y) == increasing)
        a = m;
      else
        b = m;
    }
    if (std::abs(a) > 0.14) continue;  // the edge does not reach this row inside the pattern
    const double exact = camera.Project(world_from_plane * Eigen::Vector3d(0.03, a, 0.0))->x();
    const int x0 = static_cast<int>(exact) - 8;
    const int x1 = static_cast<int>(exact) + 8;
    if (x0 < 0 || x1 >= camera.width()) continue;
    const double light = image.at(x1, y);
    double coverage = 0.0;
    for (int x = x0; x <= x1; ++x) coverage += image.at(x, y) / light;
    const double rendered = x1 + 0.5 - coverage;
    const double error = std::abs(rendered - exact);
    max_error = std::max(max_error, error);
    sum_sq += error * error;
    ++rows;
    EXPECT_LT(error, 0.02) << "row " << y << ": rendered " << rendered << ", exact " << exact;
  }
  ASSERT_GT(rows, 50);
  std::printf("[ measured ] edge position max error %.4f px, rms %.4f px over %d rows\n", max_error,
              std::sqrt(sum_sq / rows), rows);
}

// Full-resolution pixels (5 µm) on a small crop of the sensor, so blur is in real pixels.
CameraOptions CropCamera() {
  CameraOptions c;
  c.width_px = 96;
  c.height_px = 64;
  return c;
}

double EdgeWidth10To90(const RadianceImage& image, int y) {
  const double dark = image.at(2, y);
  const double light = image.at(image.width - 3, y);
  double x10 = -1, x90 = -1;
  for (int x = 1; x < image.width; ++x) {
    const double a = (image.at(x - 1, y) - dark) / (light - dark);
    const double b = (image.at(x, y) - dark) / (light - dark);
    if (x10 < 0 && a < 0.1 && b >= 0.1) x10 = x - 1 + (0.1 - a) / (b - a);
    if (x90 < 0 && a < 0.9 && b >= 0.9) x90 = x - 1 + (0.9 - a) / (b - a);
  }
  return x90 - x10;
}

TEST(RendererTest, DefocusGrowsOutsideTheDepthOfField) {
  const CameraOptions optics = CropCamera();
  EXPECT_NEAR(MmFromM(optics.DepthOfFieldNearM()), 417.28, 0.05);  // thesis Eq. 12
  EXPECT_NEAR(MmFromM(optics.DepthOfFieldFarM()), 488.28, 0.05);
  // The blur disc is about one pixel at the DoF limits.
  EXPECT_NEAR(optics.BlurDiameterPx(optics.DepthOfFieldNearM()), 1.0, 0.05);
  const CameraModel camera = optics.Model();
  std::vector<double> widths;
  for (const double z : {0.45, 0.48, 0.40, 0.33, 0.62}) {
    pattern::PlanarPattern pattern("edge", {-0.2, -0.2}, {0.2, 0.2}, kBackground);
    pattern.Add(pattern::Rectangle({-0.2, -0.2}, {0.0, 0.2}, 0.0));
    Vector6d p;
    p << 0.0, 0.0, MmFromM(z), 180.0, 0.0, 180.0;  // plane x along camera x... flipped twice
    const Scene scene = PlaneScene(pattern, Pose::FromXyzMmEulerDeg(p));
    RenderOptions options;  // defocus on
    const Renderer renderer(scene, options);
    const RadianceImage image = renderer.RenderOptics(camera, optics, Pose());
    widths.push_back(EdgeWidth10To90(image, camera.height() / 2));
    std::printf("[ measured ] z = %.0f mm: blur disc %.2f px, 10-90 %% edge width %.2f px\n",
                MmFromM(z), optics.BlurDiameterPx(z), widths.back());
  }
  // In focus: the edge is one pixel's integration wide (10-90 % of a box = 0.8 px).
  EXPECT_NEAR(widths[0], 0.8, 0.1);
  EXPECT_LT(widths[1], 1.3);              // inside the DoF: barely wider
  EXPECT_GT(widths[3], widths[2] + 0.5);  // further out: wider
  EXPECT_GT(widths[2], widths[0] + 0.2);
  EXPECT_GT(widths[4], widths[1] + 0.5);
  // A disc of diameter D has a 10-90 % width of about 0.8 D (+ pixel box): check the scale.
  const double d = optics.BlurDiameterPx(0.33);
  EXPECT_GT(widths[3], 0.6 * d);
  EXPECT_LT(widths[3], 1.0 * d + 1.0);
}

TEST(RendererTest, NoiseStatisticsMatchTheSensorModel) {
  const CameraOptions optics = SmallCamera();
  const CameraModel camera = optics.Model();
  pattern::PlanarPattern pattern("grey", {-0.4, -0.4}, {0.4, 0.4}, 0.5);
  Vector6d p;
  p << 0.0, 0.0, 450.0, 180.0, 0.0, 0.0;
  const Scene scene = PlaneScene(pattern, Pose::FromXyzMmEulerDeg(p));
  const Renderer renderer(scene, NoDefocus());
  const RadianceImage radiance = renderer.RenderRadiance(camera, Pose());
  NoiseOptions noise;
  for (const double gain_db : {0.0, 6.0}) {
    const Image8 image = ExposeImage(radiance, noise, 5000.0, gain_db, 1.5, 42);
    double mean_expected = 0.0, sigma_expected = 0.0;
    ExpectedPixelStatistics(radiance.at(160, 128), noise, 5000.0, gain_db, 1.5, mean_expected,
                            sigma_expected);
    double sum = 0.0, sum_sq = 0.0;
    const double n = static_cast<double>(image.pixels.size());
    for (const auto v : image.pixels) {
      sum += v;
      sum_sq += static_cast<double>(v) * v;
    }
    const double mean = sum / n;
    const double sigma = std::sqrt(sum_sq / n - mean * mean);
    // Rounding adds a uniform error of variance 1/12.
    const double sigma_with_rounding = std::sqrt(sigma_expected * sigma_expected + 1.0 / 12.0);
    std::printf(
        "[ measured ] gain %.0f dB: mean %.3f DN (model %.3f), sigma %.3f DN (model %.3f)\n",
        gain_db, mean, mean_expected, sigma, sigma_with_rounding);
    EXPECT_NEAR(mean, mean_expected, 0.05 + 4.0 * sigma_expected / std::sqrt(n));
    EXPECT_NEAR(sigma, sigma_with_rounding, 0.03 * sigma_with_rounding);
    EXPECT_GT(sigma_expected, 2.0);  // shot + read noise of a few DN
  }
  // Deterministic per seed, different for another seed, noiseless when disabled.
  const Image8 a = ExposeImage(radiance, noise, 5000.0, 0.0, 1.5, 7);
  const Image8 b = ExposeImage(radiance, noise, 5000.0, 0.0, 1.5, 7);
  const Image8 c = ExposeImage(radiance, noise, 5000.0, 0.0, 1.5, 8);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_NE(a.pixels, c.pixels);
  noise.enabled = false;
  const Image8 quiet = ExposeImage(radiance, noise, 5000.0, 0.0, 1.5, 7);
  double lo = 255, hi = 0;
  for (const auto v : quiet.pixels) {
    lo = std::min<double>(lo, v);
    hi = std::max<double>(hi, v);
  }
  EXPECT_LE(hi - lo, 1.0);
}

TEST(RendererTest, ResultDoesNotDependOnThreadCount) {
  Scenario s = DefaultScenario();
  SetResolution(s, 160, 128);
  const Scene scene = BuildScene(s);
  RenderOptions one = s.render;
  one.threads = 1;
  RenderOptions two = s.render;
  two.threads = 3;
  const CameraModel camera = s.rig.left.Model();
  const RadianceImage a =
      Renderer(scene, one).RenderOptics(camera, s.rig.left, s.world_from_camera_view);
  const RadianceImage b =
      Renderer(scene, two).RenderOptics(camera, s.rig.left, s.world_from_camera_view);
  EXPECT_EQ(a.radiance, b.radiance);
}

TEST(RendererTest, AdaptiveSamplingAgreesWithDenseSupersampling) {
  Scenario s = DefaultScenario();
  SetResolution(s, 320, 256);
  const Scene scene = BuildScene(s);
  const Renderer renderer(scene, s.render);
  const CameraModel camera = s.rig.left.Model();
  const RadianceImage adaptive = renderer.RenderRadiance(camera, s.world_from_camera_view);
  const RadianceImage dense = renderer.RenderRadianceFixed(camera, s.world_from_camera_view, 12);
  double sum = 0.0;
  double max_diff = 0.0;
  for (std::size_t i = 0; i < adaptive.radiance.size(); ++i) {
    const double d = std::abs(adaptive.radiance[i] - dense.radiance[i]);
    sum += d;
    max_diff = std::max(max_diff, d);
  }
  const double mean_diff = sum / static_cast<double>(adaptive.radiance.size());
  std::printf("[ measured ] adaptive vs 144-sample render: mean |diff| %.5f, max %.4f\n", mean_diff,
              max_diff);
  EXPECT_LT(mean_diff, 0.002);
  EXPECT_LT(max_diff, 0.25);
}

TEST(RendererTest, PartIsDrawnAndCastsAShadow) {
  Scenario s = DefaultScenario();
  SetResolution(s, 320, 256);
  s.workstation.patterns.clear();
  const Scene scene = BuildScene(s);
  const CameraModel camera = s.rig.left.Model();
  const Pose& world_from_camera = s.world_from_camera_view;
  const Renderer renderer(scene, s.render);
  const RadianceImage image = renderer.RenderRadiance(camera, world_from_camera);
  const Pose camera_from_world = world_from_camera.inverse();
  const auto pixel_of = [&](const Eigen::Vector3d& p_world) {
    const Eigen::Vector2d px = *camera.Project(camera_from_world * p_world);
    return image.at(static_cast<int>(std::lround(px.x())), static_cast<int>(std::lround(px.y())));
  };
  const Pose& world_from_object = s.workstation.parts[0].world_from_object;
  // Top face of the part (lit, albedo 0.55) vs the table (0.3).
  const double top = pixel_of(world_from_object * Eigen::Vector3d(0.02, 0.0, 0.0));
  const double table = pixel_of(Eigen::Vector3d(0.15, -0.15, 0.0));
  EXPECT_GT(top, table * 1.5);
  // Looking into the hole at its centre: its bottom is the table far below, in the part's
  // shadow or seen through the hole; darker than the top face.
  const double hole = pixel_of(world_from_object * Eigen::Vector3d(0.0, 0.0, 0.0));
  EXPECT_LT(hole, top);
  // Shadow on the table: away from the light, just beside the part's -x, +y side.
  const Eigen::Vector3d light = s.lights[0].direction.normalized();
  const Eigen::Vector3d top_edge = world_from_object * Eigen::Vector3d(-0.03, 0.0, 0.0);
  // The point on the table shadowed by the top edge: top_edge - t * light with z = 0.
  const Eigen::Vector3d shadowed = top_edge - (top_edge.z() / light.z()) * light;
  const double in_shadow = pixel_of(shadowed + Eigen::Vector3d(0.002, 0.0, 0.0));
  const double ambient_only = s.workstation.table_reflectance * s.ambient;
  EXPECT_NEAR(in_shadow, ambient_only, 1e-4);
}

}  // namespace
}  // namespace waymark::sim

namespace waymark::sim {
namespace {

TEST(RendererTest, CoarseLatticeMatchesFullCornerSamplingWhenFeaturesAreLarge) {
  Scenario s = DefaultScenario();
  // Full-resolution pixels on a 320 x 256 crop looking at the part's hole and a corner.
  s.rig.left.width_px = 320;
  s.rig.left.height_px = 256;
  s.rig.left.principal_offset_x_px = 0.0;
  s.rig.left.principal_offset_y_px = 0.0;
  s.rig.right = s.rig.left;
  const Scene scene = BuildScene(s);
  const Pose world_from_camera =
      s.workstation.parts[0].world_from_object *
      Pose::FromXyzMmEulerDeg((Vector6d() << 10.0, 5.0, 450.0, 180.0, 0.0, 0.0).finished());
  RenderOptions coarse = s.render;
  coarse.coarse_step_px = 2;
  RenderOptions fine = s.render;
  fine.coarse_step_px = 1;
  const CameraModel camera = s.rig.left.Model();
  RenderStats coarse_stats, fine_stats;
  const RadianceImage a =
      Renderer(scene, coarse).RenderRadiance(camera, world_from_camera, &coarse_stats);
  const RadianceImage b =
      Renderer(scene, fine).RenderRadiance(camera, world_from_camera, &fine_stats);
  EXPECT_EQ(coarse_stats.coarse_step_px, 2);
  EXPECT_EQ(fine_stats.coarse_step_px, 1);
  EXPECT_LT(coarse_stats.samples, 0.7 * fine_stats.samples);
  double max_diff = 0.0;
  for (std::size_t i = 0; i < a.radiance.size(); ++i) {
    max_diff = std::max(max_diff, static_cast<double>(std::abs(a.radiance[i] - b.radiance[i])));
  }
  // Inside agreeing cells the interpolation error is bounded by the agreement threshold.
  EXPECT_LE(max_diff, s.render.agreement);
  std::printf("[ measured ] coarse lattice: %.2f vs %.2f rays/px, max |diff| %.5f\n",
              static_cast<double>(coarse_stats.samples) / coarse_stats.pixels,
              static_cast<double>(fine_stats.samples) / fine_stats.pixels, max_diff);
}

TEST(RendererTest, CoarseLatticeIsNotUsedWhenFeaturesAreSmall) {
  Scenario s = DefaultScenario();
  SetResolution(s, 160, 128);  // plate marks ~2 px: a 2 px lattice could miss them
  const Scene scene = BuildScene(s);
  RenderStats stats;
  (void)Renderer(scene, s.render)
      .RenderRadiance(s.rig.left.Model(), s.world_from_camera_view, &stats);
  EXPECT_EQ(stats.coarse_step_px, 1);
}

}  // namespace
}  // namespace waymark::sim
