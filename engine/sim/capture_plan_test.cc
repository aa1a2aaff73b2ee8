// SPDX-License-Identifier: GPL-3.0-or-later
// The stereo capture planner: every placement seen whole by both cameras for the thesis rig, a
// 16 mm lens on a 3.45 µm sensor (issue 12: the old placements missed the plate in 13 of 20 views)
// and a wide-angle lens; thesis 5.2's flat/tilted split; impossible requests and bad options.

#include "engine/sim/capture_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/pattern/boards.h"

namespace waymark::sim {
namespace {

Scenario WithLens(double focal_length_mm, double pixel_size_um) {
  Scenario s = DefaultScenario();
  for (CameraOptions* c : {&s.rig.left, &s.rig.right}) {
    c->focal_length_mm = focal_length_mm;
    c->pixel_size_um = pixel_size_um;
  }
  return s;
}

pattern::PlanarPattern CirclePlate() {
  return pattern::MakeCalibrationPlate(pattern::CalibrationPlateOptions{}, 1, "plate");
}

// The placements `waymark-cli sim capture` used before the planner (plate spread around a point
// half a baseline right of the left camera's axis, 420–480 mm, tilts up to ±35° about x and y),
// kept here to count what they missed.
std::vector<Pose> OldLeftFromPlate(int views, std::uint64_t seed, double half_baseline_m) {
  Random rng(MixSeed(seed, HashName("sim capture stereo")));
  std::vector<Pose> poses;
  for (int k = 0; k < views; ++k) {
    const bool flat = k < (views + 2) / 3;
    const double tilt_x = flat ? 0.0 : rng.Uniform(-35.0, 35.0);
    const double tilt_y = flat ? 0.0 : rng.Uniform(-35.0, 35.0);
    const double spin = rng.Uniform(-180.0, 180.0);
    const double x = rng.Uniform(-0.15, 0.15);  // circle plates: spread over the whole image
    const double y = rng.Uniform(-0.11, 0.11);
    const double distance = rng.Uniform(0.42, 0.48);
    const Eigen::Matrix3d r =
        RotationFromEuler({RadFromDeg(tilt_x), RadFromDeg(tilt_y), RadFromDeg(spin)}) *
        Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Pose plate_from_left(r, r * Eigen::Vector3d(-half_baseline_m - x, -y, -distance));
    poses.push_back(plate_from_left.inverse());
  }
  return poses;
}

// Every placement seen whole by both cameras (checked again independently of the planner's own
// record), a third flat, tilts within the options, the centre inside the distance range.
void ExpectAllVisible(const Scenario& s, const pattern::PlanarPattern& plate,
                      const StereoCapturePlan& plan, const StereoCapturePlanOptions& options) {
  ASSERT_EQ(static_cast<int>(plan.placements.size()), options.view_count);
  int flat = 0;
  for (std::size_t k = 0; k < plan.placements.size(); ++k) {
    const PlannedPlacement& p = plan.placements[k];
    const PlacementVisibility v = CheckStereoPlacement(s, plate, p.left_from_plate, options);
    EXPECT_TRUE(v.visible) << "view " << k << ": " << v.problem;
    EXPECT_GE(v.left_margin_px, options.image_margin * s.rig.left.width_px) << "view " << k;
    EXPECT_GE(v.right_margin_px, options.image_margin * s.rig.right.width_px) << "view " << k;
    EXPECT_LE(v.max_view_angle_deg, options.max_view_angle_deg) << "view " << k;
    EXPECT_LE(v.max_blur_px, options.max_blur_px) << "view " << k;
    EXPECT_GE(p.distance_m, plan.near_m - 1e-12);
    EXPECT_LE(p.distance_m, plan.far_m + 1e-12);
    EXPECT_NEAR(p.left_from_plate.translation().z(), p.distance_m, 1e-9);
    EXPECT_LE(p.tilt_deg, options.max_tilt_deg + 1e-9);
    if (p.flat) {
      ++flat;
      EXPECT_EQ(p.tilt_deg, 0.0);
    }
  }
  EXPECT_EQ(flat, static_cast<int>(std::ceil(options.view_count / 3.0)));
}

// Share of the left image's width and height the plate centres span.
Eigen::Vector2d CentreSpread(const Scenario& s, const StereoCapturePlan& plan) {
  const CameraModel left = s.rig.left.Model();
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const auto& p : plan.placements) {
    const Eigen::Vector2d px = *left.Project(p.left_from_plate.translation());
    lo = lo.cwiseMin(px);
    hi = hi.cwiseMax(px);
  }
  return {(hi.x() - lo.x()) / left.width(), (hi.y() - lo.y()) / left.height()};
}

TEST(StereoCapturePlan, ThesisRigSeesTheWholePlateInEveryView) {
  const Scenario s = DefaultScenario();
  const pattern::PlanarPattern plate = CirclePlate();
  StereoCapturePlanOptions options;
  options.view_count = 20;
  const StereoCapturePlan plan = PlanStereoCapture(s, plate, options);
  ExpectAllVisible(s, plate, plan, options);
  // The plate centre inside the one-pixel depth of field (Eq. 12: 416–490 mm for this rig).
  EXPECT_NEAR(plan.near_m, s.rig.left.DepthOfFieldNearM(), 0.003);
  EXPECT_GT(plan.far_m, 0.48);
  // Coverage: the centres spread over most of the image, tilted views really tilted.
  const Eigen::Vector2d spread = CentreSpread(s, plan);
  EXPECT_GT(spread.x(), 0.5);
  EXPECT_GT(spread.y(), 0.5);
  double max_tilt = 0.0;
  for (const auto& p : plan.placements) max_tilt = std::max(max_tilt, p.tilt_deg);
  EXPECT_GT(max_tilt, 25.0);
  // Deterministic for a seed, different for another.
  const StereoCapturePlan again = PlanStereoCapture(s, plate, options);
  EXPECT_TRUE(again.placements[5].left_from_plate.IsApprox(plan.placements[5].left_from_plate));
  options.seed = 2;
  const StereoCapturePlan other = PlanStereoCapture(s, plate, options);
  EXPECT_FALSE(
      other.placements[5].left_from_plate.IsApprox(plan.placements[5].left_from_plate, 1e-3, 1e-3));
}

TEST(StereoCapturePlan, SixteenMillimetreLensOnSmallPixelsSeesThePlateInAllTwentyViews) {
  const Scenario s = WithLens(16.0, 3.45);
  const pattern::PlanarPattern plate = CirclePlate();
  StereoCapturePlanOptions options;
  options.view_count = 20;
  // Before: the old placements of the case (seed 1, 20 views).
  const double half_baseline = 0.5 * s.rig.left_from_right.translation().norm();
  int old_seen = 0;
  for (const Pose& pose : OldLeftFromPlate(20, s.seed, half_baseline)) {
    // Seen whole, no margin, no blur limit: the most generous reading of "shows the plate".
    StereoCapturePlanOptions generous = options;
    generous.image_margin = 0.0;
    generous.max_blur_px = 1e9;
    generous.max_view_angle_deg = 89.0;
    old_seen += CheckStereoPlacement(s, plate, pose, generous).visible ? 1 : 0;
  }
  std::cout << "old placements, 16 mm / 3.45 um: " << old_seen << " of 20 show the whole plate\n";
  EXPECT_LE(old_seen, 10);
  // Now: all twenty, inside the shallow depth of field (435–466 mm at f/5.6).
  const StereoCapturePlan plan = PlanStereoCapture(s, plate, options);
  ExpectAllVisible(s, plate, plan, options);
  EXPECT_GT(plan.near_m, 0.43);
  EXPECT_LT(plan.far_m, 0.47);
  std::cout << plan.summary << "\n";
}

TEST(StereoCapturePlan, WideAngleLensKeepsThePlateLargeEnoughAndVisible) {
  Scenario s = WithLens(4.0, 5.0);  // fx 800 px: 1.4 m wide at 450 mm
  for (CameraOptions* c : {&s.rig.left, &s.rig.right}) {
    c->distortion = {-0.2, 0.04, 0.0, 0.0, 0.0};  // barrel, monotonic over the whole image
  }
  const pattern::PlanarPattern plate = CirclePlate();
  StereoCapturePlanOptions options;
  options.view_count = 15;
  const StereoCapturePlan plan = PlanStereoCapture(s, plate, options);
  ExpectAllVisible(s, plate, plan, options);
  // The plate is tiny at 450 mm; the planner stays where it fills at least min_fill of the image
  // (or at the near end of the depth of field when that is farther).
  const double field_per_m =
      s.rig.left.height_px * s.rig.left.pixel_size_um * 1e-3 / s.rig.left.focal_length_mm;
  const double longer = plate.extent_max().x() - plate.extent_min().x();
  const double far_fill = longer / (options.min_fill * field_per_m);
  EXPECT_LE(plan.far_m, std::max(far_fill, 1.05 * std::max(s.rig.left.DepthOfFieldNearM(),
                                                           s.rig.right.DepthOfFieldNearM())) +
                            1e-9);
  EXPECT_GT(CentreSpread(s, plan).x(), 0.4);
}

TEST(StereoCapturePlan, ChessboardAndCharucoBoardsFitTheSixteenMillimetreRig) {
  const Scenario s = WithLens(16.0, 3.45);
  StereoCapturePlanOptions options;
  options.view_count = 9;
  const pattern::PlanarPattern chessboard =
      pattern::MakeChessboard(pattern::ChessboardOptions{}, 1, "chessboard");
  ExpectAllVisible(s, chessboard, PlanStereoCapture(s, chessboard, options), options);
  const pattern::PlanarPattern charuco =
      pattern::MakeCharucoBoard(pattern::CharucoOptions{}, 1, "charuco");
  ExpectAllVisible(s, charuco, PlanStereoCapture(s, charuco, options), options);
}

TEST(StereoCapturePlan, WithoutDefocusOnlyTheFillBoundsTheDistance) {
  Scenario s = WithLens(16.0, 3.45);
  s.render.defocus = false;
  const pattern::PlanarPattern plate = CirclePlate();
  StereoCapturePlanOptions options;
  options.view_count = 6;
  const StereoCapturePlan plan = PlanStereoCapture(s, plate, options);
  ExpectAllVisible(s, plate, plan, options);
  EXPECT_GT(plan.far_m - plan.near_m, 0.2);  // much more than the 31 mm depth of field
}

TEST(StereoCapturePlan, PlateLargerThanTheSharedViewIsBadInputWithTheSizes) {
  const Scenario s = WithLens(16.0, 3.45);
  pattern::ChessboardOptions big;
  big.squares_x = 13;
  big.squares_y = 10;
  big.square_mm = 30.0;  // 410 x 320 mm with the border; the view at 466 mm is ~250 x 200 mm
  const pattern::PlanarPattern board = pattern::MakeChessboard(big, 1, "big_board");
  try {
    PlanStereoCapture(s, board, StereoCapturePlanOptions{});
    FAIL() << "an impossible plan was accepted";
  } catch (const BadInput& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("plate 'big_board' (410.0 x 320.0 mm with its border) cannot be seen whole "
                     "by both cameras"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("the cameras share a view of about"), std::string::npos) << m;
    EXPECT_NE(m.find("Use a smaller plate"), std::string::npos) << m;
    EXPECT_EQ(m.find(".cc:"), std::string::npos) << "no source location for people: " << m;
  }
}

TEST(StereoCapturePlan, CheckSaysWhichImageAndBorderThePlateMisses) {
  const Scenario s = DefaultScenario();
  const pattern::PlanarPattern plate = CirclePlate();
  // Flat, 450 mm away, centre 300 mm to the right: beyond the right border of both images.
  const Pose left_from_plate(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                             Eigen::Vector3d(0.30, 0.0, 0.45));
  const PlacementVisibility v = CheckStereoPlacement(s, plate, left_from_plate);
  EXPECT_FALSE(v.visible);
  EXPECT_LT(v.left_margin_px, 0.0);
  EXPECT_NE(v.problem.find("left image: the plate crosses the right border by"), std::string::npos)
      << v.problem;
  // Facing away from the cameras.
  const Pose away(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.05, 0.0, 0.45));
  const PlacementVisibility back = CheckStereoPlacement(s, plate, away);
  EXPECT_FALSE(back.visible);
  EXPECT_GT(back.max_view_angle_deg, 90.0);
}

TEST(StereoCapturePlan, BadOptionsListEveryProblem) {
  StereoCapturePlanOptions options;
  options.view_count = 0;
  options.min_tilt_deg = 50.0;  // above max_tilt_deg
  options.min_fill = 0.9;       // above max_fill
  const auto problems = options.Validate();
  ASSERT_EQ(problems.size(), 3u);
  try {
    PlanStereoCapture(DefaultScenario(), CirclePlate(), options);
    FAIL() << "bad options were accepted";
  } catch (const BadInput& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("view_count: must be in [1, 10000], got 0"), std::string::npos) << m;
    EXPECT_NE(m.find("min_tilt_deg"), std::string::npos) << m;
    EXPECT_NE(m.find("min_fill"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace waymark::sim
