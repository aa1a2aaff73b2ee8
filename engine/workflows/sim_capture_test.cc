// SPDX-License-Identifier: GPL-3.0-or-later
// Simulated capture directories: the one scenario-plate -> plate-description mapping, stereo
// captures whose every view shows the plate to the detectors (thesis rig and the 16 mm
// lens on 3.45 µm pixels, rendered small), impossible requests and bad options.

#include "engine/workflows/sim_capture.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <iostream>

#include "engine/calibration/capture.h"
#include "engine/core/errors.h"

namespace waymark::workflows {
namespace {
using calibration::PlateKind;

std::filesystem::path TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("waymark_sim_capture_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

sim::PatternPlacement PlatePattern(sim::PatternKind kind) {
  sim::PatternPlacement p;
  p.name = "plate";
  p.kind = kind;
  p.world_from_plane = Pose::FromXyzMmEulerDeg((Vector6d() << 0, -50, 1, 0, 0, 10).finished());
  return p;
}

// The thesis scenario with only the plate on the table, rendered at width x height.
sim::Scenario PlateScenario(sim::PatternKind kind, int width, int height) {
  sim::Scenario s = sim::DefaultScenario();
  s.workstation.parts.clear();
  s.workstation.patterns = {PlatePattern(kind)};
  s.robot.perfect = true;
  sim::SetResolution(s, width, height);
  return s;
}

void UseLens(sim::Scenario& s, double focal_length_mm, double pixel_size_um) {
  for (sim::CameraOptions* c : {&s.rig.left, &s.rig.right}) {
    c->focal_length_mm = focal_length_mm;
    c->pixel_size_um = pixel_size_um;
  }
}

TEST(DescribeScenarioPlate, MapsEachPlateKindInMetres) {
  sim::PatternPlacement circle = PlatePattern(sim::PatternKind::kCalibrationPlate);
  circle.plate.pitch_mm = 10.0;
  const auto c = DescribeScenarioPlate(circle);
  EXPECT_EQ(c.kind, PlateKind::kCircleMarks);
  EXPECT_DOUBLE_EQ(c.circle.pitch_m, 0.010);
  EXPECT_DOUBLE_EQ(c.circle.frame_size_m, 0.1125);
  EXPECT_EQ(c.name(), "plate");

  sim::PatternPlacement chess = PlatePattern(sim::PatternKind::kChessboard);
  chess.chessboard.squares_x = 11;
  const auto b = DescribeScenarioPlate(chess);
  EXPECT_EQ(b.kind, PlateKind::kChessboard);
  EXPECT_EQ(b.chessboard.squares_x, 11);
  EXPECT_DOUBLE_EQ(b.chessboard.square_m, 0.020);

  sim::PatternPlacement charuco = PlatePattern(sim::PatternKind::kCharuco);
  charuco.charuco.dictionary = "DICT_5X5_100";
  const auto a = DescribeScenarioPlate(charuco);
  EXPECT_EQ(a.kind, PlateKind::kCharuco);
  EXPECT_EQ(a.charuco.dictionary, "DICT_5X5_100");
  EXPECT_DOUBLE_EQ(a.charuco.marker_m, 0.022);
  // The plate points the detectors index are the ones the renderer draws.
  EXPECT_EQ(a.Points().size(), 24u);

  sim::PatternPlacement marker = PlatePattern(sim::PatternKind::kFpm);
  EXPECT_THROW(DescribeScenarioPlate(marker), BadInput);
  EXPECT_FALSE(IsCalibrationPlate(sim::PatternKind::kSquareMarker));
}

TEST(FindCalibrationPlate, TakesTheFirstPlateAndNoneWithout) {
  sim::Scenario s = sim::DefaultScenario();
  s.workstation.patterns = {PlatePattern(sim::PatternKind::kFpm),
                            PlatePattern(sim::PatternKind::kChessboard)};
  s.workstation.patterns[1].name = "board";
  ASSERT_NE(FindCalibrationPlate(s), nullptr);
  EXPECT_EQ(FindCalibrationPlate(s)->name, "board");
  s.workstation.patterns.pop_back();
  EXPECT_EQ(FindCalibrationPlate(s), nullptr);
}

// Renders a small stereo capture and detects the plate in both images of every view.
void ExpectEveryViewDetected(const sim::Scenario& s, int views, const std::string& name) {
  const auto dir = TempDir(name);
  SimCaptureOptions options;
  options.views = views;
  const SimCaptureResult r = RenderSimCapture(s, dir, options);
  ASSERT_EQ(static_cast<int>(r.views.size()), views);
  ASSERT_EQ(static_cast<int>(r.stereo_plan.placements.size()), views);
  for (const char* file : {"capture.json", "plate.json", "scenario.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / file)) << file;
  }
  // The truth of each view is the planned placement.
  EXPECT_TRUE(
      r.views[1].left_from_plate.IsApprox(r.stereo_plan.placements[1].left_from_plate, 1e-9, 1e-9));
  const calibration::CaptureManifest manifest = calibration::LoadCaptureManifest(dir);
  const calibration::PlateDescription plate = calibration::LoadPlateDescription(dir / "plate.json");
  const calibration::CaptureDetections d =
      calibration::DetectCapture(dir, manifest, plate, calibration::CaptureCameras::kBoth);
  int found = 0;
  for (int k = 0; k < views; ++k) {
    const auto& left = d.left[static_cast<std::size_t>(k)];
    const auto& right = d.right[static_cast<std::size_t>(k)];
    EXPECT_TRUE(left.found) << name << " view " << k << " left: " << left.message;
    EXPECT_TRUE(right.found) << name << " view " << k << " right: " << right.message;
    // The whole plate is in view: every mark or corner identified.
    EXPECT_EQ(left.observation.point_ids.size(), plate.Points().size()) << name << " view " << k;
    EXPECT_EQ(right.observation.point_ids.size(), plate.Points().size()) << name << " view " << k;
    found += left.found && right.found ? 1 : 0;
  }
  std::cout << name << ": plate found in both images of " << found << " of " << views
            << " views\n  " << r.stereo_plan.summary << "\n";
  std::filesystem::remove_all(dir);
}

TEST(RenderSimCapture, ThesisRigEveryViewShowsThePlate) {
  ExpectEveryViewDetected(PlateScenario(sim::PatternKind::kCalibrationPlate, 640, 512), 6,
                          "thesis_rig");
}

TEST(RenderSimCapture, SixteenMillimetreLensEveryViewShowsThePlate) {
  sim::Scenario s = PlateScenario(sim::PatternKind::kCalibrationPlate, 640, 512);
  UseLens(s, 16.0, 4.0 * 3.45);  // 2560 x 2048 at 3.45 µm, rendered at a quarter of the size
  ExpectEveryViewDetected(s, 8, "lens_16mm");
}

TEST(RenderSimCapture, ChessboardWithSixteenMillimetreLensEveryViewShowsTheBoard) {
  sim::Scenario s = PlateScenario(sim::PatternKind::kChessboard, 640, 512);
  UseLens(s, 16.0, 4.0 * 3.45);
  ExpectEveryViewDetected(s, 3, "chessboard_16mm");
}

TEST(RenderSimCapture, PlateTooLargeForTheViewIsBadInputAndWritesNothing) {
  sim::Scenario s = PlateScenario(sim::PatternKind::kChessboard, 640, 512);
  UseLens(s, 16.0, 4.0 * 3.45);
  s.workstation.patterns[0].chessboard.squares_x = 13;
  s.workstation.patterns[0].chessboard.squares_y = 10;
  s.workstation.patterns[0].chessboard.square_mm = 30.0;
  const auto dir = TempDir("too_large");
  SimCaptureOptions options;
  options.views = 4;
  try {
    RenderSimCapture(s, dir, options);
    FAIL() << "a plate larger than the view was rendered";
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be seen whole by both cameras"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir));
}

TEST(RenderSimCapture, BadOptionsAndScenarioWithoutPlate) {
  const sim::Scenario s = PlateScenario(sim::PatternKind::kCalibrationPlate, 160, 128);
  SimCaptureOptions options;
  options.views = 2;
  options.stereo.max_blur_px = -1.0;
  try {
    RenderSimCapture(s, TempDir("bad_options"), options);
    FAIL() << "bad options were accepted";
  } catch (const BadInput& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("views: must be in [3, 500], got 2"), std::string::npos) << m;
    EXPECT_NE(m.find("stereo.max_blur_px: must be > 0"), std::string::npos) << m;
  }
  sim::Scenario empty = s;
  empty.workstation.patterns.clear();
  try {
    RenderSimCapture(empty, TempDir("no_plate"), SimCaptureOptions{});
    FAIL() << "a scenario without a plate was accepted";
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("no calibration plate"), std::string::npos) << e.what();
  }
}

TEST(RenderSimCapture, HandEyeWithSixteenMillimetreLensEveryPoseShowsThePlate) {
  sim::Scenario s = PlateScenario(sim::PatternKind::kCalibrationPlate, 320, 256);
  UseLens(s, 16.0, 8.0 * 3.45);
  const auto dir = TempDir("handeye_16mm");
  SimCaptureOptions options;
  options.kind = calibration::CaptureKind::kHandEye;
  options.views = 5;
  const SimCaptureResult r = RenderSimCapture(s, dir, options);
  ASSERT_EQ(r.manifest.views.size(), 5u);
  const calibration::CaptureManifest manifest = calibration::LoadCaptureManifest(dir);
  for (const auto& v : manifest.views) EXPECT_TRUE(v.base_from_flange.has_value());
  // Perfect robot: the reported pose is the true one.
  EXPECT_TRUE(r.views[2].base_from_flange_reported->IsApprox(*r.views[2].base_from_flange_true,
                                                             1e-9, 1e-9));
  const calibration::CaptureDetections d =
      calibration::DetectCapture(dir, manifest, r.plate, calibration::CaptureCameras::kBoth);
  for (std::size_t k = 0; k < manifest.views.size(); ++k) {
    EXPECT_TRUE(d.left[k].found) << "pose " << k << " left: " << d.left[k].message;
    EXPECT_TRUE(d.right[k].found) << "pose " << k << " right: " << d.right[k].message;
  }
  std::filesystem::remove_all(dir);
}

TEST(RenderSimCapture, CancelledBeforeTheFirstViewRendersNothing) {
  const sim::Scenario s = PlateScenario(sim::PatternKind::kCalibrationPlate, 160, 128);
  const auto dir = TempDir("cancelled");
  SimCaptureOptions options;
  options.views = 3;
  CancellationToken cancel;
  cancel.Cancel();
  RecordingProgress progress;
  EXPECT_THROW(RenderSimCapture(s, dir, options, cancel, progress), Cancelled);
  EXPECT_FALSE(std::filesystem::exists(dir / "view_000_left.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "capture.json"));
  EXPECT_EQ(progress.last_stage(), "planning the views");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace waymark::workflows
