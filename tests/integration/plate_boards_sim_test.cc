// SPDX-License-Identifier: GPL-3.0-or-later
// Chessboard and ChArUco detection on simulated images against ground truth: the as-built inner
// corners of the rendered board, projected through the true camera, are what a perfect detector
// returns. 640 x 512 images with 20 µm pixels (the thesis camera's field of view at a quarter of
// its resolution, fx = 625 px), board about 450 mm away.
//
// Error bounds. Without noise the error is the detector's own bias (the renderer is exact); the
// bound for it is the subpixel target of issue 4, 0.1 px. With sensor noise σ_n (read noise 2 DN
// plus shot noise, about 2.5 DN at mid grey here) a corner found from two edges over a window of
// L pixels each has σ ≈ σ_n·sqrt(2·sqrt(π)·σ_b) / (C·sqrt(L)) per axis (Fisher information of a
// Gaussian-blurred step of contrast C, blur σ_b ≈ 0.7 px), for C ≈ 150 DN, L ≈ 8 px: ≈ 0.01 px;
// the noisy bound is the noiseless one plus 5 σ (0.05 px).

#include <gtest/gtest.h>

#include <iostream>

#include "engine/calibration/board_detection.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/pattern/boards.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace waymark {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
namespace {

constexpr double kNoiselessBoundPx = 0.1;
constexpr double kNoiseAllowancePx = 0.05;

struct Shot {
  Image8 image;
  CameraModel camera;
  Pose camera_from_plate;
  pattern::PlanarPattern board;
};

sim::CameraOptions QuarterResolutionCamera() {
  sim::CameraOptions optics;
  optics.width_px = 640;
  optics.height_px = 512;
  optics.pixel_size_um = 20.0;
  optics.distortion = Distortion{-0.12, 0.09, -0.01, 2e-4, -1e-4};
  return optics;
}

// The board seen from `tilt_deg` about its x axis and `spin_deg` about its normal, 450 mm away,
// the camera moved by offset (m, camera frame) from looking at the board centre.
Shot Render(const pattern::PlanarPattern& board, double tilt_deg, double spin_deg,
            const Eigen::Vector2d& offset_m, bool noise, std::uint64_t seed) {
  sim::Scene scene;
  scene.planes.push_back({"board", Pose::Identity(), board});
  scene.planes.push_back({"table", Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.002)),
                          pattern::MakeUniformPlane("table", 1000, 1000, 0.35)});
  scene.lights.push_back(sim::LightOptions{});
  const sim::CameraOptions optics = QuarterResolutionCamera();
  sim::RenderOptions render;
  render.defocus = noise;
  sim::Renderer renderer(scene, render);
  const Eigen::Matrix3d plate_from_camera_r =
      RotationFromEuler({RadFromDeg(tilt_deg), 0.0, RadFromDeg(spin_deg)}) *
      Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d position =
      plate_from_camera_r * Eigen::Vector3d(-offset_m.x(), -offset_m.y(), -0.45);
  const Pose world_from_camera(plate_from_camera_r, position);
  Shot shot;
  shot.camera = optics.Model();
  shot.camera_from_plate = world_from_camera.inverse();
  shot.board = board;
  const sim::RadianceImage radiance = renderer.RenderOptics(shot.camera, optics, world_from_camera);
  sim::NoiseOptions sensor;
  sensor.enabled = noise;
  shot.image = sim::ExposeImage(radiance, sensor, 5000.0, 0.0, 1.5, seed);
  return shot;
}

struct Errors {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();  // bias
  double rms = 0.0;
  double max = 0.0;
  bool identified = true;  // every corner within 2 px of its own truth
};

Errors Compare(const BoardDetection& d, const Shot& shot, int corners_per_row) {
  Errors e;
  double sum2 = 0.0;
  for (std::size_t i = 0; i < d.observation.point_ids.size(); ++i) {
    const int id = d.observation.point_ids[i];
    const auto truth2d =
        shot.board.FindFeaturePoint("corner_" + std::to_string(id / corners_per_row) + "_" +
                                    std::to_string(id % corners_per_row));
    const Eigen::Vector3d truth(truth2d->truth.x(), truth2d->truth.y(), 0.0);
    const Eigen::Vector2d projected = *shot.camera.Project(shot.camera_from_plate * truth);
    const double error = (d.observation.pixels[i] - projected).norm();
    e.mean += d.observation.pixels[i] - projected;
    sum2 += error * error;
    e.max = std::max(e.max, error);
    if (error > 2.0) e.identified = false;
  }
  if (!d.observation.point_ids.empty()) {
    e.mean /= static_cast<double>(d.observation.point_ids.size());
    e.rms = std::sqrt(sum2 / d.observation.point_ids.size());
  }
  return e;
}

ChessboardPlate Chessboard() { return ChessboardPlate{}; }  // 9 x 6 squares of 20 mm

pattern::ChessboardOptions ChessboardPattern() {
  pattern::ChessboardOptions o;
  return o;
}

TEST(ChessboardSim, FrontalNoiselessCornersAreSubpixel) {
  const Shot shot =
      Render(pattern::MakeChessboard(ChessboardPattern(), 1), 0.0, 10.0, {0, 0}, false, 1);
  const BoardDetection d = DetectChessboard(shot.image, Chessboard());
  ASSERT_TRUE(d.found) << d.message;
  EXPECT_EQ(d.observation.point_ids.size(), 40u);
  const Errors e = Compare(d, shot, 8);
  std::cout << "chessboard frontal, noiseless: rms " << e.rms << " px, max " << e.max << "\n";
  EXPECT_TRUE(e.identified);
  EXPECT_LT(e.rms, kNoiselessBoundPx);
}

TEST(ChessboardSim, OrientationIsFoundWhateverTheSpin) {
  for (const double spin : {0.0, 90.0, 180.0, 270.0, 200.0}) {
    const Shot shot =
        Render(pattern::MakeChessboard(ChessboardPattern(), 2), 20.0, spin, {0, 0}, false, 2);
    const BoardDetection d = DetectChessboard(shot.image, Chessboard());
    ASSERT_TRUE(d.found) << "spin " << spin << ": " << d.message;
    EXPECT_TRUE(Compare(d, shot, 8).identified) << "spin " << spin;
  }
}

TEST(ChessboardSim, TiltedNoisyDefocusedCornersStayWithinTheNoiseBound) {
  const Shot clean =
      Render(pattern::MakeChessboard(ChessboardPattern(), 3), 30.0, -25.0, {0.03, 0.02}, false, 3);
  const Shot noisy =
      Render(pattern::MakeChessboard(ChessboardPattern(), 3), 30.0, -25.0, {0.03, 0.02}, true, 3);
  const BoardDetection dc = DetectChessboard(clean.image, Chessboard());
  const BoardDetection dn = DetectChessboard(noisy.image, Chessboard());
  ASSERT_TRUE(dc.found) << dc.message;
  ASSERT_TRUE(dn.found) << dn.message;
  const Errors ec = Compare(dc, clean, 8);
  const Errors en = Compare(dn, noisy, 8);
  EXPECT_TRUE(dc.classic && dn.classic);  // the fast detector was enough
  BoardDetectionOptions sb_only;
  sb_only.classic_first = false;
  sb_only.corner_subpix = false;
  const Errors es = Compare(DetectChessboard(noisy.image, Chessboard(), sb_only), noisy, 8);
  // The SB detector refined as before the classic one came first: the refinement converges to
  // the same saddle points whichever detector started it.
  BoardDetectionOptions sb_refined;
  sb_refined.classic_first = false;
  const BoardDetection ds = DetectChessboard(noisy.image, Chessboard(), sb_refined);
  ASSERT_TRUE(ds.found && !ds.classic) << ds.message;
  double max_shift = 0.0;
  ASSERT_EQ(ds.observation.point_ids, dn.observation.point_ids);
  for (std::size_t i = 0; i < ds.observation.pixels.size(); ++i) {
    max_shift = std::max(max_shift, (ds.observation.pixels[i] - dn.observation.pixels[i]).norm());
  }
  const Errors er = Compare(ds, noisy, 8);
  std::cout << "chessboard tilted 30 deg: noiseless rms " << ec.rms << " px (max " << ec.max
            << "), noise + defocus rms " << en.rms << " px (max " << en.max
            << "), findChessboardCornersSB alone " << es.rms << " px, SB + cornerSubPix " << er.rms
            << " px (largest difference to classic + cornerSubPix " << max_shift << " px)\n";
  EXPECT_LT(en.rms, es.rms);  // the refinement is worth its time
  EXPECT_LT(ec.rms, kNoiselessBoundPx);
  EXPECT_LT(en.rms, kNoiselessBoundPx + kNoiseAllowancePx);
  // cornerSubPix stops when a step is below 1e-4 px; the two starts end within a small fraction
  // of the noise allowance of each other.
  EXPECT_LT(max_shift, 0.1 * kNoiseAllowancePx);
}

TEST(ChessboardSim, SteepDefocusedBoardIsFoundWhicheverDetectorFindsIt) {
  // Heavy tilt, noise and defocus: the classic quad detector or, where it fails, the SB one.
  const Shot shot =
      Render(pattern::MakeChessboard(ChessboardPattern(), 6), 55.0, 35.0, {0.0, 0.0}, true, 6);
  const BoardDetection d = DetectChessboard(shot.image, Chessboard());
  ASSERT_TRUE(d.found) << d.message;
  const Errors e = Compare(d, shot, 8);
  std::cout << "chessboard tilted 55 deg: found by the " << (d.classic ? "classic" : "SB")
            << " detector, rms " << e.rms << " px\n";
  EXPECT_TRUE(e.identified);
  EXPECT_LT(e.rms, kNoiselessBoundPx + kNoiseAllowancePx);
}

TEST(ChessboardSim, DownscaledClassicPrePassKeepsTheAccuracy) {
  // A limit of 320 px makes the classic detector run on a copy downscaled by 2 (as it does on
  // 2560 x 2048 images with the default 1280); cornerSubPix at full resolution then ends where the
  // full-resolution path ends.
  const Shot shot =
      Render(pattern::MakeChessboard(ChessboardPattern(), 11), 20.0, 15.0, {0.01, 0.0}, true, 11);
  BoardDetectionOptions half;
  half.classic_max_side_px = 320;
  const BoardDetection small = DetectChessboard(shot.image, Chessboard(), half);
  const BoardDetection full = DetectChessboard(shot.image, Chessboard());
  ASSERT_TRUE(small.found && full.found) << small.message << " / " << full.message;
  EXPECT_TRUE(small.classic);
  ASSERT_EQ(small.observation.point_ids, full.observation.point_ids);
  double max_shift = 0.0;
  for (std::size_t i = 0; i < small.observation.pixels.size(); ++i) {
    max_shift =
        std::max(max_shift, (small.observation.pixels[i] - full.observation.pixels[i]).norm());
  }
  EXPECT_LT(max_shift, 0.1 * kNoiseAllowancePx);
  EXPECT_LT(Compare(small, shot, 8).rms, kNoiselessBoundPx + kNoiseAllowancePx);
}

// A 12 x 8 board (same parity: it looks the same turned by 180 degrees), 15 mm squares.
pattern::ChessboardOptions SymmetricPattern(int squares_x = 12, int squares_y = 8) {
  pattern::ChessboardOptions o;
  o.squares_x = squares_x;
  o.squares_y = squares_y;
  o.square_mm = 15.0;
  return o;
}

ChessboardPlate SymmetricPlate(ChessboardOrientation orientation, int squares_x = 12,
                               int squares_y = 8) {
  ChessboardPlate p;
  p.squares_x = squares_x;
  p.squares_y = squares_y;
  p.square_m = 0.015;
  p.orientation = orientation;
  return p;
}

// Every corner on the truth of the corner turned by `turns` half turns (180 degrees) of the
// board: turns = 0 correctly identified, 1 the other orientation.
bool IdentifiedTurned(const BoardDetection& d, const Shot& shot, int w, int h, bool turned) {
  BoardDetection mapped = d;
  const int n = w * h;
  if (turned) {
    for (int& id : mapped.observation.point_ids) id = n - 1 - id;
  }
  return !d.observation.point_ids.empty() && Compare(mapped, shot, w).identified;
}

TEST(ChessboardSim, SameParityBoardKeepsTheFirstViewsOrientationOverTheViews) {
  PlateDescription plate;
  plate.kind = PlateKind::kChessboard;
  plate.chessboard = SymmetricPlate(ChessboardOrientation::kAutomatic);
  ASSERT_TRUE(plate.chessboard.Validate().empty());
  PlateDetector detector(plate);
  EXPECT_NE(detector.OrientationText().find("turned by 180 degrees"), std::string::npos);
  // The board turns by 50 degrees from view to view, through more than half a turn: each view
  // agrees with the one before, so every view keeps the first one's orientation (x axis to the
  // image's right at spin 0 = the true one).
  int index = 0;
  for (const double spin : {0.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0}) {
    const Shot shot = Render(pattern::MakeChessboard(SymmetricPattern(), 7), 20.0, spin, {0.0, 0.0},
                             false, 7 + index);
    const BoardDetection d = detector.Detect(shot.image);
    ASSERT_TRUE(d.found) << "spin " << spin << ": " << d.message;
    EXPECT_EQ(d.observation.point_ids.size(), 77u);
    EXPECT_TRUE(IdentifiedTurned(d, shot, 11, 7, false)) << "spin " << spin;
    EXPECT_NE(
        d.message.find(index == 0 ? "oriented by the first view" : "oriented by the previous view"),
        std::string::npos)
        << d.message;
    EXPECT_LT(Compare(d, shot, 11).rms, kNoiselessBoundPx) << "spin " << spin;
    ++index;
  }
  // Without the previous view every view is a first view: at 200 degrees the board is taken the
  // other way round (its x axis towards the image's right), which is why PlateDetector exists.
  const Shot turned =
      Render(pattern::MakeChessboard(SymmetricPattern(), 7), 20.0, 200.0, {0.0, 0.0}, false, 20);
  const BoardDetection alone = DetectChessboard(turned.image, plate.chessboard);
  ASSERT_TRUE(alone.found) << alone.message;
  EXPECT_TRUE(IdentifiedTurned(alone, turned, 11, 7, true));
  EXPECT_GT(alone.x_direction.x(), 0.0);
}

TEST(ChessboardSim, SameParityBoardHonoursTheStatedOrientation) {
  const Shot upside_down =
      Render(pattern::MakeChessboard(SymmetricPattern(), 8), 15.0, 170.0, {0.01, 0.0}, true, 8);
  const BoardDetection left =
      DetectChessboard(upside_down.image, SymmetricPlate(ChessboardOrientation::kXLeft));
  ASSERT_TRUE(left.found) << left.message;
  EXPECT_TRUE(IdentifiedTurned(left, upside_down, 11, 7, false));
  EXPECT_NE(left.message.find("oriented by the plate file (x axis to the left)"), std::string::npos)
      << left.message;
  EXPECT_LT(Compare(left, upside_down, 11).rms, kNoiselessBoundPx + kNoiseAllowancePx);
  // The same image with "x_right" stated: the other orientation, every corner on its turned twin;
  // a previous view does not override what the file states.
  const BoardDetection right =
      DetectChessboard(upside_down.image, SymmetricPlate(ChessboardOrientation::kXRight),
                       BoardDetectionOptions{}, Eigen::Vector2d(-1.0, 0.0));
  ASSERT_TRUE(right.found) << right.message;
  EXPECT_TRUE(IdentifiedTurned(right, upside_down, 11, 7, true));
  // Held across the stated direction (x axis vertical): undecided, left out, and said so.
  const Shot across =
      Render(pattern::MakeChessboard(SymmetricPattern(), 8), 15.0, 85.0, {0.0, 0.0}, false, 9);
  const BoardDetection undecided =
      DetectChessboard(across.image, SymmetricPlate(ChessboardOrientation::kXRight));
  EXPECT_FALSE(undecided.found);
  EXPECT_TRUE(undecided.observation.point_ids.empty());
  EXPECT_NE(undecided.message.find("orientation is undecided"), std::string::npos)
      << undecided.message;
  EXPECT_NE(undecided.message.find("state \"orientation\" in the plate file"), std::string::npos);
  // Stated "x_up" decides it.
  const BoardDetection up =
      DetectChessboard(across.image, SymmetricPlate(ChessboardOrientation::kXUp));
  ASSERT_TRUE(up.found) << up.message;
  EXPECT_LT(up.x_direction.y(), -0.9);
}

TEST(ChessboardSim, SquareBoardOfOddCountsIsFollowedThroughQuarterTurns) {
  // 7 x 7 squares look the same turned by 90 degrees, and OpenCV may return the grid transposed.
  // Steps of 20 degrees stay clear of the 30 degrees (45 less the 15 degree margin) beyond which a
  // view is left out as undecided.
  PlateDescription plate;
  plate.kind = PlateKind::kChessboard;
  plate.chessboard = SymmetricPlate(ChessboardOrientation::kFirstView, 7, 7);
  ASSERT_EQ(plate.chessboard.SymmetryDeg(), 90);
  PlateDetector detector(plate);
  int index = 0;
  for (const double spin : {10.0, 30.0, 50.0, 70.0, 90.0, 110.0, 130.0, 150.0, 170.0, 190.0}) {
    const Shot shot = Render(pattern::MakeChessboard(SymmetricPattern(7, 7), 10), 20.0, spin,
                             {0.0, 0.0}, false, 30 + index++);
    const BoardDetection d = detector.Detect(shot.image);
    ASSERT_TRUE(d.found) << "spin " << spin << ": " << d.message;
    EXPECT_TRUE(Compare(d, shot, 6).identified) << "spin " << spin;
  }
}

TEST(ChessboardSim, NoBoardIsReportedNotCrashed) {
  pattern::ChessboardOptions other = ChessboardPattern();
  other.squares_x = 7;  // a 7 x 6 board where 9 x 6 is expected
  const Shot shot = Render(pattern::MakeChessboard(other, 4), 0.0, 0.0, {0, 0}, false, 4);
  const BoardDetection d = DetectChessboard(shot.image, Chessboard());
  EXPECT_FALSE(d.found);
  EXPECT_NE(d.message.find("chessboard not found"), std::string::npos) << d.message;
  EXPECT_TRUE(d.observation.point_ids.empty());
}

CharucoPlate Charuco() { return CharucoPlate{}; }  // 5 x 7 squares of 30 mm, 22 mm DICT_4X4_50

TEST(CharucoSim, FrontalNoiselessCornersAreSubpixelAndIdentified) {
  const Shot shot =
      Render(pattern::MakeCharucoBoard(pattern::CharucoOptions{}, 1), 0.0, 15.0, {0, 0}, false, 1);
  const BoardDetection d = DetectCharuco(shot.image, Charuco());
  ASSERT_TRUE(d.found) << d.message;
  EXPECT_EQ(d.markers, 17);
  EXPECT_EQ(d.observation.point_ids.size(), 24u);
  const Errors e = Compare(d, shot, 4);
  std::cout << "charuco frontal, noiseless: rms " << e.rms << " px, max " << e.max << ", bias ("
            << e.mean.x() << ", " << e.mean.y() << ")\n";
  EXPECT_TRUE(e.identified);
  EXPECT_LT(e.rms, kNoiselessBoundPx);
}

TEST(CharucoSim, TiltedNoisyAndPartlyOutsideTheImage) {
  // Shifted so that part of the board leaves the image: the visible corners keep their ids.
  const Shot clean = Render(pattern::MakeCharucoBoard(pattern::CharucoOptions{}, 2), 25.0, 120.0,
                            {0.0, 0.0}, false, 2);
  const Shot noisy = Render(pattern::MakeCharucoBoard(pattern::CharucoOptions{}, 2), 25.0, 120.0,
                            {0.0, 0.0}, true, 2);
  const Shot cut = Render(pattern::MakeCharucoBoard(pattern::CharucoOptions{}, 2), 10.0, 0.0,
                          {0.0, 0.14}, true, 5);
  const BoardDetection dc = DetectCharuco(clean.image, Charuco());
  const BoardDetection dn = DetectCharuco(noisy.image, Charuco());
  const BoardDetection dp = DetectCharuco(cut.image, Charuco());
  ASSERT_TRUE(dc.found) << dc.message;
  ASSERT_TRUE(dn.found) << dn.message;
  ASSERT_TRUE(dp.found) << dp.message;
  const Errors ec = Compare(dc, clean, 4);
  const Errors en = Compare(dn, noisy, 4);
  const Errors ep = Compare(dp, cut, 4);
  std::cout << "charuco tilted 25 deg: noiseless rms " << ec.rms << " px, noisy rms " << en.rms
            << " px; cut by the border: " << dp.observation.point_ids.size() << " corners, rms "
            << ep.rms << " px\n";
  EXPECT_TRUE(ec.identified);
  EXPECT_TRUE(en.identified);
  EXPECT_TRUE(ep.identified);
  EXPECT_LT(ec.rms, kNoiselessBoundPx);
  EXPECT_LT(en.rms, kNoiselessBoundPx + kNoiseAllowancePx);
  EXPECT_LT(ep.rms, kNoiselessBoundPx + kNoiseAllowancePx);
  EXPECT_LT(dp.observation.point_ids.size(), 24u);  // really partial
  EXPECT_GE(dp.observation.point_ids.size(), 6u);
}

TEST(CharucoSim, AprilTagDictionariesAreRenderedAndDetected) {
  for (const char* dictionary : {"DICT_APRILTAG_36h11", "DICT_APRILTAG_16h5"}) {
    pattern::CharucoOptions o;
    o.dictionary = dictionary;
    const Shot shot = Render(pattern::MakeCharucoBoard(o, 4), 15.0, 30.0, {0, 0}, true, 4);
    CharucoPlate plate = Charuco();
    plate.dictionary = dictionary;
    const BoardDetection d = DetectCharuco(shot.image, plate);
    ASSERT_TRUE(d.found) << dictionary << ": " << d.message;
    EXPECT_EQ(d.markers, 17) << dictionary;
    EXPECT_EQ(d.observation.point_ids.size(), 24u) << dictionary;
    const Errors e = Compare(d, shot, 4);
    std::cout << "charuco " << dictionary << " tilted 15 deg, noisy: rms " << e.rms << " px\n";
    EXPECT_TRUE(e.identified) << dictionary;
    EXPECT_LT(e.rms, kNoiselessBoundPx + kNoiseAllowancePx) << dictionary;
    // The same board read with an ArUco dictionary of the same bit count finds none of it.
    plate.dictionary =
        std::string(dictionary) == "DICT_APRILTAG_16h5" ? "DICT_4X4_50" : "DICT_6X6_50";
    const BoardDetection other = DetectCharuco(shot.image, plate);
    EXPECT_FALSE(other.found) << dictionary;
  }
}

TEST(CharucoSim, WrongDictionaryFindsNothingAndSaysSo) {
  const Shot shot =
      Render(pattern::MakeCharucoBoard(pattern::CharucoOptions{}, 3), 0.0, 0.0, {0, 0}, false, 3);
  CharucoPlate wrong = Charuco();
  wrong.dictionary = "DICT_6X6_250";
  const BoardDetection d = DetectCharuco(shot.image, wrong);
  EXPECT_FALSE(d.found);
  EXPECT_NE(d.message.find("DICT_6X6_250"), std::string::npos) << d.message;
  EXPECT_FALSE(d.rejected.empty());  // the squares it saw but could not decode
}

TEST(BoardScenario, BoardKindsParseAndBadFieldsAreNamed) {
  const std::string good = R"({"workstation": {"patterns": [
      {"name": "cb", "kind": "chessboard", "chessboard": {"squares_x": 7, "squares_y": 6}},
      {"name": "ch", "kind": "charuco", "charuco": {"dictionary": "DICT_5X5_100"}},
      {"name": "sym", "kind": "chessboard", "chessboard": {"squares_x": 12, "squares_y": 8}},
      {"name": "at", "kind": "charuco", "charuco": {"dictionary": "DICT_APRILTAG_25h9"}}]}})";
  const sim::Scenario s = sim::ParseScenario(good, "good.json", ".");
  ASSERT_EQ(s.workstation.patterns.size(), 4u);
  EXPECT_EQ(s.workstation.patterns[0].kind, sim::PatternKind::kChessboard);
  EXPECT_EQ(s.workstation.patterns[0].chessboard.squares_x, 7);
  EXPECT_EQ(s.workstation.patterns[1].charuco.dictionary, "DICT_5X5_100");
  EXPECT_EQ(s.workstation.patterns[3].charuco.dictionary, "DICT_APRILTAG_25h9");
  const sim::Scene scene = sim::BuildScene(s);
  EXPECT_EQ(scene.planes.size(), 5u);  // table + four boards
  const std::string bad = R"({"workstation": {"patterns": [
      {"name": "ch", "kind": "charuco", "charuco": {"dictionary": "DICT_0"}}]}})";
  try {
    sim::ParseScenario(bad, "bad.json", ".");
    FAIL() << "a bad dictionary was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("workstation.patterns[0].charuco.dictionary"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace waymark
