// SPDX-License-Identifier: GPL-3.0-or-later
// SBM-ECT's rim stage on simulator renders of the demo part (the real part drawn, the CAD model's
// holes given), from the true pose: subpixel rim points of both chamfer rings, the ellipse, the
// centre triangulated with and without the perspective correction of the ellipse centre, against
// the ground truth; and a hole under grazing light.

#include <gtest/gtest.h>

#include <cstdio>

#include "engine/cad/cad_model.h"
#include "engine/detection/refinement_test_scene.h"
#include "engine/detection/stereo_geometry_impl.h"

namespace waymark::detection {
namespace {

const cad::CadModel& DemoCad() {
  static const cad::CadModel model =
      cad::ModelFromMesh(cad::MakeDemoPart(cad::DemoCadPartOptions()), "demo_part");
  return model;
}

struct RimResult {
  int hole = -1;
  internal::RimObservation rim_left, rim_right;
  std::optional<internal::RimEllipse> left, right;
  double coverage = 0.0;
  double error_corrected_mm = 1e9, error_uncorrected_mm = 1e9;
};

// One rim of the CAD model searched in both images from the true pose (as ECT does from the SBM
// poses, with the unsmoothed edge image).
RimResult RunRim(const testing::TestScene& scene, int hole_index) {
  const cad::CadModel& cad = DemoCad();
  const cad::HoleFeature& hole = cad.holes[static_cast<std::size_t>(hole_index)];
  RimResult r;
  r.hole = hole_index;
  EdgeOptions edge_options;
  edge_options.smoothing_sigma_px = 0.0;
  const EdgeImage left_edges(scene.left, edge_options);
  const EdgeImage right_edges(scene.right, edge_options);
  const Pose right_from_object = scene.rig.right_from_left() * scene.left_from_object;
  r.rim_left =
      internal::SearchRim(scene.left_camera, left_edges, scene.left_from_object, hole, &cad.mesh);
  r.rim_right =
      internal::SearchRim(scene.right_camera, right_edges, right_from_object, hole, &cad.mesh);
  r.left = internal::FitRimEllipse(scene.left_camera, r.rim_left.found_raw_px);
  r.right = internal::FitRimEllipse(scene.right_camera, r.rim_right.found_raw_px);
  auto coverage = [](const internal::RimObservation& rim,
                     const std::optional<internal::RimEllipse>& fit) {
    return rim.visible > 0 && fit ? static_cast<double>(fit->fit.points) / rim.visible : 0.0;
  };
  r.coverage = std::min(coverage(r.rim_left, r.left), coverage(r.rim_right, r.right));
  if (!r.left || !r.right) return r;
  const Eigen::Vector3d truth = scene.left_from_object * hole.centre_m;
  // The correction starts from a centre 2 mm off, as an SBM pose could be.
  const Eigen::Vector3d start = truth + Eigen::Vector3d(0.001, -0.001, 0.002);
  const Eigen::Matrix3d rotation = scene.left_from_object.rotation();
  const auto corrected = internal::TriangulateRimCentre(
      scene.rig, r.left->conic_ideal, r.right->conic_ideal, rotation, start, hole, true);
  const auto plain = internal::TriangulateRimCentre(
      scene.rig, r.left->conic_ideal, r.right->conic_ideal, rotation, start, hole, false);
  if (corrected) {
    r.error_corrected_mm = 1000 * (corrected->triangulation.p_in_left - truth).norm();
  }
  if (plain) r.error_uncorrected_mm = 1000 * (plain->triangulation.p_in_left - truth).norm();
  return r;
}

void Print(const char* what, const RimResult& r) {
  const cad::HoleFeature& h = DemoCad().holes[static_cast<std::size_t>(r.hole)];
  std::printf(
      "[ info ] %s, rim r = %.2f mm z = %.1f mm: points %d/%d left %d/%d right, residual "
      "%.3f/%.3f px, semi-major %.2f px (projected %.2f), centre error %.4f mm corrected, "
      "%.4f mm uncorrected\n",
      what, 1000 * h.radius_m, 1000 * h.centre_m.z(), r.left ? r.left->fit.points : 0,
      r.rim_left.visible, r.right ? r.right->fit.points : 0, r.rim_right.visible,
      r.left ? r.left->fit.residual_px : -1.0, r.right ? r.right->fit.residual_px : -1.0,
      r.left ? r.left->fit.semi_major_px : -1.0, r.rim_left.model_semi_major_px,
      r.error_corrected_mm, r.error_uncorrected_mm);
}

testing::TestSceneOptions RealPartOptions() {
  testing::TestSceneOptions o;
  o.width_px = 1280;  // the chamfer is 2.7 px wide: both rings separate
  o.height_px = 1024;
  o.draw_cad = false;  // the real part: rounded edges, hole Ø -0.03 mm
  o.noise = true;
  // The realistic scene these numbers were measured in: cast shadows on (the shared test scene
  // turns them off by default for the refinement's exactness tests).
  o.shadows = true;
  return o;
}

TEST(EctRim, DemoCadHasBothChamferRingsOnTheFeatureAxis) {
  const cad::CadModel& cad = DemoCad();
  ASSERT_GE(cad.feature_hole, 0);
  const std::vector<int> rims = internal::CoaxialRims(cad, cad.feature_hole);
  ASSERT_GE(rims.size(), 2u);
  EXPECT_EQ(rims.front(), cad.feature_hole);
  EXPECT_NEAR(cad.holes[static_cast<std::size_t>(rims[0])].radius_m, 0.0045, 1e-6);
  bool inner = false;
  for (int i : rims)
    inner |= std::abs(cad.holes[static_cast<std::size_t>(i)].radius_m - 0.0035) < 1e-6;
  EXPECT_TRUE(inner);
}

TEST(EctRim, RimCentreOfTheRealPartAgainstGroundTruth) {
  const testing::TestScene scene = testing::MakeTestScene(RealPartOptions());
  const cad::CadModel& cad = DemoCad();
  std::optional<RimResult> best;
  for (int index : internal::CoaxialRims(cad, cad.feature_hole)) {
    const RimResult r = RunRim(scene, index);
    Print("scenario view", r);
    if (!best || r.coverage > best->coverage + 0.05) best = r;
  }
  ASSERT_TRUE(best && best->left && best->right);
  // The rim chosen is seen all round, fits its ellipse to a fraction of a pixel (noise 2 DN on
  // ~100 DN of contrast: ~0.05 px per point), at the size the pose predicts.
  EXPECT_GT(best->coverage, 0.9);
  EXPECT_LT(best->left->fit.residual_px, 0.15);
  EXPECT_LT(best->right->fit.residual_px, 0.15);
  EXPECT_NEAR(best->left->fit.semi_major_px, best->rim_left.model_semi_major_px, 0.3);
  // ~60 points at 0.05–0.08 px: the centre to ~0.015 px per image; at f = 1250 px, z = 0.47 m
  // and the Table 9 baseline that is ~0.03 mm in depth: bound 0.08 mm.
  EXPECT_LT(best->error_corrected_mm, 0.08);
}

TEST(EctRim, GrazingLightHidesPartOfTheRim) {
  testing::TestSceneOptions o = RealPartOptions();
  o.noise = false;
  testing::TestScene scene = testing::MakeTestScene(o);
  // Re-render the same view under one light 10° above the table, little ambient.
  sim::Scenario s = scene.scenario;
  s.lights.clear();
  sim::LightOptions grazing;
  grazing.direction = Eigen::Vector3d(1.0, 0.3, 0.18).normalized();
  grazing.intensity = 1.0;
  s.lights.push_back(grazing);
  s.ambient = 0.05;
  const sim::Scene world = sim::BuildScene(s);
  const sim::Renderer renderer(world, s.render);
  const Pose world_from_object = s.workstation.parts[0].world_from_object;
  const Pose world_from_left = world_from_object * scene.left_from_object.inverse();
  const Pose world_from_right = world_from_left * s.rig.left_from_right;
  auto expose = [&](const CameraModel& camera, const sim::CameraOptions& optics,
                    const Pose& world_from_camera) {
    return sim::ExposeImage(renderer.RenderOptics(camera, optics, world_from_camera), s.noise,
                            s.exposure.exposure_us, s.exposure.gain_db, s.exposure.electrons_per_us,
                            3);
  };
  scene.left = expose(scene.left_camera, s.rig.left, world_from_left);
  scene.right = expose(scene.right_camera, s.rig.right, world_from_right);
  const cad::CadModel& cad = DemoCad();
  double best = 0.0;
  for (int index : internal::CoaxialRims(cad, cad.feature_hole)) {
    const RimResult r = RunRim(scene, index);
    Print("grazing light", r);
    best = std::max(best, r.coverage);
  }
  // ObjectDetector raises shadowed_chamfer below FlagLimits::min_rim_coverage (0.7).
  EXPECT_LT(best, FlagLimits{}.min_rim_coverage);
}

TEST(EctRim, TiltedViewsBiasTheNearSide) {
  // Measured, not a target: looking 20° into the hole, the near side's chamfer is foreshortened
  // until its two rings merge within the edge operator and the rim points there move outwards.
  testing::TestSceneOptions o = RealPartOptions();
  o.tilt_deg = 20.0;
  const testing::TestScene scene = testing::MakeTestScene(o);
  const cad::CadModel& cad = DemoCad();
  for (int index : internal::CoaxialRims(cad, cad.feature_hole)) {
    const RimResult r = RunRim(scene, index);
    Print("tilt 20°", r);
    if (r.coverage > 0.9) {
      EXPECT_LT(r.error_corrected_mm, 0.5);
    }
  }
}

}  // namespace
}  // namespace waymark::detection
