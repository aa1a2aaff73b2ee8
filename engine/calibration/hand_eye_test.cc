// SPDX-License-Identifier: GPL-3.0-or-later
// Hand-eye round trips: a true flange_from_camera (like Table 34) and base_from_plate, robot poses
// that look at the plate from 15–35° tilts, stereo observations with noise; the estimate is
// compared with the truth.

#include "engine/calibration/hand_eye.h"

#include <gtest/gtest.h>

#include <iostream>

#include "engine/calibration/synthetic_views_test_util.h"

namespace waymark::calibration {
namespace {

struct Scene {
  StereoRig rig{TrueLeft(), TrueRight(), TrueRightFromLeft()};
  std::vector<Eigen::Vector3d> plate = PlatePoints();
  std::vector<Pose> true_base_from_flange;
  std::vector<HandEyePose> poses;
};

// The plate appears centred between the cameras: aim the left camera a little to the right.
Scene MakeScene(int count, std::uint64_t seed, double sigma_px = 0.05) {
  Scene s;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> tilt(15.0, 35.0);
  std::uniform_real_distribution<double> azimuth(-180.0, 180.0);
  std::uniform_real_distribution<double> roll(-30.0, 30.0);
  std::uniform_real_distribution<double> distance(0.43, 0.47);
  const Pose shift(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.057, 0.0, 0.0));
  for (int i = 0; i < count; ++i) {
    const Pose camera_from_plate =
        shift * LookAt(tilt(rng), azimuth(rng), roll(rng), distance(rng));
    const Pose base_from_flange = TrueZ() * camera_from_plate.inverse() * TrueX().inverse();
    s.true_base_from_flange.push_back(base_from_flange);
    HandEyePose p;
    p.base_from_flange = base_from_flange;
    p.left = Observe(s.rig.left(), camera_from_plate, s.plate, sigma_px, rng);
    p.right =
        Observe(s.rig.right(), TrueRightFromLeft() * camera_from_plate, s.plate, sigma_px, rng);
    s.poses.push_back(p);
  }
  return s;
}

TEST(HandEye, PerfectRobotTwentyPosesMeetsTheTarget) {
  const Scene s = MakeScene(20, 1);
  const HandEyeResult r = CalibrateHandEye(s.rig, s.plate, s.poses);
  ASSERT_TRUE(r.IsUsable()) << r.message;
  const PoseDifference dx = Difference(r.flange_from_camera, TrueX());
  const PoseDifference dz = Difference(r.base_from_plate, TrueZ());
  std::cout << "hand-eye (perfect robot, 20 poses): X error " << MmFromM(dx.translation_m)
            << " mm / " << DegFromRad(dx.rotation_rad) << " deg; Z error "
            << MmFromM(dz.translation_m) << " mm / " << DegFromRad(dz.rotation_rad)
            << " deg; chain mean " << r.mean_chain_translation_mm << " mm / "
            << r.mean_chain_rotation_deg << " deg; start " << r.initial_method << "\n";
  EXPECT_LT(MmFromM(dx.translation_m), 0.05);  // issue 6 target
  EXPECT_LT(DegFromRad(dx.rotation_rad), 0.01);
  EXPECT_LT(MmFromM(dz.translation_m), 0.05);
  EXPECT_EQ(r.flange_from_camera.target(), Frame::Flange());
  EXPECT_EQ(r.base_from_plate.source(), Frame::Plate());
  EXPECT_LT(r.rms_px, 2.0 * 0.05);
  ASSERT_EQ(r.flange_from_camera_std.size(), 6u);
  const Eigen::Vector3d t_err = r.flange_from_camera.translation() - TrueX().translation();
  for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(t_err[i]), 4.5 * r.flange_from_camera_std[3 + i]);
  EXPECT_TRUE(r.good_enough) << r.verdict.front();
  for (const HandEyeCandidate& c : r.candidates) {
    EXPECT_TRUE(c.valid || !c.rejection.empty()) << c.method;
    if (c.valid) {
      EXPECT_TRUE(std::isfinite(c.mean_chain_translation_mm)) << c.method;
    }
  }
  EXPECT_EQ(r.candidates.size(), 7u);
}

TEST(HandEye, RobotErrorsShowInTheChainAndAnOutlierPoseIsNamed) {
  Scene s = MakeScene(24, 2);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> t_noise(0.0, 0.0004);  // 0.4 mm
  std::normal_distribution<double> r_noise(0.0, RadFromDeg(0.05));
  for (std::size_t i = 0; i < s.poses.size(); ++i) {
    const Pose error = Pose::FromTranslationRotationVector(
        {t_noise(rng), t_noise(rng), t_noise(rng)}, {r_noise(rng), r_noise(rng), r_noise(rng)});
    s.poses[i].base_from_flange = s.true_base_from_flange[i] * error;
  }
  // Pose 5's reported pose belongs to another image: 15 mm off.
  s.poses[5].base_from_flange =
      Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.015, 0.0, 0.0)) *
      s.poses[5].base_from_flange;
  const HandEyeResult r = CalibrateHandEye(s.rig, s.plate, s.poses);
  ASSERT_TRUE(r.IsUsable()) << r.message;
  EXPECT_GT(r.mean_chain_translation_mm, 0.3);
  int flagged = 0;
  for (const ChainError& e : r.chain_errors) {
    if (e.outlier) {
      ++flagged;
      EXPECT_EQ(e.pose, 5);
    }
  }
  EXPECT_EQ(flagged, 1);
  EXPECT_FALSE(r.good_enough);
  bool named = false;
  for (const std::string& line : r.verdict) named |= line.find("(5)") != std::string::npos;
  EXPECT_TRUE(named);
}

// Robot errors larger than the stereo noise: the automatic refinement switches from image space
// to the robot-weighted loop (Eq. 85), which keeps the robot's orientation errors out of X.
TEST(HandEye, RobotPoseRefinementKeepsRobotErrorsOutOfX) {
  Scene s = MakeScene(24, 7);
  std::mt19937_64 rng(8);
  const double sigma_m = 0.0005;             // 0.5 mm per axis at the flange
  const double sigma_rad = RadFromDeg(0.1);  // 0.1° per axis
  std::normal_distribution<double> t_noise(0.0, sigma_m);
  std::normal_distribution<double> r_noise(0.0, sigma_rad);
  for (std::size_t i = 0; i < s.poses.size(); ++i) {
    const Pose error = Pose::FromTranslationRotationVector(
        {t_noise(rng), t_noise(rng), t_noise(rng)}, {r_noise(rng), r_noise(rng), r_noise(rng)});
    s.poses[i].base_from_flange = s.true_base_from_flange[i] * error;
  }
  HandEyeOptions image;
  image.refinement = HandEyeRefinement::kImageSpace;
  const HandEyeResult by_image = CalibrateHandEye(s.rig, s.plate, s.poses, image);
  const HandEyeResult by_auto = CalibrateHandEye(s.rig, s.plate, s.poses);
  ASSERT_TRUE(by_image.IsUsable()) << by_image.message;
  ASSERT_TRUE(by_auto.IsUsable()) << by_auto.message;
  EXPECT_EQ(by_image.refinement_used, HandEyeRefinement::kImageSpace);
  EXPECT_EQ(by_auto.refinement_used, HandEyeRefinement::kRobotPose);
  const PoseDifference di = Difference(by_image.flange_from_camera, TrueX());
  const PoseDifference da = Difference(by_auto.flange_from_camera, TrueX());
  std::cout << "robot errors 0.5 mm / 0.1 deg, 24 poses: X error image space "
            << MmFromM(di.translation_m) << " mm / " << DegFromRad(di.rotation_rad)
            << " deg; robot pose " << MmFromM(da.translation_m) << " mm / "
            << DegFromRad(da.rotation_rad) << " deg\n";
  // Least squares over 24 poses: rotation about sigma / sqrt(24) per axis (0.02°, norm 0.035°);
  // translation sigma * sqrt(3) / (sqrt(24) * sin(tilt spread ~30°)) = 0.35 mm plus the
  // rotation error's 0.5 m lever arm (0.15 mm). Bounds: about three and 2.5 times that.
  EXPECT_LT(DegFromRad(da.rotation_rad), 0.1);
  EXPECT_LT(MmFromM(da.translation_m), 1.2);
  EXPECT_LT(da.rotation_rad, di.rotation_rad);
  EXPECT_LT(da.translation_m, di.translation_m);
  // The verdict says the robot, not the cameras, limits the result.
  bool robot_named = false;
  for (const std::string& line : by_auto.verdict) {
    robot_named |= line.find("robot's absolute accuracy") != std::string::npos;
  }
  EXPECT_TRUE(robot_named);

  // A perfect robot: the image-space optimum is kept.
  const Scene perfect = MakeScene(20, 1);
  EXPECT_EQ(CalibrateHandEye(perfect.rig, perfect.plate, perfect.poses).refinement_used,
            HandEyeRefinement::kImageSpace);
}

// A tilted wrist-3 axis (the error the robot-pose refinement can model): the flange really sits
// at reported * Rz(-q6) R(tilt) Rz(q6). Estimated jointly, it is recovered and kept out of X.
TEST(HandEye, WristAxisTiltIsEstimatedWhenAsked) {
  Scene s = MakeScene(24, 9);
  const Eigen::Vector3d tilt(RadFromDeg(0.5), RadFromDeg(-0.3), 0.0);
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> q6(-kPi, kPi);
  std::normal_distribution<double> t_noise(0.0, 0.0002);  // 0.2 mm of other robot error
  for (std::size_t i = 0; i < s.poses.size(); ++i) {
    const double q = q6(rng);
    const Eigen::Matrix3d rz = Eigen::AngleAxisd(q, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Pose e_f(rz.transpose() * RotationFromRotationVector(tilt) * rz, Eigen::Vector3d::Zero());
    const Pose other(Eigen::Matrix3d::Identity(),
                     Eigen::Vector3d(t_noise(rng), t_noise(rng), t_noise(rng)));
    s.poses[i].base_from_flange = s.true_base_from_flange[i] * e_f.inverse() * other;
    s.poses[i].joint6_rad = q;
  }
  HandEyeOptions with_tilt;
  with_tilt.estimate_wrist_axis_tilt = true;
  const HandEyeResult plain = CalibrateHandEye(s.rig, s.plate, s.poses);
  const HandEyeResult tilted = CalibrateHandEye(s.rig, s.plate, s.poses, with_tilt);
  ASSERT_TRUE(plain.IsUsable()) << plain.message;
  ASSERT_TRUE(tilted.IsUsable()) << tilted.message;
  ASSERT_TRUE(tilted.wrist_axis_tilt_deg.has_value());
  EXPECT_FALSE(plain.wrist_axis_tilt_deg.has_value());
  const PoseDifference dp = Difference(plain.flange_from_camera, TrueX());
  const PoseDifference dt = Difference(tilted.flange_from_camera, TrueX());
  std::cout << "wrist tilt 0.5/-0.3 deg: estimated " << tilted.wrist_axis_tilt_deg->transpose()
            << " deg; X error without " << MmFromM(dp.translation_m) << " mm / "
            << DegFromRad(dp.rotation_rad) << " deg, with " << MmFromM(dt.translation_m) << " mm / "
            << DegFromRad(dt.rotation_rad) << " deg\n";
  // The remaining robot error (0.2 mm per axis, no rotation) leaves the tilt to about
  // 0.2 mm / (24^0.5 * 0.45 m lever) ~ 0.005°; bound 0.03°.
  EXPECT_NEAR(tilted.wrist_axis_tilt_deg->x(), 0.5, 0.03);
  EXPECT_NEAR(tilted.wrist_axis_tilt_deg->y(), -0.3, 0.03);
  EXPECT_LT(DegFromRad(dt.rotation_rad), 0.05);
  EXPECT_LT(dt.rotation_rad, dp.rotation_rad);

  // Asked for, but the joints are missing: not estimated, and the verdict says why.
  std::vector<HandEyePose> no_joints = s.poses;
  no_joints[0].joint6_rad.reset();
  const HandEyeResult missing = CalibrateHandEye(s.rig, s.plate, no_joints, with_tilt);
  ASSERT_TRUE(missing.IsUsable()) << missing.message;
  EXPECT_FALSE(missing.wrist_axis_tilt_deg.has_value());
  bool said = false;
  for (const std::string& line : missing.verdict) said |= line.find("joint-6") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST(HandEye, BadInputGivesAClearStatus) {
  Scene s = MakeScene(12, 4);
  // Fewer than 3 poses.
  const std::vector<HandEyePose> two(s.poses.begin(), s.poses.begin() + 2);
  const HandEyeResult few = CalibrateHandEye(s.rig, s.plate, two);
  EXPECT_EQ(few.status, HandEyeStatus::kTooFewPoses);
  EXPECT_NE(few.message.find("2 of 2"), std::string::npos) << few.message;

  // Plate not seen in one pose: skipped and reported.
  std::vector<HandEyePose> missing = s.poses;
  missing[3].left = {};
  missing[3].right = {};
  const HandEyeResult skipped = CalibrateHandEye(s.rig, s.plate, missing);
  ASSERT_TRUE(skipped.IsUsable()) << skipped.message;
  EXPECT_EQ(skipped.unusable_poses, std::vector<int>{3});

  // All rotations about one axis (the optical axis spun, camera otherwise fixed).
  std::vector<HandEyePose> one_axis;
  std::mt19937_64 rng(5);
  for (int i = 0; i < 8; ++i) {
    const Pose camera_from_plate =
        Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.057, 0, 0)) *
        LookAt(20.0, 0.0, -25.0 + 7.0 * i, 0.45);
    HandEyePose p;
    p.base_from_flange = TrueZ() * camera_from_plate.inverse() * TrueX().inverse();
    p.left = Observe(s.rig.left(), camera_from_plate, s.plate, 0.05, rng);
    p.right = Observe(s.rig.right(), TrueRightFromLeft() * camera_from_plate, s.plate, 0.05, rng);
    one_axis.push_back(p);
  }
  const HandEyeResult degenerate = CalibrateHandEye(s.rig, s.plate, one_axis);
  EXPECT_EQ(degenerate.status, HandEyeStatus::kDegenerateMotion) << degenerate.message;
  EXPECT_NE(degenerate.message.find("second, different axis"), std::string::npos);

  HandEyeOptions bad;
  bad.min_poses = 1;
  bad.outlier_factor = 0.5;
  EXPECT_EQ(bad.Validate().size(), 2u);
  HandEyeOptions bad_sigma;
  bad_sigma.robot_sigma_mm = 0.0;
  bad_sigma.robot_sigma_deg = -1.0;
  bad_sigma.max_image_rms_px = 0.0;
  const auto sigma_problems = bad_sigma.Validate();
  ASSERT_EQ(sigma_problems.size(), 3u);
  EXPECT_NE(sigma_problems[0].find("max_image_rms_px"), std::string::npos);
  EXPECT_NE(sigma_problems[1].find("robot_sigma_mm"), std::string::npos);
  EXPECT_NE(sigma_problems[2].find("robot_sigma_deg"), std::string::npos);
  EXPECT_EQ(CalibrateHandEye(s.rig, s.plate, s.poses, bad).status, HandEyeStatus::kInvalidInput);
}

TEST(HandEye, PlatePoseFromStereoMatchesTruth) {
  const Scene s = MakeScene(1, 6, 0.0);
  const Pose camera_from_plate = (s.true_base_from_flange[0] * TrueX()).inverse() * TrueZ();
  const auto estimate = PlatePoseFromStereo(s.rig, s.plate, s.poses[0].left, s.poses[0].right);
  ASSERT_TRUE(estimate.has_value());
  EXPECT_TRUE(estimate->IsApprox(camera_from_plate, 1e-9, 1e-9));
  EXPECT_FALSE(PlatePoseFromStereo(s.rig, s.plate, {}, {}).has_value());
}

TEST(MotionAxisSpread, ParallelAxesGiveNoSpreadAndAQuarterTurnBetweenAxesGivesNinety) {
  const auto about = [](const Eigen::Vector3d& axis, double deg) {
    return Pose(Eigen::AngleAxisd(RadFromDeg(deg), axis.normalized()).toRotationMatrix(),
                Eigen::Vector3d::Zero());
  };
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  // Every motion about z (in either sense): one axis, nothing to resolve the rotation about it.
  EXPECT_NEAR(MotionAxisSpreadDeg({about(z, 0), about(z, 20), about(z, -15)}), 0.0, 1e-9);
  // One motion about z, one about x: the axes are 90 degrees apart.
  const Pose start = about(z, 0);
  EXPECT_NEAR(MotionAxisSpreadDeg({start, about(z, 20), about(Eigen::Vector3d::UnitX(), 20)}), 90.0,
              1e-6);
  // Motions below 2 degrees have no usable axis (1 deg about z, 1 deg about x, 1.4 deg between).
  EXPECT_NEAR(MotionAxisSpreadDeg({start, about(z, 1), about(Eigen::Vector3d::UnitX(), 1)}), 0.0,
              1e-9);
}

}  // namespace
}  // namespace waymark::calibration
