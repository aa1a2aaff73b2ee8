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
  BoardDetectionOptions sb_only;
  sb_only.corner_subpix = false;
  const Errors es = Compare(DetectChessboard(noisy.image, Chessboard(), sb_only), noisy, 8);
  std::cout << "chessboard tilted 30 deg: noiseless rms " << ec.rms << " px (max " << ec.max
            << "), noise + defocus rms " << en.rms << " px (max " << en.max
            << "), findChessboardCornersSB alone " << es.rms << " px\n";
  EXPECT_LT(en.rms, es.rms);  // the refinement is worth its time
  EXPECT_LT(ec.rms, kNoiselessBoundPx);
  EXPECT_LT(en.rms, kNoiselessBoundPx + kNoiseAllowancePx);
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
      {"name": "ch", "kind": "charuco", "charuco": {"dictionary": "DICT_5X5_100"}}]}})";
  const sim::Scenario s = sim::ParseScenario(good, "good.json", ".");
  ASSERT_EQ(s.workstation.patterns.size(), 2u);
  EXPECT_EQ(s.workstation.patterns[0].kind, sim::PatternKind::kChessboard);
  EXPECT_EQ(s.workstation.patterns[0].chessboard.squares_x, 7);
  EXPECT_EQ(s.workstation.patterns[1].charuco.dictionary, "DICT_5X5_100");
  const sim::Scene scene = sim::BuildScene(s);
  EXPECT_EQ(scene.planes.size(), 3u);  // table + two boards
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
