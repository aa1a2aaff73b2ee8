// SPDX-License-Identifier: GPL-3.0-or-later
// HandEyeSession with the kinematic identification (issue 15): a live session on the simulated
// UR10 with its default geometry errors, the plate marks projected through the true rig from
// where the camera really is; the identified kinematics replace the nominal ones when they
// predict the held-out views better, the verdict says so, and the store keeps them.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <random>

#include "engine/calibration/synthetic_views_test_util.h"
#include "engine/core/errors.h"
#include "engine/sim/sim_robot.h"
#include "engine/store/sqlite_store.h"
#include "engine/workflows/hand_eye_session.h"
#include "engine/workflows/hand_eye_store.h"

namespace waymark::workflows {
namespace {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout

// Projects the plate through the true rig from the robot's true flange pose.
class TrueObserver final : public HandEyeObserver {
 public:
  TrueObserver(const sim::SimulatedRobot& robot, const StereoRig& rig,
               const std::vector<Eigen::Vector3d>& points)
      : robot_(robot), rig_(rig), points_(points) {}
  bool Observe(HandEyeViewInput& view, std::string& why) override {
    const Pose c = (robot_.TrueBaseFromFlange().WithFrames({}, {}) * TrueX()).inverse() * TrueZ();
    view.left = calibration::Observe(rig_.left(), c, points_, 0.05, rng_);
    view.right = calibration::Observe(rig_.right(), TrueRightFromLeft() * c, points_, 0.05, rng_);
    if (view.left.point_ids.size() < points_.size() ||
        view.right.point_ids.size() < points_.size()) {
      why = "plate not fully inside both images";
      return false;
    }
    return true;
  }

 private:
  const sim::SimulatedRobot& robot_;
  const StereoRig& rig_;
  std::vector<Eigen::Vector3d> points_;
  std::mt19937_64 rng_{17};
};

// Start joints: the left camera 450 mm above the plate, looking down.
robot::JointVector StartJoints() {
  const Pose shift(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.057, 0.0, 0.0));
  const Pose flange = TrueZ() * (shift * LookAt(0.0, 0.0, 0.0, 0.45)).inverse() * TrueX().inverse();
  const robot::NearestIkResult ik = robot::Ur10Kinematics{}.NearestSolution(
      flange.WithFrames(Frame::Base(), Frame::Flange()), sim::HomeJoints());
  EXPECT_EQ(ik.status, robot::IkStatus::kSolved) << ik.message;
  return ik.solution.joints;
}

// The X a camera on the flange can reach: the true X moved by the true joint-6 DH errors
// (kinematic_identification.h holds them at nominal).
Pose ReachableX(const robot::DhParameters& truth) {
  const robot::DhParameters n = robot::DhParameters::NominalUr10();
  const auto dh = [](double theta, double d, double a, double alpha) {
    return Pose(Eigen::Isometry3d(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ())) *
                Eigen::Translation3d(0, 0, d) * Eigen::Translation3d(a, 0, 0) *
                Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
  };
  return dh(0.0, n.d[5], n.a[5], n.alpha[5]).inverse() *
         dh(truth.theta_offset[5] - n.theta_offset[5], truth.d[5], truth.a[5], truth.alpha[5]) *
         TrueX();
}

const VerdictReason* FindReason(const Verdict& verdict, const std::string& rule) {
  for (const VerdictReason& r : verdict.reasons()) {
    if (r.rule == rule) return &r;
  }
  return nullptr;
}

HandEyeSessionResult RunLiveIdentified(sim::SimulatedRobot& robot, int poses) {
  const StereoRig rig{TrueLeft(), TrueRight(), TrueRightFromLeft()};
  PlateDescription plate;
  HandEyeSessionOptions options;
  options.plan.pose_count = poses;
  options.identify_kinematics = true;
  HandEyeSession session(rig, plate, options);
  TrueObserver observer(robot, rig, plate.Points());
  // The mechanical drawing's X: a few mm and degrees off.
  const Pose nominal_x =
      Pose::FromTranslationRotationVector({0.003, -0.002, 0.002}, {0.02, -0.01, 0.03}) * TrueX();
  const HandEyeRobotSetup setup{nominal_x, robot::Ur10Kinematics{},
                                [&robot](double s) { robot.AdvanceClock(s); }};
  return session.RunLive(robot, observer, setup);
}

TEST(HandEyeSessionKinematics, LiveIdentificationReplacesTheNominalKinematicsAndIsSaved) {
  sim::SimulatedRobot robot(sim::RobotErrorOptions{}, 2, StartJoints());
  const HandEyeSessionResult r = RunLiveIdentified(robot, 40);
  ASSERT_EQ(r.status, HandEyeSessionStatus::kOk) << r.message;
  ASSERT_TRUE(r.identification.has_value());
  const KinematicIdentificationResult& id = *r.identification;
  ASSERT_TRUE(id.IsUsable()) << id.message;
  EXPECT_TRUE(r.kinematics_identified);
  ASSERT_TRUE(r.nominal_kinematics_calibration.has_value());
  // Every view carries its joints; the chain errors are those of the identified model.
  for (const HandEyeSessionView& v : r.views) {
    if (v.accepted) {
      EXPECT_TRUE(v.joints.has_value()) << v.index;
    }
  }
  EXPECT_LT(r.calibration.mean_chain_translation_mm,
            r.nominal_kinematics_calibration->mean_chain_translation_mm);
  // Held-out views: the robot's ±1 mm with the nominal model, the repeatability (0.1 mm) after.
  EXPECT_LT(id.held_out_after.rms_mm, 0.5 * id.held_out_before.rms_mm);
  // X against ground truth: closer than with the nominal kinematics.
  const Pose reachable = ReachableX(robot.error_model().true_dh());
  const PoseDifference before =
      Difference(r.nominal_kinematics_calibration->flange_from_camera.WithFrames({}, {}), TrueX());
  const PoseDifference after =
      Difference(r.calibration.flange_from_camera.WithFrames({}, {}), reachable);
  EXPECT_LT(after.translation_m, before.translation_m);
  EXPECT_LT(after.rotation_rad, before.rotation_rad);
  const VerdictReason* reason = FindReason(r.verdict, "handeye.kinematics");
  ASSERT_NE(reason, nullptr) << r.verdict.Report();
  EXPECT_EQ(reason->level, VerdictLevel::kGood) << reason->message;
  EXPECT_NE(reason->message.find("identified kinematics"), std::string::npos) << reason->message;

  // Saved with the hand-eye, read back as the same DH parameters.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("waymark_kinematics_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    auto store = store::OpenSqliteStore(dir / "store.db");
    HandEyeSaveOptions save;
    save.robot_serial = "UR10-sim";
    save.rig_serial = "rig-sim";
    const SavedHandEye saved = SaveHandEyeCalibration(*store, r, save);
    const auto back = store->HandEyeCalibration(saved.id);
    ASSERT_TRUE(back.has_value());
    EXPECT_NE(back->method.find("+kinematics"), std::string::npos) << back->method;
    const robot::DhParameters dh = KinematicsOf(*back);
    EXPECT_EQ(dh.a, r.kinematics.a);
    EXPECT_EQ(dh.d, r.kinematics.d);
    EXPECT_EQ(dh.alpha, r.kinematics.alpha);
    EXPECT_EQ(dh.theta_offset, r.kinematics.theta_offset);
    store::HandEyeCalibrationRecord broken = *back;
    broken.kinematics_json = "{\"a\": [1]}";
    EXPECT_THROW(KinematicsOf(broken), BadInput);
  }
  std::filesystem::remove_all(dir);
}

TEST(HandEyeSessionKinematics, ViewsWithoutJointsKeepTheNominalKinematicsAndSayWhy) {
  sim::SimulatedRobot robot(sim::RobotErrorOptions{}, 3, StartJoints());
  HandEyeSessionResult live = RunLiveIdentified(robot, 20);
  ASSERT_EQ(live.status, HandEyeSessionStatus::kOk) << live.message;
  // The same views handed in without their joints (a capture directory has none).
  std::vector<HandEyeViewInput> views;
  for (const HandEyeSessionView& v : live.views) {
    HandEyeViewInput in;
    in.base_from_flange = v.base_from_flange;
    in.left = v.left;
    in.right = v.right;
    in.rejection = v.accepted ? "" : v.rejection;
    views.push_back(in);
  }
  HandEyeSessionOptions options;
  options.identify_kinematics = true;
  const StereoRig rig{TrueLeft(), TrueRight(), TrueRightFromLeft()};
  HandEyeSession session(rig, PlateDescription{}, options);
  const HandEyeSessionResult r = session.Solve(views);
  ASSERT_EQ(r.status, HandEyeSessionStatus::kOk) << r.message;
  ASSERT_TRUE(r.identification.has_value());
  EXPECT_EQ(r.identification->status, KinematicIdentificationStatus::kInvalidInput);
  EXPECT_FALSE(r.kinematics_identified);
  EXPECT_FALSE(r.nominal_kinematics_calibration.has_value());
  const VerdictReason* reason = FindReason(r.verdict, "handeye.kinematics");
  ASSERT_NE(reason, nullptr);
  EXPECT_EQ(reason->level, VerdictLevel::kUsable);
  EXPECT_NE(reason->message.find("no reported joints"), std::string::npos) << reason->message;
}

TEST(HandEyeSessionKinematics, BadIdentificationOptionsAreNamed) {
  HandEyeSessionOptions options;
  options.identification.holdout_fraction = 0.9;
  options.identification.position_sigma_mm = -1.0;
  const StereoRig rig{TrueLeft(), TrueRight(), TrueRightFromLeft()};
  try {
    HandEyeSession session(rig, PlateDescription{}, options);
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("identification.holdout_fraction"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("identification.position_sigma_mm"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace waymark::workflows
