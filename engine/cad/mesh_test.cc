// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/cad/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/units.h"

namespace waymark::cad {
namespace {

// The source tree (given by CMake: __FILE__ is relative when ccache rewrites paths).
std::filesystem::path SourceRoot() { return std::filesystem::path(WAYMARK_SOURCE_DIR); }

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Brute force nearest hit, the reference for the BVH.
std::optional<double> BruteForce(const Mesh& mesh, const Eigen::Vector3d& o,
                                 const Eigen::Vector3d& d) {
  std::optional<double> best;
  for (const auto& t : mesh.triangles()) {
    const Eigen::Vector3d a = mesh.vertices()[t.a], b = mesh.vertices()[t.b],
                          c = mesh.vertices()[t.c];
    const Eigen::Matrix3d m = (Eigen::Matrix3d() << -d, b - a, c - a).finished();
    if (std::abs(m.determinant()) < 1e-18) continue;
    const Eigen::Vector3d x = m.inverse() * (o - a);  // t, u, v
    if (x[0] > 1e-12 && x[1] >= 0 && x[2] >= 0 && x[1] + x[2] <= 1 && (!best || x[0] < *best)) {
      best = x[0];
    }
  }
  return best;
}

TEST(DemoPartTest, CadModelIsClosedWithTheExpectedVolume) {
  const DemoPartOptions o = DemoCadPartOptions();
  const Mesh cad = MakeDemoPart(o);
  EXPECT_LT(cad.triangles().size(), 5000U);
  // Outline 100 x 60 minus the 20 mm corner cut, minus the hole (polygon) and its chamfer cone.
  const double outline_mm2 = 100.0 * 60.0 - 0.5 * 20.0 * 20.0;
  const double r = 3.5, ch = 1.0;
  const double hole_mm3 =
      kPi * r * r * (20.0 - ch) + kPi * ch / 3.0 * ((r + ch) * (r + ch) + (r + ch) * r + r * r);
  const double expected_mm3 = outline_mm2 * 20.0 - hole_mm3;
  const double volume_mm3 = cad.Volume() * 1e9;
  // The hole is a polygon of >= 64 sides: its area is short by < 0.2 %.
  EXPECT_NEAR(volume_mm3, expected_mm3, 0.002 * hole_mm3 + 1e-6);
  EXPECT_NEAR(MmFromM(cad.BoundsMin().x()), -30.0, 1e-9);
  EXPECT_NEAR(MmFromM(cad.BoundsMax().x()), 70.0, 1e-9);
  EXPECT_NEAR(MmFromM(cad.BoundsMin().z()), -20.0, 1e-9);
  EXPECT_NEAR(MmFromM(cad.BoundsMax().z()), 0.0, 1e-9);
}

TEST(DemoPartTest, RaysSeeTheHoleTheChamferAndTheTopFace) {
  const Mesh cad = MakeDemoPart(DemoCadPartOptions());
  const Eigen::Vector3d down(0, 0, -1);
  // Straight through the hole at the origin.
  EXPECT_FALSE(cad.Intersect({0, 0, 0.1}, down, 0.0, 1.0).has_value());
  // Top face.
  const auto top = cad.Intersect({0.02, 0.01, 0.1}, down, 0.0, 1.0);
  ASSERT_TRUE(top);
  EXPECT_NEAR(top->t, 0.1, 1e-12);
  EXPECT_NEAR(top->normal.z(), 1.0, 1e-12);
  // Inside the 45° chamfer: 3.9 mm from the axis -> 0.6 mm below the top (polygon: ~0.01 mm).
  const auto chamfer = cad.Intersect({0.0039, 0, 0.1}, down, 0.0, 1.0);
  ASSERT_TRUE(chamfer);
  EXPECT_NEAR(MmFromM(chamfer->t - 0.1), 0.6, 0.01);
  // Asymmetric: the (+x, +y) corner is cut, the (-x, +y) corner is not.
  EXPECT_FALSE(cad.Intersect({0.068, 0.038, 0.1}, down, 0.0, 1.0).has_value());
  EXPECT_TRUE(cad.Intersect({-0.028, 0.038, 0.1}, down, 0.0, 1.0).has_value());
}

TEST(DemoPartTest, RealPartDiffersFromTheCadAsRealPartsDo) {
  const Mesh cad = MakeDemoPart(DemoCadPartOptions());
  const Mesh real = MakeDemoPart(DemoRealPartOptions());
  const Eigen::Vector3d down(0, 0, -1);
  // 0.2 mm inside the -y edge: the CAD top face is there, the real part's edge is rounded
  // (r = 0.8 mm, outline +0.05 mm): the surface is lower.
  const Eigen::Vector3d origin(0.01, -0.0198, 0.1);
  const double cad_z = 0.1 - cad.Intersect(origin, down, 0.0, 1.0)->t;
  const double real_z = 0.1 - real.Intersect(origin, down, 0.0, 1.0)->t;
  EXPECT_NEAR(cad_z, 0.0, 1e-12);
  // Circle r = 0.8 centred 0.8 mm inside the (offset) edge: x = 0.8 - 0.25 from the centre.
  const double expected = -(0.8 - std::sqrt(0.8 * 0.8 - 0.55 * 0.55));
  EXPECT_NEAR(MmFromM(real_z), expected, 0.03);  // 4-segment arc
  // Side wall at mid-height: the real part is 0.05 mm larger.
  const Eigen::Vector3d side_origin(0.01, -0.1, -0.01);
  const double cad_y = -0.1 + cad.Intersect(side_origin, {0, 1, 0}, 0.0, 1.0)->t;
  const double real_y = -0.1 + real.Intersect(side_origin, {0, 1, 0}, 0.0, 1.0)->t;
  EXPECT_NEAR(MmFromM(cad_y - real_y), 0.05, 1e-9);
  // Smaller hole (Ø 6.97 mm).
  EXPECT_NEAR(MmFromM(real.Intersect({0, 0, -0.01}, {1, 0, 0}, 0.0, 1.0)->t), 3.485, 1e-6);
  EXPECT_NEAR(MmFromM(cad.Intersect({0, 0, -0.01}, {1, 0, 0}, 0.0, 1.0)->t), 3.5, 1e-6);
  EXPECT_GT(real.Volume(), 0.0);
}

TEST(MeshTest, BvhAgreesWithBruteForceAndShadowQueries) {
  const Mesh real = MakeDemoPart(DemoRealPartOptions());
  Random rng(3);
  int hits = 0;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector3d o(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform(0.05, 0.2));
    const Eigen::Vector3d target(rng.Uniform(-0.035, 0.075), rng.Uniform(-0.025, 0.045),
                                 rng.Uniform(-0.02, 0.0));
    const Eigen::Vector3d d = (target - o).normalized();
    const auto bvh = real.Intersect(o, d, 0.0, 10.0);
    const auto brute = BruteForce(real, o, d);
    ASSERT_EQ(bvh.has_value(), brute.has_value()) << i;
    if (bvh) {
      ++hits;
      EXPECT_NEAR(bvh->t, *brute, 1e-12);
      EXPECT_TRUE(real.Occluded(o, d, 0.0, bvh->t + 1e-9));
      EXPECT_FALSE(real.Occluded(o, d, 0.0, bvh->t - 1e-9));
    } else {
      EXPECT_FALSE(real.Occluded(o, d, 0.0, 10.0));
    }
  }
  EXPECT_GT(hits, 300);
}

TEST(DemoPartTest, ShippedFilesMatchTheGenerator) {
  const auto dir = SourceRoot() / "resources" / "demo";
  EXPECT_EQ(ReadText(dir / "demo_part_cad.obj"),
            ToObj(MakeDemoPart(DemoCadPartOptions()), kDemoCadComment))
      << "regenerate with `waymark-cli sim demo-part --out resources/demo`";
  EXPECT_EQ(ReadText(dir / "demo_part_real.obj"),
            ToObj(MakeDemoPart(DemoRealPartOptions()), kDemoRealComment));
  // And assimp reads them back into the same geometry.
  const Mesh loaded = LoadMesh(dir / "demo_part_real.obj", 0.001);
  const Mesh generated = MakeDemoPart(DemoRealPartOptions());
  EXPECT_EQ(loaded.triangles().size(), generated.triangles().size());
  // assimp stores vertices as 32-bit floats: relative error ~1e-7.
  EXPECT_NEAR(loaded.Volume(), generated.Volume(), 1e-6 * generated.Volume());
}

TEST(MeshBadInputTest, MissingAndBrokenFilesAreReported) {
  EXPECT_THROW(LoadMesh("/nonexistent/part.stl"), EnvironmentError);
  const auto path = std::filesystem::temp_directory_path() / "waymark_mesh_test_broken.obj";
  {
    std::ofstream out(path);
    out << "this is not a mesh\n";
  }
  EXPECT_ANY_THROW(LoadMesh(path));
  std::filesystem::remove(path);
  EXPECT_THROW(Mesh({{0, 0, 0}}, {{0, 1, 2}}), std::invalid_argument);
  DemoPartOptions bad = DemoCadPartOptions();
  bad.edge_round_mm = 25.0;
  EXPECT_THROW(MakeDemoPart(bad), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::cad
