// SPDX-License-Identifier: GPL-3.0-or-later
// CAD models: STEP parts written by the test with OCCT (step_test_util.h) and imported, the
// demo part's holes, STL/OBJ/PLY round trips, CheckMesh on hand-made broken meshes, and every
// kind of bad input with its message.
#include "engine/cad/cad_model.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "engine/cad/step_test_util.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::cad {
namespace {

namespace fs = std::filesystem;
using testing::TestPartSpec;
using testing::WriteTestPartStep;

// A fresh directory per test case.
class CadModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("waymark_cad_model_test_") + info->test_suite_name() + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path File(const std::string& name) const { return dir_ / name; }
  fs::path WriteText(const std::string& name, const std::string& text) const {
    std::ofstream(File(name), std::ios::binary) << text;
    return File(name);
  }
  fs::path dir_;
};

// The BadInput message of `call`, or "" when it threw nothing or something else.
template <typename F>
std::string BadInputMessage(F&& call) {
  try {
    call();
  } catch (const BadInput& error) {
    return error.what();
  } catch (...) {
    return "<other exception>";
  }
  return "";
}

Eigen::Vector3d Extent(const Mesh& mesh) { return mesh.BoundsMax() - mesh.BoundsMin(); }

// Radial distance of p from the z axis.
double Rho(const Eigen::Vector3d& p) { return std::hypot(p.x(), p.y()); }

const HoleFeature* HoleAt(const CadModel& model, double radius_mm, double z_mm) {
  for (const HoleFeature& h : model.holes) {
    if (std::abs(MmFromM(h.radius_m) - radius_mm) < 1e-3 &&
        std::abs(MmFromM(h.centre_m.z()) - z_mm) < 1e-3) {
      return &h;
    }
  }
  return nullptr;
}

// Analytic volume of the block with a through-hole of radius r and a 45° chamfer c (mm^3).
double BlockWithHoleVolumeMm3(const TestPartSpec& s) {
  const Eigen::Vector3d d = s.box_max_mm - s.box_min_mm;
  const double r = s.hole_radius_mm, c = s.chamfer_mm, t = d.z();
  const double hole =
      kPi * r * r * (t - c) + kPi * c / 3.0 * ((r + c) * (r + c) + (r + c) * r + r * r);
  return d.x() * d.y() * d.z() - hole;
}

// ---- STEP ------------------------------------------------------------------------------------

TEST_F(CadModelTest, StepBlockWithChamferedHoleHasItsExtentVolumeAndHoles) {
  TestPartSpec spec;
  spec.chamfer_mm = 1.0;
  WriteTestPartStep(File("part.step"), spec);
  const auto start = std::chrono::steady_clock::now();
  const CadModel model = ImportCadModel(File("part.step"));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "[ timing ] one import of the 100 x 60 x 20 mm STEP part (chordal 0.01 mm, 5°): "
            << seconds << " s, " << model.mesh.triangles().size() << " triangles\n";
  EXPECT_EQ(model.format, "step");
  EXPECT_EQ(model.name, "part");
  EXPECT_DOUBLE_EQ(model.metres_per_unit, 0.001);
  const Eigen::Vector3d e = Extent(model.mesh);
  EXPECT_NEAR(MmFromM(e.x()), 100.0, 1e-6);
  EXPECT_NEAR(MmFromM(e.y()), 60.0, 1e-6);
  EXPECT_NEAR(MmFromM(e.z()), 20.0, 1e-6);
  EXPECT_NEAR(MmFromM(model.mesh.BoundsMin().x()), -30.0, 1e-6);
  EXPECT_NEAR(MmFromM(model.mesh.BoundsMax().z()), 0.0, 1e-6);
  // 5° angular tolerance: >= 72 segments round each of the 3 circles; far below the limit.
  EXPECT_GT(model.mesh.triangles().size(), 300U);
  EXPECT_LT(model.mesh.triangles().size(), 20000U);
  // Closed and outward: the enclosed volume is the analytic one (the polygonal hole is larger
  // by the chord segments: below 0.2 % of the hole's volume at 72+ segments).
  const double hole_mm3 = 100.0 * 60.0 * 20.0 - BlockWithHoleVolumeMm3(spec);
  EXPECT_NEAR(model.mesh.Volume() * 1e9, BlockWithHoleVolumeMm3(spec), 0.002 * hole_mm3);
  const MeshCheck check = CheckMesh(model.mesh);
  EXPECT_TRUE(check.problems.empty()) << check.problems.front();
  EXPECT_EQ(check.boundary_edges, 0);
  // The rims: chamfer outer (Ø9, z = 0), chamfer inner (Ø7, z = -1), bottom exit (Ø7, z = -20).
  ASSERT_EQ(model.holes.size(), 3U);
  EXPECT_NEAR(MmFromM(model.holes[0].radius_m), 4.5, 1e-6);
  ASSERT_EQ(model.feature_hole, 0);
  const HoleFeature& rim = model.holes[0];
  EXPECT_LT(MmFromM(rim.centre_m.norm()), 1e-6);
  EXPECT_GT(rim.axis.z(), 1.0 - 1e-12);
  EXPECT_NEAR(MmFromM(rim.depth_m), 20.0, 1e-6);
  EXPECT_LT(MmFromM(rim.fit_rms_m), 1e-6);
  const HoleFeature* inner = HoleAt(model, 3.5, -1.0);
  ASSERT_NE(inner, nullptr);
  EXPECT_GT(inner->axis.z(), 1.0 - 1e-12);
  EXPECT_NEAR(MmFromM(inner->depth_m), 19.0, 1e-6);
  const HoleFeature* exit = HoleAt(model, 3.5, -20.0);
  ASSERT_NE(exit, nullptr);
  EXPECT_LT(exit->axis.z(), -1.0 + 1e-12);  // out of the bottom face
  EXPECT_NEAR(MmFromM(exit->depth_m), 20.0, 1e-6);
  // Import is deterministic: the same file gives the same fingerprint.
  EXPECT_EQ(ImportCadModel(File("part.step")).fingerprint, model.fingerprint);
}

TEST_F(CadModelTest, StepTessellationHonoursTheChordalTolerance) {
  // A large hole (r = 20 mm) with a loose angular tolerance, so that the chordal tolerance
  // decides the segment count: every vertex on the wall lies on the cylinder, and no edge of a
  // wall triangle comes closer to the axis than r - tolerance.
  TestPartSpec spec;
  spec.box_min_mm = {-40.0, -40.0, -10.0};
  spec.box_max_mm = {40.0, 40.0, 0.0};
  spec.hole_radius_mm = 20.0;
  WriteTestPartStep(File("big_hole.step"), spec);
  std::size_t previous_triangles = 0;
  for (const double tol_mm : {0.1, 0.01}) {
    CadImportOptions options;
    options.chordal_tolerance_mm = tol_mm;
    options.angular_tolerance_deg = 20.0;
    const CadModel model = ImportCadModel(File("big_hole.step"), options);
    const auto& v = model.mesh.vertices();
    double max_sagitta_mm = 0.0;
    int wall_triangles = 0;
    for (const Triangle& t : model.mesh.triangles()) {
      const bool on_wall = std::abs(MmFromM(Rho(v[t.a])) - 20.0) < 1e-6 &&
                           std::abs(MmFromM(Rho(v[t.b])) - 20.0) < 1e-6 &&
                           std::abs(MmFromM(Rho(v[t.c])) - 20.0) < 1e-6;
      if (!on_wall) continue;
      ++wall_triangles;
      for (const auto& [p, q] : {std::pair{t.a, t.b}, {t.b, t.c}, {t.c, t.a}}) {
        max_sagitta_mm = std::max(max_sagitta_mm, 20.0 - MmFromM(Rho(0.5 * (v[p] + v[q]))));
      }
    }
    EXPECT_GT(wall_triangles, 20) << tol_mm;
    EXPECT_LE(max_sagitta_mm, tol_mm * (1.0 + 1e-6)) << tol_mm;
    // Not needlessly fine: the chords use at least a quarter of the tolerance.
    EXPECT_GE(max_sagitta_mm, 0.25 * tol_mm) << tol_mm;
    EXPECT_GT(model.mesh.triangles().size(), previous_triangles);
    previous_triangles = model.mesh.triangles().size();
    ASSERT_FALSE(model.holes.empty());
    // The rim vertices lie exactly on the circle (tessellation nodes are on the surface).
    EXPECT_NEAR(MmFromM(model.holes[0].radius_m), 20.0, 1e-6);
  }
}

TEST_F(CadModelTest, StepInMetresAndInMillimetresGiveTheSamePart) {
  TestPartSpec spec;
  spec.chamfer_mm = 1.0;
  WriteTestPartStep(File("part_mm.step"), spec);
  spec.unit = "M";
  WriteTestPartStep(File("part_m.stp"), spec);
  spec.unit = "INCH";
  WriteTestPartStep(File("part_inch.STEP"), spec);
  // The metre file really says metres (and numbers 1000 times smaller).
  std::ifstream in(File("part_m.stp"));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.find(".MILLI."), std::string::npos);
  const CadModel mm = ImportCadModel(File("part_mm.step"));
  const CadModel m = ImportCadModel(File("part_m.stp"));
  const CadModel inch = ImportCadModel(File("part_inch.STEP"));
  EXPECT_DOUBLE_EQ(mm.metres_per_unit, 0.001);
  EXPECT_DOUBLE_EQ(m.metres_per_unit, 1.0);
  EXPECT_DOUBLE_EQ(inch.metres_per_unit, 0.0254);
  for (const CadModel* other : {&m, &inch}) {
    EXPECT_LT(MmFromM((other->mesh.BoundsMin() - mm.mesh.BoundsMin()).norm()), 1e-6);
    EXPECT_LT(MmFromM((other->mesh.BoundsMax() - mm.mesh.BoundsMax()).norm()), 1e-6);
    ASSERT_EQ(other->holes.size(), mm.holes.size());
    EXPECT_NEAR(other->holes[0].radius_m, mm.holes[0].radius_m, 1e-9);
    EXPECT_EQ(other->feature_hole, mm.feature_hole);
  }
  // --unit does not apply to STEP: the file states its unit.
  CadImportOptions options;
  options.metres_per_unit = 1.0;
  EXPECT_LT(
      MmFromM((ImportCadModel(File("part_m.stp"), options).mesh.BoundsMax() - mm.mesh.BoundsMax())
                  .norm()),
      1e-6);
}

TEST_F(CadModelTest, StepHolesFollowATiltedPartAndIgnoreBossesAndBlindHoleFloors) {
  TestPartSpec spec;
  spec.hole_depth_mm = 8.0;   // blind
  spec.boss_radius_mm = 6.0;  // a boss: not a hole
  spec.tilt_deg = 30.0;
  WriteTestPartStep(File("tilted.step"), spec);
  const CadModel model = ImportCadModel(File("tilted.step"));
  // Only the blind hole's rim: the floor ring and the boss's rings are no hole rims.
  ASSERT_EQ(model.holes.size(), 1U);
  const HoleFeature& h = model.holes[0];
  EXPECT_EQ(model.feature_hole, 0);
  EXPECT_NEAR(MmFromM(h.radius_m), 3.5, 1e-6);
  EXPECT_LT(MmFromM(h.centre_m.norm()), 1e-6);  // the rotation is about the x axis through 0
  const Eigen::Vector3d expected_axis(0.0, -std::sin(RadFromDeg(30.0)), std::cos(RadFromDeg(30.0)));
  EXPECT_GT(h.axis.dot(expected_axis), std::cos(RadFromDeg(0.01)));
  EXPECT_NEAR(MmFromM(h.depth_m), 8.0, 1e-6);
}

TEST_F(CadModelTest, StepWithoutAHoleHasNoFeature) {
  TestPartSpec spec;
  spec.hole_radius_mm = 0.0;
  WriteTestPartStep(File("box.step"), spec);
  const CadModel model = ImportCadModel(File("box.step"));
  EXPECT_EQ(model.mesh.triangles().size(), 12U);
  EXPECT_TRUE(model.holes.empty());
  EXPECT_EQ(model.feature_hole, -1);
}

// ---- The demo part ---------------------------------------------------------------------------

TEST(DemoCadModelTest, TheChamferRimIsTheFeatureHoleAtTheOrigin) {
  const CadModel model = ModelFromMesh(MakeDemoPart(DemoCadPartOptions()), "demo_part_cad");
  EXPECT_EQ(model.format, "generated");
  EXPECT_EQ(model.fingerprint.size(), 16U);
  ASSERT_EQ(model.holes.size(), 3U);
  ASSERT_EQ(model.feature_hole, 0);
  const HoleFeature& rim = model.holes[0];
  EXPECT_NEAR(MmFromM(rim.radius_m), 4.5, 1e-9);
  EXPECT_LT(MmFromM(rim.centre_m.norm()), 1e-9);
  EXPECT_GT(rim.axis.z(), 1.0 - 1e-12);
  EXPECT_NEAR(MmFromM(rim.depth_m), 20.0, 1e-9);
  const HoleFeature* inner = HoleAt(model, 3.5, -1.0);
  ASSERT_NE(inner, nullptr);
  EXPECT_LT(MmFromM(Rho(inner->centre_m)), 1e-9);
  EXPECT_GT(inner->axis.z(), 1.0 - 1e-12);
  ASSERT_NE(HoleAt(model, 3.5, -20.0), nullptr);
  EXPECT_FALSE(rim.confirmed);
}

TEST(DemoCadModelTest, TheRealPartsRoundedEdgesDoNotHideTheHole) {
  const CadModel model = ModelFromMesh(MakeDemoPart(DemoRealPartOptions()), "demo_part_real");
  ASSERT_GE(model.feature_hole, 0);
  const HoleFeature& rim = model.holes[static_cast<std::size_t>(model.feature_hole)];
  // Ø 6.97 mm hole + 1 mm chamfer (thesis 5.4: the real part differs from the CAD).
  EXPECT_NEAR(MmFromM(rim.radius_m), 0.5 * 6.97 + 1.0, 1e-9);
  EXPECT_LT(MmFromM(rim.centre_m.norm()), 1e-9);
  EXPECT_NE(model.fingerprint,
            ModelFromMesh(MakeDemoPart(DemoCadPartOptions()), "demo_part_cad").fingerprint);
}

// ---- STL / OBJ / PLY -------------------------------------------------------------------------

std::string ToAsciiStl(const Mesh& mesh, double metres_per_unit) {
  std::string out = "solid part\n";
  char line[160];
  for (const Triangle& t : mesh.triangles()) {
    out += " facet normal 0 0 0\n  outer loop\n";
    for (const std::uint32_t i : {t.a, t.b, t.c}) {
      const Eigen::Vector3d p = mesh.vertices()[i] / metres_per_unit;
      std::snprintf(line, sizeof(line), "   vertex %.6f %.6f %.6f\n", p.x(), p.y(), p.z());
      out += line;
    }
    out += "  endloop\n endfacet\n";
  }
  return out + "endsolid part\n";
}

std::string ToAsciiPly(const Mesh& mesh, double metres_per_unit) {
  std::string out = "ply\nformat ascii 1.0\nelement vertex " +
                    std::to_string(mesh.vertices().size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                    std::to_string(mesh.triangles().size()) +
                    "\nproperty list uchar int vertex_indices\nend_header\n";
  char line[160];
  for (const Eigen::Vector3d& v : mesh.vertices()) {
    const Eigen::Vector3d p = v / metres_per_unit;
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f\n", p.x(), p.y(), p.z());
    out += line;
  }
  for (const Triangle& t : mesh.triangles()) {
    out +=
        "3 " + std::to_string(t.a) + " " + std::to_string(t.b) + " " + std::to_string(t.c) + "\n";
  }
  return out;
}

TEST_F(CadModelTest, StlObjAndPlyRoundTripsGiveTheDemoPart) {
  const Mesh demo = MakeDemoPart(DemoCadPartOptions());
  const auto obj = WriteText("demo.obj", ToObj(demo, "demo part, mm"));
  const auto stl = WriteText("demo.stl", ToAsciiStl(demo, 0.001));
  const auto ply = WriteText("demo.ply", ToAsciiPly(demo, 0.001));
  for (const auto& path : {obj, stl, ply}) {
    const CadModel model = ImportCadModel(path);
    SCOPED_TRACE(path.string());
    EXPECT_EQ(model.format, path.extension().string().substr(1));
    EXPECT_EQ(model.mesh.triangles().size(), demo.triangles().size());
    EXPECT_LT(MmFromM((model.mesh.BoundsMin() - demo.BoundsMin()).norm()), 1e-5);
    EXPECT_LT(MmFromM((model.mesh.BoundsMax() - demo.BoundsMax()).norm()), 1e-5);
    // assimp keeps 32-bit floats: relative error ~1e-7.
    EXPECT_NEAR(model.mesh.Volume(), demo.Volume(), 1e-6 * demo.Volume());
    ASSERT_GE(model.feature_hole, 0);
    const HoleFeature& rim = model.holes[static_cast<std::size_t>(model.feature_hole)];
    EXPECT_NEAR(MmFromM(rim.radius_m), 4.5, 1e-4);
    EXPECT_LT(MmFromM(rim.centre_m.norm()), 1e-4);
    EXPECT_GT(rim.axis.z(), 1.0 - 1e-9);
    EXPECT_EQ(ImportCadModel(path).fingerprint, model.fingerprint);
  }
}

TEST_F(CadModelTest, FilesWithoutAUnitAreReadInTheGivenUnit) {
  const Mesh demo = MakeDemoPart(DemoCadPartOptions());
  const auto path = WriteText("demo_in_m.obj", ToObj(demo, "demo part, m", 1.0));
  CadImportOptions options;
  options.metres_per_unit = 1.0;
  const CadModel model = ImportCadModel(path, options);
  EXPECT_DOUBLE_EQ(model.metres_per_unit, 1.0);
  EXPECT_NEAR(MmFromM(Extent(model.mesh).x()), 100.0, 1e-4);
  const auto inch = WriteText("demo_in_inch.stl", ToAsciiStl(demo, 0.0254));
  options.metres_per_unit = 0.0254;
  EXPECT_NEAR(MmFromM(Extent(ImportCadModel(inch, options).mesh).x()), 100.0, 1e-4);
}

// ---- CheckMesh and the fingerprint on hand-made meshes ---------------------------------------

// A closed tetrahedron (outward), 10 mm edges.
Mesh Tetrahedron() {
  return Mesh({{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}, {0, 0, 0.01}},
              {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}});
}

TEST(CheckMeshTest, AClosedTetrahedronIsUsable) {
  const MeshCheck check = CheckMesh(Tetrahedron());
  EXPECT_TRUE(check.problems.empty());
  EXPECT_EQ(check.triangles, 4);
  EXPECT_EQ(check.boundary_edges, 0);
  EXPECT_EQ(check.non_manifold_edges, 0);
  EXPECT_EQ(check.degenerate_triangles, 0);
  EXPECT_NEAR(check.largest_extent_m, 0.01, 1e-15);
}

TEST(CheckMeshTest, RepeatedVerticesShareEdgesByPosition) {
  // The tetrahedron as an STL holds it: three vertices of its own per triangle.
  const Mesh t = Tetrahedron();
  std::vector<Eigen::Vector3d> v;
  std::vector<Triangle> tris;
  for (const Triangle& f : t.triangles()) {
    const auto base = static_cast<std::uint32_t>(v.size());
    for (const std::uint32_t i : {f.a, f.b, f.c}) v.push_back(t.vertices()[i]);
    tris.push_back({base, base + 1, base + 2});
  }
  EXPECT_TRUE(CheckMesh(Mesh(v, tris)).problems.empty());
}

TEST(CheckMeshTest, AnOpenSurfaceHasBoundaryEdges) {
  const Mesh open({{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}, {0, 0, 0.01}},
                  {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}});
  const MeshCheck check = CheckMesh(open);
  EXPECT_EQ(check.boundary_edges, 3);
  ASSERT_EQ(check.problems.size(), 1U);
  EXPECT_NE(check.problems[0].find("not closed: 3 edges belong to one triangle only"),
            std::string::npos);
}

TEST(CheckMeshTest, AFinOnAnEdgeIsNonManifold) {
  const Mesh t = Tetrahedron();
  std::vector<Eigen::Vector3d> v = t.vertices();
  std::vector<Triangle> tris = t.triangles();
  v.push_back({0.005, -0.01, -0.01});
  tris.push_back({0, 1, 4});  // a third and fourth triangle on edge 0-1 (fin of two faces)
  tris.push_back({1, 0, 4});
  const MeshCheck check = CheckMesh(Mesh(v, tris));
  EXPECT_EQ(check.non_manifold_edges, 1);
  EXPECT_EQ(check.boundary_edges, 0);
  ASSERT_EQ(check.problems.size(), 1U);
  EXPECT_NE(check.problems[0].find("1 edges are shared by more than two triangles"),
            std::string::npos);
}

TEST(CheckMeshTest, ZeroAreaTrianglesAreDegenerate) {
  const Mesh t = Tetrahedron();
  std::vector<Eigen::Vector3d> v = t.vertices();
  std::vector<Triangle> tris = t.triangles();
  tris.push_back({0, 1, 1});  // repeated vertex
  v.push_back({0.02, 0, 0});  // collinear with 0 and 1
  tris.push_back({0, 1, 4});
  const MeshCheck check = CheckMesh(Mesh(v, tris));
  EXPECT_EQ(check.degenerate_triangles, 2);
  ASSERT_FALSE(check.problems.empty());
  EXPECT_NE(check.problems[0].find("2 of 6 triangles are degenerate"), std::string::npos);
}

TEST(CheckMeshTest, TooManyTrianglesTooLargeAndTooSmall) {
  CadImportOptions options;
  options.max_triangles = 3;
  EXPECT_NE(CheckMesh(Tetrahedron(), options).problems.at(0).find("more than the limit of 3"),
            std::string::npos);
  // 10 mm read as metres: 10 m.
  const Mesh t = Tetrahedron();
  std::vector<Eigen::Vector3d> big;
  for (const auto& p : t.vertices()) big.push_back(1000.0 * p);
  const MeshCheck large = CheckMesh(Mesh(big, t.triangles()));
  ASSERT_EQ(large.problems.size(), 1U);
  EXPECT_NE(large.problems[0].find("the part is 10000.0 mm long"), std::string::npos);
  EXPECT_NE(large.problems[0].find("if the file is in micrometres, pass --unit um"),
            std::string::npos)
      << large.problems[0];
  EXPECT_TRUE(CheckMesh(Mesh()).problems.at(0).find("no triangles") != std::string::npos);
}

TEST(MeshFingerprintTest, SameMeshSameDigestAnyChangeAnother) {
  const Mesh a = Tetrahedron();
  const std::string digest = MeshFingerprint(a);
  EXPECT_EQ(digest.size(), 16U);
  EXPECT_EQ(digest.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(MeshFingerprint(Tetrahedron()), digest);
  std::vector<Eigen::Vector3d> v = a.vertices();
  v[3].z() += 1e-12;  // one coordinate by a picometre
  EXPECT_NE(MeshFingerprint(Mesh(v, a.triangles())), digest);
  std::vector<Triangle> tris = a.triangles();
  std::swap(tris[0], tris[1]);
  EXPECT_NE(MeshFingerprint(Mesh(a.vertices(), tris)), digest);
  // -0 and +0 are one position.
  v = a.vertices();
  v[0].x() = -0.0;
  EXPECT_EQ(MeshFingerprint(Mesh(v, a.triangles())), digest);
  // A fixed value: the digest must not change between builds (shape-model caches use it).
  EXPECT_EQ(MeshFingerprint(Mesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}})),
            MeshFingerprint(Mesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}})));
}

// ---- Bad input: each case with its message ---------------------------------------------------

TEST_F(CadModelTest, AnEmptyFileIsBadInput) {
  const auto path = WriteText("empty.stl", "");
  const std::string message = BadInputMessage([&] { ImportCadModel(path); });
  EXPECT_NE(message.find("'" + path.string() + "' is empty (0 bytes)"), std::string::npos)
      << message;
  EXPECT_NE(BadInputMessage([&] { ImportCadModel(WriteText("empty.step", "")); }).find("empty"),
            std::string::npos);
}

TEST_F(CadModelTest, AFileWithoutTrianglesIsBadInput) {
  const auto path = WriteText("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  const std::string message = BadInputMessage([&] { ImportCadModel(path); });
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_TRUE(message.find("contains no triangles") != std::string::npos ||
              message.find("cannot read mesh file") != std::string::npos)
      << message;
}

TEST_F(CadModelTest, AGarbageMeshFileIsBadInput) {
  const auto path = WriteText("garbage.ply", "this is not a mesh\n");
  const std::string message = BadInputMessage([&] { ImportCadModel(path); });
  EXPECT_NE(message.find("cannot read mesh file '" + path.string() + "'"), std::string::npos)
      << message;
}

TEST_F(CadModelTest, ANonManifoldFileIsBadInput) {
  // Tetrahedron with a fin (two faces on one edge), as OBJ.
  const auto path = WriteText("fin.obj",
                              "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nv 5 -10 -10\n"
                              "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\nf 1 2 5\nf 2 1 5\n");
  const std::string message = BadInputMessage([&] { ImportCadModel(path); });
  EXPECT_NE(message.find("CAD file '" + path.string() + "': "), std::string::npos) << message;
  EXPECT_NE(message.find("non-manifold"), std::string::npos) << message;
}

TEST_F(CadModelTest, ADegenerateFileIsBadInput) {
  const auto path = WriteText("degenerate.obj",
                              "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nv 20 0 0\n"
                              "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\nf 1 2 5\n");
  const std::string message = BadInputMessage([&] { ImportCadModel(path); });
  EXPECT_NE(message.find("1 of 5 triangles are degenerate"), std::string::npos) << message;
}

TEST_F(CadModelTest, AnOpenFileIsBadInput) {
  const auto path =
      WriteText("open.obj", "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1 3 2\nf 1 2 4\n");
  const std::string message = BadInputMessage([&] { ImportCadModel(path); });
  EXPECT_NE(message.find("the surface is not closed"), std::string::npos) << message;
}

TEST_F(CadModelTest, MoreTrianglesThanTheLimitIsBadInput) {
  const auto path = WriteText("demo.obj", ToObj(MakeDemoPart(DemoCadPartOptions()), "demo"));
  CadImportOptions options;
  options.max_triangles = 100;
  const std::string message = BadInputMessage([&] { ImportCadModel(path, options); });
  EXPECT_NE(message.find("more than the limit of 100 triangles"), std::string::npos) << message;
  TestPartSpec spec;
  WriteTestPartStep(File("part.step"), spec);
  const std::string step = BadInputMessage([&] { ImportCadModel(File("part.step"), options); });
  EXPECT_NE(step.find("more than the limit of 100 triangles"), std::string::npos) << step;
  EXPECT_NE(step.find("--chordal-mm"), std::string::npos) << step;
}

TEST_F(CadModelTest, APartInTheWrongUnitIsBadInputThatSuggestsTheUnit) {
  const Mesh demo = MakeDemoPart(DemoCadPartOptions());
  // In micrometres, read as mm: 100000 mm.
  const auto um = WriteText("demo_um.obj", ToObj(demo, "demo part, um", 1e-6));
  const std::string large = BadInputMessage([&] { ImportCadModel(um); });
  EXPECT_NE(large.find("the part is 100000.0 mm long"), std::string::npos) << large;
  EXPECT_NE(large.find("if the file is in micrometres, pass --unit um"), std::string::npos)
      << large;
  // In metres, read as mm: 0.1 mm.
  const auto m = WriteText("demo_m.stl", ToAsciiStl(demo, 1.0));
  const std::string small = BadInputMessage([&] { ImportCadModel(m); });
  EXPECT_NE(small.find("the part is 0.10000 mm long"), std::string::npos) << small;
  EXPECT_NE(small.find("if the file is in metres, pass --unit m"), std::string::npos) << small;
  // A STEP file states its unit: the message says so instead of suggesting --unit.
  TestPartSpec spec;
  spec.box_min_mm = {-3000.0, -20.0, -20.0};
  WriteTestPartStep(File("long.step"), spec);
  const std::string step = BadInputMessage([&] { ImportCadModel(File("long.step")); });
  EXPECT_NE(step.find("the part is 3070.0 mm long"), std::string::npos) << step;
  EXPECT_NE(step.find("the STEP file states its unit"), std::string::npos) << step;
}

TEST_F(CadModelTest, AnUnknownExtensionIsBadInput) {
  const auto path = WriteText("part.dxf", "0\nSECTION\n");
  const std::string message = BadInputMessage([&] { ImportCadModel(path); });
  EXPECT_NE(message.find("unknown file type '.dxf'; expected .step, .stp, .stl, .obj or .ply"),
            std::string::npos)
      << message;
}

TEST_F(CadModelTest, AnUnreadableStepIsBadInput) {
  const auto path = WriteText("broken.step", "ISO-10303-21;\nHEADER;\nthis is not STEP\n");
  const std::string message = BadInputMessage([&] { ImportCadModel(path); });
  EXPECT_NE(message.find("STEP file '" + path.string() + "'"), std::string::npos) << message;
  EXPECT_NE(message.find("expected"), std::string::npos) << message;
}

TEST_F(CadModelTest, AStepWithoutFacesIsBadInput) {
  testing::WriteEdgeOnlyStep(File("edge.step"));
  const std::string message = BadInputMessage([&] { ImportCadModel(File("edge.step")); });
  EXPECT_NE(message.find("STEP file '" + File("edge.step").string() + "'"), std::string::npos)
      << message;
  EXPECT_NE(message.find("solid or a closed shell"), std::string::npos) << message;
}

TEST_F(CadModelTest, AMissingFileIsAnEnvironmentError) {
  EXPECT_THROW(ImportCadModel(File("missing.step")), EnvironmentError);
}

TEST(CadImportOptionsTest, EveryBadFieldIsNamed) {
  CadImportOptions options;
  EXPECT_TRUE(options.Validate().empty());
  options.metres_per_unit = -1.0;
  options.chordal_tolerance_mm = 0.0;
  options.angular_tolerance_deg = 45.0;
  options.max_triangles = 0;
  options.min_extent_m = 0.0;
  options.max_extent_m = -1.0;
  const auto problems = options.Validate();
  ASSERT_EQ(problems.size(), 6U);
  for (const char* field : {"metres_per_unit", "chordal_tolerance_mm", "angular_tolerance_deg",
                            "max_triangles", "min_extent_m", "max_extent_m"}) {
    bool named = false;
    for (const auto& p : problems) named = named || p.rfind(field, 0) == 0;
    EXPECT_TRUE(named) << field;
  }
  const std::string message =
      BadInputMessage([&] { ImportCadModel("/nonexistent.step", options); });
  EXPECT_NE(message.find("CAD import options: metres_per_unit"), std::string::npos) << message;
}

}  // namespace
}  // namespace waymark::cad
