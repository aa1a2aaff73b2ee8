// SPDX-License-Identifier: GPL-3.0-or-later
// HandEyeSession end to end on the simulator: the simulated UR10 carries the simulated stereo
// pair; the session plans the poses, drives the robot, renders and detects the plate, and solves.
// The result is compared with the simulator's true flange_from_camera. Every plate type (circle
// marks, chessboard, ChArUco) live; a rendered hand-eye capture directory (RunCapture);
// cancellation in the middle of the run stops the robot; bad input (a capture without robot
// poses, a stereo calibration of another image size) is refused before anything is detected.
// The circle plate's accuracy runs at half resolution (1280 x 1024, the thesis field of view);
// the other cases at 640 x 512 (the field of view is kept), where they only need to work.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "engine/calibration/capture.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/robot/kinematics.h"
#include "engine/sim/sim_robot.h"
#include "engine/sim/simulated_camera_pair.h"
#include "engine/workflows/hand_eye_session.h"
#include "engine/workflows/sim_capture.h"
#include "tests/experiments/sim_cell.h"

namespace waymark {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
using namespace waymark::workflows;    // HandEyeSession
namespace {

using experiments::MakePlateCell;
using experiments::SimCell;
using experiments::SimCellOptions;

SimCell MakeCell(bool perfect_robot, int width = 1280, int height = 1024) {
  SimCellOptions options;
  options.width_px = width;
  options.height_px = height;
  options.perfect_robot = perfect_robot;
  return MakePlateCell(options);
}

// The cell's calibration plate replaced by a board of `kind` at the same place; the cameras
// re-created to render it.
SimCell MakeBoardCell(sim::PatternKind kind) {
  SimCell cell = MakeCell(true, 640, 512);
  sim::PatternPlacement& p = cell.scenario.workstation.patterns.front();
  p.kind = kind;
  p.name = kind == sim::PatternKind::kChessboard ? "chessboard_9x6" : "charuco_5x7";
  sim::SimulatedRobot* robot = cell.robot.get();
  const Pose world_from_base = cell.scenario.world_from_base.WithFrames({}, {});
  const Pose flange_from_camera = cell.scenario.rig.flange_from_camera.WithFrames({}, {});
  cell.cameras = std::make_unique<sim::SimulatedCameraPair>(cell.scenario, [=] {
    return world_from_base * robot->TrueBaseFromFlange().WithFrames({}, {}) * flange_from_camera;
  });
  cell.cameras->Open();
  return cell;
}

// The plate description matching the cell's pattern (as `sim capture` writes plate.json).
PlateDescription PlateOf(const SimCell& cell) {
  return workflows::DescribeScenarioPlate(cell.scenario.workstation.patterns.front());
}

Pose NominalFlangeFromCamera() {
  Vector6d nominal;  // the mechanical drawing's hand-eye: a few mm / degrees off the truth
  nominal << 70.0, 122.0, -55.0, 12.0, -8.5, 3.0;
  return Pose::FromXyzMmEulerDeg(nominal).inverse();
}

HandEyeRobotSetup RobotSetup(SimCell& cell) {
  return {NominalFlangeFromCamera(), robot::Ur10Kinematics{},
          [&cell](double s) { cell.robot->AdvanceClock(s); }};
}

HandEyeSessionResult RunSession(SimCell& cell, int poses) {
  HandEyeSessionOptions options;
  options.plan.pose_count = poses;
  HandEyeSession session(cell.rig, PlateOf(cell), options);
  return session.RunLive(*cell.robot, *cell.cameras, RobotSetup(cell));
}

TEST(HandEyeSessionSim, PerfectRobotTwentyAutomaticPoses) {
  SimCell cell = MakeCell(true);
  const HandEyeSessionResult r = RunSession(cell, 20);
  ASSERT_EQ(r.status, HandEyeSessionStatus::kOk) << r.message;
  const PoseDifference dx =
      Difference(r.calibration.flange_from_camera, cell.scenario.rig.flange_from_camera);
  std::cout << "session, perfect robot, 20 poses: " << r.message << "\n  X error "
            << MmFromM(dx.translation_m) << " mm / " << DegFromRad(dx.rotation_rad) << " deg\n"
            << r.verdict.Report();
  EXPECT_EQ(r.poses_with_plate, 20);
  EXPECT_LT(MmFromM(dx.translation_m), 0.05);  // issue 6 target
  EXPECT_LT(DegFromRad(dx.rotation_rad), 0.01);
  EXPECT_TRUE(r.verdict.IsGood()) << r.verdict.Report();
  ASSERT_EQ(r.views.size(), 20u);
  for (const HandEyeSessionView& v : r.views) EXPECT_TRUE(v.accepted) << v.rejection;
}

TEST(HandEyeSessionSim, DefaultRobotErrorsShowInTheChain) {
  SimCell cell = MakeCell(false);
  const HandEyeSessionResult r = RunSession(cell, 20);
  ASSERT_EQ(r.status, HandEyeSessionStatus::kOk) << r.message;
  const PoseDifference dx =
      Difference(r.calibration.flange_from_camera, cell.scenario.rig.flange_from_camera);
  std::cout << "session, default robot errors, 20 poses: " << r.message << "\n  X error "
            << MmFromM(dx.translation_m) << " mm / " << DegFromRad(dx.rotation_rad) << " deg\n"
            << r.verdict.Report();
  // The robot's absolute error enters the loop: the chain error is far above the perfect case.
  EXPECT_GT(r.calibration.mean_chain_translation_mm, 0.05);
  // Still a consistent solve (the loop closes to a few mm), not a numerical failure; the robot's
  // error is within what the verdict expects of a UR10.
  EXPECT_LT(r.calibration.mean_chain_translation_mm, 20.0);
  EXPECT_TRUE(r.verdict.IsUsable()) << r.verdict.Report();
}

// Boards at 640 x 512 (fx about 625 px): corners to about 0.1 px, the plate pose at 450 mm to a
// few hundredths of a millimetre; X from 12 poses of a perfect robot within 0.2 mm / 0.05 deg
// (several times the issue 6 target at 1280 x 1024, scaled by the pixel size and fewer poses).
void ExpectBoardSessionWorks(sim::PatternKind kind) {
  SimCell cell = MakeBoardCell(kind);
  const HandEyeSessionResult r = RunSession(cell, 12);
  ASSERT_EQ(r.status, HandEyeSessionStatus::kOk) << r.message;
  const PoseDifference dx =
      Difference(r.calibration.flange_from_camera, cell.scenario.rig.flange_from_camera);
  std::cout << r.plate_name << ", perfect robot, 12 poses at 640 x 512: " << r.message
            << "\n  X error " << MmFromM(dx.translation_m) << " mm / "
            << DegFromRad(dx.rotation_rad) << " deg\n";
  EXPECT_GE(r.poses_with_plate, 10);
  EXPECT_LT(MmFromM(dx.translation_m), 0.2);
  EXPECT_LT(DegFromRad(dx.rotation_rad), 0.05);
}

TEST(HandEyeSessionSim, ChessboardPlate) { ExpectBoardSessionWorks(sim::PatternKind::kChessboard); }

TEST(HandEyeSessionSim, CharucoPlate) { ExpectBoardSessionWorks(sim::PatternKind::kCharuco); }

TEST(HandEyeSessionSim, CancelledMidRunStopsTheRobot) {
  SimCell cell = MakeCell(true, 640, 512);
  const CancellationToken token;
  int waits = 0;
  HandEyeRobotSetup setup = RobotSetup(cell);
  setup.wait = [&](double s) {
    cell.robot->AdvanceClock(s);
    if (++waits == 3) token.Cancel();  // the technician presses Stop while pose 3 settles
  };
  HandEyeSessionOptions options;
  options.plan.pose_count = 10;
  HandEyeSession session(cell.rig, PlateOf(cell), options);
  const HandEyeSessionResult r = session.RunLive(*cell.robot, *cell.cameras, setup, token);
  EXPECT_EQ(r.status, HandEyeSessionStatus::kCancelled);
  EXPECT_EQ(r.poses_visited, 3);
  EXPECT_EQ(cell.robot->State(), robot::RobotState::kStopped);
}

TEST(HandEyeSessionSim, CancelledBeforeTheStartStopsTheRobot) {
  SimCell cell = MakeCell(true, 640, 512);
  const CancellationToken token;
  token.Cancel();
  HandEyeSession session(cell.rig, PlateOf(cell));
  const HandEyeSessionResult r =
      session.RunLive(*cell.robot, *cell.cameras, RobotSetup(cell), token);
  EXPECT_EQ(r.status, HandEyeSessionStatus::kCancelled);
  EXPECT_EQ(cell.robot->State(), robot::RobotState::kStopped);
}

// A hand-eye capture directory rendered from the cell (what `sim capture --kind handeye` and a
// real capture write): the planned poses driven, each pair saved with the reported pose.
class HandEyeCaptureSim : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() /
           ("waymark_hand_eye_capture_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    cell_ = new SimCell(MakeCell(true, 640, 512));
    const Pose base_from_plate =
        cell_->scenario.world_from_base.WithFrames({}, {}).inverse() *
        cell_->scenario.workstation.patterns.front().world_from_plane.WithFrames({}, {});
    HandEyePosePlanOptions plan;
    plan.pose_count = 12;
    const HandEyePosePlan p = PlanHandEyePoses(robot::Ur10Kinematics{}, cell_->robot->Joints(),
                                               base_from_plate, NominalFlangeFromCamera(), plan);
    ASSERT_TRUE(p.ok) << p.message;
    CaptureManifest manifest;
    manifest.kind = CaptureKind::kHandEye;
    manifest.source = "hand_eye_session_sim_test";
    for (std::size_t i = 0; i < p.poses.size(); ++i) {
      ASSERT_TRUE(cell_->robot->MoveJ(p.poses[i].joints).Moved());
      cell_->robot->AdvanceClock(0.6);
      const FramePair pair = cell_->cameras->Grab();
      CaptureView view;
      view.left = "view_" + std::to_string(i) + "_left.png";
      view.right = "view_" + std::to_string(i) + "_right.png";
      view.base_from_flange = cell_->robot->BaseFromFlange();
      for (const auto& [name, image] :
           {std::pair{view.left, &pair.left}, {view.right, &pair.right}}) {
        const cv::Mat mat(image->height, image->width, CV_8UC1,
                          const_cast<std::uint8_t*>(image->pixels.data()));
        ASSERT_TRUE(cv::imwrite((dir_ / name).string(), mat));
      }
      manifest.views.push_back(view);
    }
    SaveCaptureManifest(dir_, manifest);
  }
  static void TearDownTestSuite() {
    delete cell_;
    cell_ = nullptr;
    std::filesystem::remove_all(dir_);
  }
  static std::filesystem::path dir_;
  static SimCell* cell_;
};
std::filesystem::path HandEyeCaptureSim::dir_;
SimCell* HandEyeCaptureSim::cell_ = nullptr;

TEST_F(HandEyeCaptureSim, CaptureDirectoryGivesTheTrueHandEye) {
  ASSERT_NE(cell_, nullptr);
  HandEyeSession session(cell_->rig, PlateDescription{});
  const HandEyeSessionResult r = session.RunCapture(dir_);
  ASSERT_EQ(r.status, HandEyeSessionStatus::kOk) << r.message;
  const PoseDifference dx =
      Difference(r.calibration.flange_from_camera, cell_->scenario.rig.flange_from_camera);
  std::cout << "capture, perfect robot, 12 views at 640 x 512: " << r.message << "\n  X error "
            << MmFromM(dx.translation_m) << " mm / " << DegFromRad(dx.rotation_rad) << " deg\n";
  // Circle marks at 640 x 512: as the boards above (0.2 mm / 0.05 deg for 12 poses).
  EXPECT_LT(MmFromM(dx.translation_m), 0.2);
  EXPECT_LT(DegFromRad(dx.rotation_rad), 0.05);
  ASSERT_EQ(r.views.size(), 12u);
  for (const HandEyeSessionView& v : r.views) {
    EXPECT_TRUE(v.accepted) << v.index << ": " << v.rejection;
    EXPECT_EQ(v.left_file, dir_ / ("view_" + std::to_string(v.index) + "_left.png"));
  }
}

TEST_F(HandEyeCaptureSim, StereoCalibrationOfAnotherImageSizeIsRefusedBeforeDetecting) {
  ASSERT_NE(cell_, nullptr);
  const SimCell big = MakeCell(true, 1280, 1024);
  HandEyeSession session(big.rig, PlateDescription{});
  try {
    session.RunCapture(dir_);
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("640 x 512"), std::string::npos) << m;
    EXPECT_NE(m.find("1280 x 1024"), std::string::npos) << m;
    EXPECT_NE(m.find("view_0_left.png"), std::string::npos) << m;
  }
  // Live, the cameras' size is checked the same way.
  EXPECT_THROW(session.RunLive(*cell_->robot, *cell_->cameras, RobotSetup(*cell_)), BadInput);
}

TEST_F(HandEyeCaptureSim, CaptureWithoutRobotPosesIsRefused) {
  ASSERT_NE(cell_, nullptr);
  const std::filesystem::path stereo_dir = dir_ / "stereo";
  std::filesystem::create_directories(stereo_dir);
  CaptureManifest manifest = LoadCaptureManifest(dir_);
  manifest.kind = CaptureKind::kStereo;  // a stereo capture: views without robot poses
  for (CaptureView& v : manifest.views) {
    std::filesystem::copy_file(dir_ / v.left, stereo_dir / v.left);
    std::filesystem::copy_file(dir_ / v.right, stereo_dir / v.right);
    v.base_from_flange.reset();
  }
  SaveCaptureManifest(stereo_dir, manifest);
  HandEyeSession session(cell_->rig, PlateDescription{});
  try {
    session.RunCapture(stereo_dir);
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("capture.json"), std::string::npos) << m;
    EXPECT_NE(m.find("handeye"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace waymark
