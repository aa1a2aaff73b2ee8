// SPDX-License-Identifier: GPL-3.0-or-later
// HandEyeSession from handed-in views (projected plate marks through a known rig, a perfect
// robot), its verdict, its options check, and saving the result into the store (round trip).

#include "engine/workflows/hand_eye_session.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <random>

#include "engine/calibration/synthetic_views_test_util.h"
#include "engine/core/errors.h"
#include "engine/store/sqlite_store.h"
#include "engine/workflows/hand_eye_store.h"

namespace waymark::workflows {
namespace {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout

constexpr double kNoisePx = 0.05;

struct Scene {
  StereoRig rig{TrueLeft(), TrueRight(), TrueRightFromLeft()};
  PlateDescription plate;  // the circle-mark plate
  std::vector<HandEyeViewInput> views;
};

Scene MakeScene(int count, std::uint64_t seed) {
  Scene s;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> tilt(15.0, 35.0);
  std::uniform_real_distribution<double> azimuth(-180.0, 180.0);
  std::uniform_real_distribution<double> roll(-90.0, 90.0);
  std::uniform_real_distribution<double> distance(0.43, 0.47);
  const Pose shift(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.057, 0.0, 0.0));
  const auto points = s.plate.Points();
  for (int i = 0; i < count; ++i) {
    const Pose camera_from_plate =
        shift * LookAt(tilt(rng), azimuth(rng), roll(rng), distance(rng));
    HandEyeViewInput v;
    v.base_from_flange = TrueZ() * camera_from_plate.inverse() * TrueX().inverse();
    v.left = Observe(s.rig.left(), camera_from_plate, points, kNoisePx, rng);
    v.right =
        Observe(s.rig.right(), TrueRightFromLeft() * camera_from_plate, points, kNoisePx, rng);
    s.views.push_back(std::move(v));
  }
  return s;
}

const VerdictReason* FindReason(const Verdict& verdict, const std::string& rule) {
  for (const VerdictReason& r : verdict.reasons()) {
    if (r.rule == rule) return &r;
  }
  return nullptr;
}

TEST(HandEyeSessionSolve, HandedInViewsGiveTheTrueHandEyeAndAGoodVerdict) {
  Scene s = MakeScene(16, 3);
  s.views[4].left = {};  // the plate was not seen in view 4
  s.views[4].rejection = "left image: plate not found";
  HandEyeSession session(s.rig, s.plate);
  const HandEyeSessionResult r = session.Solve(s.views);
  ASSERT_EQ(r.status, HandEyeSessionStatus::kOk) << r.message;
  // 0.05 px on 49 marks at 450 mm: the plate pose to ~0.01 mm; X from 15 poses far below 0.05 mm.
  const PoseDifference dx = Difference(r.calibration.flange_from_camera, TrueX());
  EXPECT_LT(MmFromM(dx.translation_m), 0.05);
  EXPECT_LT(DegFromRad(dx.rotation_rad), 0.01);
  EXPECT_EQ(r.poses_with_plate, 15);
  ASSERT_EQ(r.views.size(), 16u);
  EXPECT_FALSE(r.views[4].accepted);
  EXPECT_EQ(r.views[4].rejection, "left image: plate not found");
  // Pose indices are view indices: view 4 has no chain error, view 15 has one.
  ASSERT_EQ(r.calibration.chain_errors.size(), 15u);
  EXPECT_EQ(r.calibration.chain_errors[4].pose, 5);
  EXPECT_EQ(r.calibration.chain_errors.back().pose, 15);
  for (int i = 0; i < 16; ++i) {
    if (i == 4) continue;
    EXPECT_TRUE(r.views[i].accepted) << i << ": " << r.views[i].rejection;
    ASSERT_TRUE(r.views[i].camera_from_plate.has_value());
    ASSERT_TRUE(r.views[i].chain.has_value());
  }
  EXPECT_TRUE(r.verdict.IsGood()) << r.verdict.Report();
  const VerdictReason* poses = FindReason(r.verdict, "handeye.good_poses");
  ASSERT_NE(poses, nullptr);
  EXPECT_EQ(poses->value, 15.0);
  EXPECT_EQ(poses->limit, 10.0);
  EXPECT_EQ(poses->unit, "poses");
  const VerdictReason* chain = FindReason(r.verdict, "handeye.chain_error_mm");
  ASSERT_NE(chain, nullptr);
  EXPECT_NE(chain->source.find("Eq. 87"), std::string::npos);
  EXPECT_NE(r.Report().find("flange_from_camera"), std::string::npos);
}

TEST(HandEyeSessionSolve, FewPosesAreOnlyUsable) {
  const Scene s = MakeScene(6, 5);
  HandEyeSession session(s.rig, s.plate);
  const HandEyeSessionResult r = session.Solve(s.views);
  ASSERT_EQ(r.status, HandEyeSessionStatus::kOk) << r.message;
  EXPECT_EQ(r.verdict.level(), VerdictLevel::kUsable) << r.verdict.Report();
  const VerdictReason* poses = FindReason(r.verdict, "handeye.good_poses");
  ASSERT_NE(poses, nullptr);
  EXPECT_EQ(poses->level, VerdictLevel::kUsable);
  EXPECT_EQ(poses->value, 6.0);
}

TEST(HandEyeSessionSolve, RobotPosesOfOtherImagesAreNotGoodEnough) {
  // Every robot pose paired with the next view's images: the loop does not close by far more than
  // the robot's accuracy (the robot-pose refinement takes over; its residual is centimetres).
  Scene s = MakeScene(14, 7);
  const Pose first = s.views.front().base_from_flange;
  for (std::size_t i = 0; i + 1 < s.views.size(); ++i) {
    s.views[i].base_from_flange = s.views[i + 1].base_from_flange;
  }
  s.views.back().base_from_flange = first;
  HandEyeSession session(s.rig, s.plate);
  const HandEyeSessionResult r = session.Solve(s.views);
  EXPECT_FALSE(r.verdict.IsUsable()) << r.verdict.Report();
}

TEST(HandEyeSessionSolve, TooFewViewsFail) {
  const Scene s = MakeScene(2, 9);
  HandEyeSession session(s.rig, s.plate);
  const HandEyeSessionResult r = session.Solve(s.views);
  EXPECT_EQ(r.status, HandEyeSessionStatus::kSolveFailed);
  EXPECT_EQ(r.verdict.level(), VerdictLevel::kNotGoodEnough);
  ASSERT_NE(FindReason(r.verdict, "handeye.solve"), nullptr);
}

TEST(HandEyeSessionOptions, EveryBadOptionIsNamed) {
  HandEyeSessionOptions o;
  o.settle_s = -1.0;
  o.rules.good_poses = 1;
  o.plan.pose_count = 0;
  EXPECT_EQ(o.Validate().size(), 3u);
  try {
    HandEyeSession session(StereoRig(TrueLeft(), TrueRight(), TrueRightFromLeft()),
                           PlateDescription{}, o);
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("settle_s"), std::string::npos) << m;
    EXPECT_NE(m.find("rules.good_poses"), std::string::npos) << m;
    EXPECT_NE(m.find("plan.pose_count"), std::string::npos) << m;
  }
}

class HandEyeStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("waymark_hand_eye_store_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    store_ = store::OpenSqliteStore(dir_ / "waymark.db");
  }
  void TearDown() override {
    store_.reset();
    std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;
  std::unique_ptr<store::Store> store_;
};

TEST_F(HandEyeStoreTest, SavedCalibrationReadsBackIdentical) {
  Scene s = MakeScene(12, 11);
  s.views[2].left = {};
  s.views[2].rejection = "left image: plate not found";
  Image8 image(8, 6);  // a small left image kept for view 0
  for (std::size_t i = 0; i < image.pixels.size(); ++i)
    image.pixels[i] = static_cast<std::uint8_t>(i);
  s.views[0].left_image = image;
  HandEyeSession session(s.rig, s.plate);
  const HandEyeSessionResult r = session.Solve(s.views);
  ASSERT_TRUE(r.IsUsable()) << r.message;

  HandEyeSaveOptions save;
  save.robot_serial = "UR10-2019-1234";
  save.rig_serial = "GO-5000 pair 7";
  save.activate = true;
  const SavedHandEye saved = SaveHandEyeCalibration(*store_, r, save);
  EXPECT_TRUE(saved.robot_created);
  EXPECT_TRUE(saved.rig_created);
  const auto back = store_->HandEyeCalibration(saved.id);
  ASSERT_TRUE(back.has_value());
  EXPECT_TRUE(back->active);
  EXPECT_EQ(back->robot, saved.robot);
  EXPECT_EQ(back->rig, saved.rig);
  ASSERT_EQ(back->views.size(), 12u);
  ASSERT_FALSE(back->views[0].image.empty());
  std::vector<store::ImageHash> images(12);
  images[0] = back->views[0].image;
  const store::HandEyeCalibrationRecord expected =
      ToHandEyeRecord(r, saved.robot, saved.rig, images);
  EXPECT_EQ(back->method, expected.method);
  EXPECT_EQ(back->translation_rms_mm, expected.translation_rms_mm);
  EXPECT_EQ(back->rotation_rms_deg, expected.rotation_rms_deg);
  EXPECT_GT(expected.translation_rms_mm, 0.0);
  EXPECT_EQ(back->flange_from_camera.matrix(), expected.flange_from_camera.matrix());
  EXPECT_EQ(back->flange_from_camera.target(), Frame::Flange());
  for (std::size_t i = 0; i < 12; ++i) {
    const auto& a = back->views[i];
    const auto& e = expected.views[i];
    EXPECT_EQ(a.view_index, e.view_index);
    EXPECT_EQ(a.base_from_flange.matrix(), e.base_from_flange.matrix()) << i;
    EXPECT_EQ(a.base_from_flange.source(), Frame::Flange()) << i;
    EXPECT_EQ(a.camera_from_plate.matrix(), e.camera_from_plate.matrix()) << i;
    EXPECT_EQ(a.camera_from_plate.source(), Frame::Plate()) << i;
    EXPECT_EQ(a.image, e.image);
    EXPECT_EQ(a.accepted, e.accepted);
    EXPECT_EQ(a.rejection_reason, e.rejection_reason);
  }
  EXPECT_FALSE(back->views[2].accepted);
  EXPECT_EQ(back->views[2].rejection_reason, "left image: plate not found");
  // The image is the kept left image (PNG, decoded back by nobody here: the bytes are stored).
  EXPECT_FALSE(store_->ReadImage(back->views[0].image).empty());

  // A second save for the same robot and rig finds them; without activate the first stays active.
  const SavedHandEye again = SaveHandEyeCalibration(
      *store_, r, {save.robot_serial, "UR10", save.rig_serial, false, false});
  EXPECT_FALSE(again.robot_created);
  EXPECT_FALSE(again.rig_created);
  EXPECT_EQ(again.robot, saved.robot);
  const auto active = store_->ActiveHandEye(saved.robot, saved.rig);
  ASSERT_TRUE(active.has_value());
  EXPECT_EQ(active->id, saved.id);
  EXPECT_EQ(store_->HandEyeHistory(saved.robot, saved.rig).size(), 2u);
}

TEST_F(HandEyeStoreTest, UnusableResultsAndMissingSerialsAreRefused) {
  const Scene s = MakeScene(2, 13);
  HandEyeSession session(s.rig, s.plate);
  const HandEyeSessionResult r = session.Solve(s.views);
  HandEyeSaveOptions save;
  save.robot_serial = "r";
  save.rig_serial = "c";
  EXPECT_THROW(SaveHandEyeCalibration(*store_, r, save), BadInput);
  EXPECT_THROW(SaveHandEyeCalibration(*store_, r, HandEyeSaveOptions{}), BadInput);
  EXPECT_EQ(store_->Info().hand_eye_calibrations, 0);
}

}  // namespace
}  // namespace waymark::workflows
