// SPDX-License-Identifier: GPL-3.0-or-later
// SBM-ECT's rim stage on simulator renders of the demo part (the real part drawn, the CAD hole
// given), from the true pose: subpixel rim points, the ellipse, the centre triangulated with and
// without the perspective correction of the ellipse centre, against the ground truth.

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "engine/detection/refinement_test_scene.h"
#include "engine/detection/stereo_geometry_impl.h"

namespace waymark::detection {
namespace {

// The demo part's rims (cad/mesh.h: Ø7 mm hole with a 1 mm 45° chamfer at the top face, the
// origin at the hole's centre): the outer chamfer ring, r = 4.5 mm in z = 0, and the inner one
// where the chamfer meets the bore, r = 3.5 mm in z = -1 mm.
cad::HoleFeature DemoRim(bool inner = true) {
  cad::HoleFeature hole;
  hole.centre_m = Eigen::Vector3d(0, 0, inner ? -0.001 : 0.0);
  hole.axis = Eigen::Vector3d::UnitZ();
  hole.radius_m = inner ? 0.0035 : 0.0045;
  return hole;
}

struct RimResult {
  std::optional<internal::RimEllipse> left, right;
  internal::RimObservation rim_left, rim_right;
  double error_corrected_mm = 1e9, error_uncorrected_mm = 1e9;
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();
};

RimResult RunRim(const testing::TestScene& scene, bool inner = true) {
  RimResult r;
  const cad::HoleFeature hole = DemoRim(inner);
  EdgeOptions eo;
  if (getenv("SIGMA")) eo.smoothing_sigma_px = atof(getenv("SIGMA"));
  const EdgeImage left_edges(scene.left, eo);
  const EdgeImage right_edges(scene.right, eo);
  const Pose right_from_object = scene.rig.right_from_left() * scene.left_from_object;
  r.rim_left = internal::SearchRim(scene.left_camera, left_edges, scene.left_from_object, hole);
  r.rim_right = internal::SearchRim(scene.right_camera, right_edges, right_from_object, hole);
  r.left = internal::FitRimEllipse(scene.left_camera, r.rim_left.found_raw_px);
  r.right = internal::FitRimEllipse(scene.right_camera, r.rim_right.found_raw_px);
  r.truth = scene.left_from_object * hole.centre_m;
  if (!r.left || !r.right) return r;
  const Eigen::Matrix3d rotation = scene.left_from_object.rotation();
  // Start the correction from a centre 2 mm off, as an SBM pose could be.
  const Eigen::Vector3d start = r.truth + Eigen::Vector3d(0.001, -0.001, 0.002);
  const auto corrected = internal::TriangulateRimCentre(
      scene.rig, r.left->conic_ideal, r.right->conic_ideal, rotation, start, hole, true);
  const auto plain = internal::TriangulateRimCentre(
      scene.rig, r.left->conic_ideal, r.right->conic_ideal, rotation, start, hole, false);
  {
    // debug: predicted ellipse centres from the truth vs fitted
    for (int side = 0; side < 2; ++side) {
      const Pose pose = side == 0 ? scene.left_from_object : right_from_object;
      const CameraModel& cam = side == 0 ? scene.left_camera : scene.right_camera;
      const auto& fit = side == 0 ? *r.left : *r.right;
      const Eigen::Vector3d c = pose * hole.centre_m;
      const Eigen::Vector3d n = pose.rotation() * hole.axis;
      const auto e = internal::ConicCentre(internal::ProjectedCircleConic(c, n, hole.radius_m));
      const Eigen::Vector2d predicted = internal::IdealFromNormalized(cam, *e);
      std::printf("[ debug ] side %d fitted-predicted centre %.3f %.3f px, offset %.3f px\n", side,
                  fit.conic_ideal.centre.x() - predicted.x(), fit.conic_ideal.centre.y() - predicted.y(),
                  cam.intrinsics().fx * internal::EllipseCentreOffset(c, n, hole.radius_m).norm());
    }
    if (corrected) {
      const Eigen::Vector3d d = 1000 * (corrected->triangulation.p_in_left - r.truth);
      std::printf("[ debug ] error vector %.3f %.3f %.3f mm, tri rms %.3f px\n", d.x(), d.y(), d.z(), corrected->triangulation.rms_px);
    }
  }
  if (corrected)
    r.error_corrected_mm = 1000 * (corrected->triangulation.p_in_left - r.truth).norm();
  if (plain) r.error_uncorrected_mm = 1000 * (plain->triangulation.p_in_left - r.truth).norm();
  return r;
}

TEST(EctRim, CentreOfTheRealPartsRimAgainstGroundTruth) {
  testing::TestSceneOptions o;
  o.width_px = 1280;
  o.height_px = 1024;
  o.draw_cad = getenv("DRAWCAD") != nullptr;
  o.noise = true;
  o.tilt_deg = atof(getenv("TILT"));
  const testing::TestScene scene = testing::MakeTestScene(o);
  for (bool inner : {false, true}) {
    const RimResult q = RunRim(scene, inner);
    std::printf("[ info ] %s ring: points %d / %d, %d / %d, residual %.3f / %.3f px, semi-major "
                "%.2f px (projected %.2f), error %.4f mm (uncorrected %.4f)\n",
                inner ? "inner" : "outer", q.left ? q.left->fit.points : 0, q.rim_left.visible,
                q.right ? q.right->fit.points : 0, q.rim_right.visible,
                q.left ? q.left->fit.residual_px : -1.0, q.right ? q.right->fit.residual_px : -1.0,
                q.left ? q.left->fit.semi_major_px : -1.0, q.rim_left.model_semi_major_px,
                q.error_corrected_mm, q.error_uncorrected_mm);
  }
  const RimResult r = RunRim(scene);
  ASSERT_TRUE(r.left.has_value());
  ASSERT_TRUE(r.right.has_value());
  std::printf(
      "[ info ] rim points left %d/%d right %d/%d, ellipse residual %.3f / %.3f px, "
      "semi-major %.2f px (projected rim %.2f px)\n",
      r.left->fit.points, r.rim_left.visible, r.right->fit.points, r.rim_right.visible,
      r.left->fit.residual_px, r.right->fit.residual_px, r.left->fit.semi_major_px,
      r.rim_left.model_semi_major_px);
  std::printf("[ info ] centre error corrected %.4f mm, uncorrected %.4f mm\n",
              r.error_corrected_mm, r.error_uncorrected_mm);
  // Most of the rim is found and fits its ellipse to a fraction of a pixel.
  EXPECT_GT(r.left->fit.points, 0.7 * r.rim_left.visible);
  EXPECT_GT(r.right->fit.points, 0.7 * r.rim_right.visible);
  EXPECT_LT(r.left->fit.residual_px, 0.3);
  EXPECT_LT(r.right->fit.residual_px, 0.3);
  EXPECT_NEAR(r.left->fit.semi_major_px, r.rim_left.model_semi_major_px, 0.5);
  // At f = 1250 px, z = 0.47 m and the Table 9 baseline a centre good to 0.05 px is
  // about 0.05 mm in depth; the rim centre must be within 0.1 mm of the truth.
  EXPECT_LT(r.error_corrected_mm, 0.1);
}

}  // namespace
}  // namespace waymark::detection
