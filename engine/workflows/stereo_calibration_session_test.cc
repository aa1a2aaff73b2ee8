// SPDX-License-Identifier: GPL-3.0-or-later
// StereoCalibrationSession on small simulator-rendered stereo pairs (320 x 256, 40 µm pixels:
// fx = 312.5 px, a 9 x 6 chessboard of 20 mm squares about 450 mm away), so the tests stay fast:
// the good capture, a pair from two moments, swapped cameras, a wrong plate file, images of
// another size, the store round trip and the mono path.
//
// Accuracy bound: right_from_left within 4 sigma of the solver's own uncertainty per axis
// (noiseless renders; the detector's bias, about 0.07 px RMS here, is the only error; at this size
// sigma is about 0.8 mm along z and 0.2 deg, the seed gives 1.7 mm / 0.12 deg).

#include "engine/workflows/stereo_calibration_session.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <iterator>
#include <random>

#include "engine/calibration/calibration_io.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/pattern/boards.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"
#include "engine/store/sqlite_store.h"

namespace waymark::workflows {
namespace {
using namespace waymark::calibration;

sim::CameraOptions Optics() {
  sim::CameraOptions optics;
  optics.width_px = 320;
  optics.height_px = 256;
  optics.pixel_size_um = 40.0;
  optics.distortion = Distortion{-0.1, 0.05, 0.0, 0.0, 0.0};
  return optics;
}

// The right camera 100 mm to the right of the left one (+x of the left camera), turned 4 deg
// towards it.
Pose TrueRightFromLeft() {
  const Pose left_from_right(
      Eigen::AngleAxisd(RadFromDeg(-4.0), Eigen::Vector3d::UnitY()).toRotationMatrix(),
      Eigen::Vector3d(0.1, 0.0, 0.0));
  return left_from_right.inverse();
}

struct Capture {
  std::vector<FramePair> pairs;
};

const Capture& Rendered() {
  static const Capture capture = [] {
    sim::Scene scene;
    scene.planes.push_back(
        {"board", Pose::Identity(), pattern::MakeChessboard(pattern::ChessboardOptions{}, 1)});
    scene.lights.push_back(sim::LightOptions{});
    sim::RenderOptions render;
    render.defocus = false;
    const sim::Renderer renderer(scene, render);
    const sim::CameraOptions optics = Optics();
    const CameraModel camera = optics.Model();
    sim::NoiseOptions noise;
    noise.enabled = false;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> tilt(-30.0, 30.0);
    std::uniform_real_distribution<double> spin(-20.0, 20.0);
    std::uniform_real_distribution<double> ox(-0.03, 0.03);
    std::uniform_real_distribution<double> oy(-0.025, 0.025);
    std::uniform_real_distribution<double> z(0.42, 0.5);
    Capture c;
    for (int i = 0; i < 12; ++i) {
      const double tx = i < 3 ? 0.0 : tilt(rng);
      const double ty = i < 3 ? 0.0 : tilt(rng);
      const Eigen::Matrix3d r =
          RotationFromEuler({RadFromDeg(tx), RadFromDeg(ty), RadFromDeg(spin(rng))}) *
          Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
      // Looking at the board from between the two cameras.
      const Eigen::Vector3d position = r * Eigen::Vector3d(-0.05 - ox(rng), -oy(rng), -z(rng));
      const Pose world_from_left(r, position);
      const Pose world_from_right = world_from_left * TrueRightFromLeft().inverse();
      FramePair pair;
      pair.left = sim::ExposeImage(renderer.RenderOptics(camera, optics, world_from_left), noise,
                                   5000.0, 0.0, 1.5, 1);
      pair.right = sim::ExposeImage(renderer.RenderOptics(camera, optics, world_from_right), noise,
                                    5000.0, 0.0, 1.5, 2);
      c.pairs.push_back(std::move(pair));
    }
    return c;
  }();
  return capture;
}

PlateDescription Chessboard() {
  PlateDescription plate;
  plate.kind = PlateKind::kChessboard;
  return plate;  // 9 x 6 squares of 20 mm, as rendered
}

StereoCalibrationSession SessionWith(const std::vector<FramePair>& pairs,
                                     StereoCalibrationSessionOptions options = {},
                                     store::Store* store = nullptr) {
  StereoCalibrationSession session(Chessboard(), options, store);
  for (const FramePair& p : pairs) session.AddView(p);
  return session;
}

// The clean capture, detected once; each test gets its own copy.
StereoCalibrationSession GoodSession() {
  static const StereoCalibrationSession session = SessionWith(Rendered().pairs);
  return session;
}

const VerdictReason* Find(const Verdict& verdict, const std::string& rule) {
  for (const VerdictReason& r : verdict.reasons()) {
    if (r.rule == rule) return &r;
  }
  return nullptr;
}

std::filesystem::path TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("waymark_session_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::filesystem::path WriteCapture(const std::string& name, const std::vector<FramePair>& pairs) {
  const auto dir = TempDir(name);
  CaptureManifest manifest;
  manifest.source = "RIG-TEST-1";
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const std::string stem = "view_" + std::to_string(i);
    SaveGreyImage(dir / (stem + "_left.png"), pairs[i].left);
    SaveGreyImage(dir / (stem + "_right.png"), pairs[i].right);
    manifest.views.push_back({stem + "_left.png", stem + "_right.png", std::nullopt});
  }
  SaveCaptureManifest(dir, manifest);
  return dir;
}

std::vector<std::uint8_t> Bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// right_from_left within 4 sigma of the solver's own uncertainty, per axis (the small images
// leave it loose: about 0.8 mm in z and 0.2 deg here).
void ExpectWithinFourSigma(const StereoCalibrationSessionResult& r) {
  ASSERT_EQ(r.stereo.extrinsic_std.size(), 6u);
  const Pose& estimated = r.rig().right_from_left();
  const Eigen::AngleAxisd rotation(estimated.rotation().transpose() *
                                   TrueRightFromLeft().rotation());
  const Eigen::Vector3d rotation_error = rotation.angle() * rotation.axis();
  const Eigen::Vector3d translation_error =
      estimated.translation() - TrueRightFromLeft().translation();
  for (int k = 0; k < 3; ++k) {
    const auto i = static_cast<std::size_t>(k);
    EXPECT_LT(std::abs(rotation_error[k]), 4.0 * r.stereo.extrinsic_std[i]) << "rotation " << k;
    EXPECT_LT(std::abs(translation_error[k]), 4.0 * r.stereo.extrinsic_std[i + 3])
        << "translation " << k;
  }
  EXPECT_NEAR(MmFromM(r.rig().BaselineM()), 100.0, 4.0 * MmFromM(r.stereo.extrinsic_std[5]) + 0.5);
}

TEST(StereoCalibrationSession, GoodPairsGiveTheTrueRigAndEveryRuleAsAReason) {
  StereoCalibrationSession session = GoodSession();
  for (const ViewFeedback& f : session.Feedback()) {
    EXPECT_TRUE(f.left.found) << f.view << ": " << f.left.message;
    EXPECT_TRUE(f.right.found) << f.view << ": " << f.right.message;
    EXPECT_EQ(f.left.points, 40);
  }
  const StereoCalibrationSessionResult r = session.Solve();
  ASSERT_TRUE(r.solved) << r.message;
  ExpectWithinFourSigma(r);
  EXPECT_TRUE(r.disagreeing_pairs.empty());
  EXPECT_LT(r.rms_px, 0.5);
  EXPECT_GT(r.rms_left_px, 0.0);
  EXPECT_GT(r.rms_right_px, 0.0);
  for (const char* rule : {"stereo.rms_px", "stereo.rectification_px", "stereo.rms_vs_mono",
                           "calibration.views_used", "coverage.left", "coverage.right"}) {
    const VerdictReason* reason = Find(r.verdict, rule);
    ASSERT_NE(reason, nullptr) << rule;
    EXPECT_FALSE(reason->message.empty());
    EXPECT_FALSE(reason->source.empty());
  }
  EXPECT_EQ(Find(r.verdict, "stereo.rms_px")->limit, 0.5);
  EXPECT_EQ(Find(r.verdict, "stereo.rms_px")->level, VerdictLevel::kGood);
  EXPECT_EQ(Find(r.verdict, "stereo.rectification_px")->limit, 0.1);
  EXPECT_EQ(Find(r.verdict, "calibration.views_used")->value, 12.0);
  EXPECT_EQ(Find(r.verdict, "stereo.right_camera_side"), nullptr);
  const std::string report = session.Report(r);
  EXPECT_NE(report.find("each camera alone left"), std::string::npos) << report;
  EXPECT_NE(report.find("Rectification error (Eq. 39)"), std::string::npos);
  EXPECT_NE(report.find("Verdict: "), std::string::npos);
}

TEST(StereoCalibrationSession, APairFromTwoMomentsIsLeftOut) {
  std::vector<FramePair> pairs = Rendered().pairs;
  pairs[4].right = Rendered().pairs[7].right;  // the right camera fired at another placement
  StereoCalibrationSession session = SessionWith(pairs);
  const StereoCalibrationSessionResult r = session.Solve();
  ASSERT_TRUE(r.solved) << r.message;
  ASSERT_EQ(r.disagreeing_pairs, std::vector<int>{4});
  EXPECT_TRUE(r.views[4].left_out);
  EXPECT_FALSE(r.views[4].used_left);
  EXPECT_NE(r.views[4].status.find("do not agree"), std::string::npos);
  const VerdictReason* reason = Find(r.verdict, "stereo.pair_disagreement");
  ASSERT_NE(reason, nullptr);
  EXPECT_GT(reason->value, reason->limit);
  EXPECT_NE(reason->message.find("not taken at the same moment?"), std::string::npos);
  // Without the pair the rig is as good as from the clean capture.
  ExpectWithinFourSigma(r);
  EXPECT_LT(r.rms_px, 0.5);
}

TEST(StereoCalibrationSession, UnsynchronisedCamerasAreNotGoodEnough) {
  // Every right image from the next placement: each camera alone fits, the pair does not.
  std::vector<FramePair> pairs = Rendered().pairs;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    pairs[i].right = Rendered().pairs[(i + 1) % pairs.size()].right;
  }
  StereoCalibrationSession session = SessionWith(pairs);
  const StereoCalibrationSessionResult r = session.Solve();
  ASSERT_TRUE(r.solved) << r.message;
  const VerdictReason* reason = Find(r.verdict, "stereo.rms_vs_mono");
  ASSERT_NE(reason, nullptr);
  EXPECT_EQ(reason->level, VerdictLevel::kNotGoodEnough) << reason->message;
  EXPECT_GT(reason->value, 3.0);
  EXPECT_NE(reason->message.find("synchronised"), std::string::npos);
  EXPECT_LT(r.rms_left_px, 0.5);
  EXPECT_FALSE(r.verdict.IsUsable());
}

TEST(StereoCalibrationSession, SwappedCamerasGiveAWarning) {
  std::vector<FramePair> pairs = Rendered().pairs;
  for (FramePair& p : pairs) std::swap(p.left, p.right);
  StereoCalibrationSession session = SessionWith(pairs);
  const StereoCalibrationSessionResult r = session.Solve();
  ASSERT_TRUE(r.solved) << r.message;
  const VerdictReason* reason = Find(r.verdict, "stereo.right_camera_side");
  ASSERT_NE(reason, nullptr);
  EXPECT_EQ(reason->level, VerdictLevel::kUsable);
  EXPECT_NEAR(reason->value, -100.0, 1.0);  // mm: the right camera 100 mm to the left
  EXPECT_NE(reason->message.find("swapped"), std::string::npos);
  EXPECT_FALSE(r.verdict.IsGood());
}

TEST(StereoCalibrationSession, AWrongPlateFileIsNamedOnceWithWhatWasSeen) {
  PlateDescription charuco;
  charuco.kind = PlateKind::kCharuco;  // a ChArUco file for images of a chessboard
  StereoCalibrationSession session(charuco);
  for (int i = 0; i < 4; ++i) session.AddView(Rendered().pairs[static_cast<std::size_t>(i)]);
  const StereoCalibrationSessionResult r = session.Solve();
  EXPECT_FALSE(r.solved);
  EXPECT_NE(r.message.find("plate description"), std::string::npos) << r.message;
  const std::string report = session.DetectionReport();
  EXPECT_NE(report.find("the plate description is probably wrong"), std::string::npos) << report;
  // The rendered board: 9 x 6 squares (the grid's orientation decides which comes first).
  EXPECT_TRUE(report.find("a chessboard with 8 x 5 inner corners") != std::string::npos ||
              report.find("a chessboard with 5 x 8 inner corners") != std::string::npos)
      << report;
  EXPECT_NE(report.find("the same in 7 other images"), std::string::npos) << report;
  // One line per distinct message, not one per image.
  EXPECT_LT(std::count(report.begin(), report.end(), '\n'), 6) << report;
}

TEST(StereoCalibrationSession, AnImageOfAnotherSizeIsFoundBeforeAnyDetection) {
  const auto dir = TempDir("sizes");
  CaptureManifest manifest;
  for (int i = 0; i < 6; ++i) {
    const std::string stem = "v" + std::to_string(i);
    SaveGreyImage(dir / (stem + "_l.png"), Image8(64, 48, 128));
    SaveGreyImage(dir / (stem + "_r.png"), Image8(i == 5 ? 32 : 64, i == 5 ? 24 : 48, 128));
    manifest.views.push_back({stem + "_l.png", stem + "_r.png", std::nullopt});
  }
  SaveCaptureManifest(dir, manifest);
  struct Recorder final : ProgressSink {
    int reports = 0;
    void Report(double, std::string_view) override { ++reports; }
  } progress;
  StereoCalibrationSession session(Chessboard());
  try {
    session.AddCaptureDirectory(dir, SessionCameras::kStereo, {}, progress);
    FAIL() << "a mismatched size was accepted";
  } catch (const BadInput& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("v5_r.png: image is 32 x 24, but "), std::string::npos) << message;
    EXPECT_NE(message.find("v0_l.png is 64 x 48"), std::string::npos) << message;
  }
  EXPECT_EQ(progress.reports, 0);  // nothing was detected
}

TEST(StereoCalibrationSession, SavedCalibrationReadsBackIdentical) {
  const auto dir = WriteCapture("store", Rendered().pairs);
  const auto db_dir = TempDir("store_db");
  auto store = store::OpenSqliteStore(db_dir / "w.db");
  StereoCalibrationSession session(Chessboard(), {}, store.get());
  session.AddCaptureDirectory(dir);
  const StereoCalibrationSessionResult r = session.Solve();
  ASSERT_TRUE(r.solved) << r.message;
  const store::StereoCalibrationId first = session.Save(r, /*activate=*/false);
  const store::StereoCalibrationId id = session.Save(r, /*activate=*/true);
  const auto rig = store->CameraRigBySerial("RIG-TEST-1");
  ASSERT_TRUE(rig.has_value());
  ASSERT_EQ(store->CameraRigs().size(), 1u);  // the second save found the rig by its serial
  EXPECT_EQ(store->CameraRigs()[0].id, rig->id);
  const auto back = store->StereoCalibration(id);
  ASSERT_TRUE(back.has_value());
  EXPECT_TRUE(back->active);
  EXPECT_FALSE(store->StereoCalibration(first)->active);
  EXPECT_EQ(back->rig, rig->id);
  EXPECT_EQ(store->StereoCalibrationHistory(rig->id).size(), 2u);
  const StereoRig& solved = r.rig();
  EXPECT_EQ(back->left.width_px, 320);
  EXPECT_EQ(back->left.camera_matrix[0], solved.left().intrinsics().fx);
  EXPECT_EQ(back->right.camera_matrix[5], solved.right().intrinsics().cy);
  EXPECT_EQ(back->left.distortion,
            (std::vector<double>{solved.left().distortion().k1, solved.left().distortion().k2,
                                 solved.left().distortion().p1, solved.left().distortion().p2,
                                 solved.left().distortion().k3}));
  EXPECT_TRUE(back->right_from_left.IsApprox(solved.right_from_left(), 1e-15, 1e-15));
  EXPECT_EQ(back->rms_px, r.rms_px);
  EXPECT_GT(back->epipolar_rms_px, 0.0);
  EXPECT_LT(back->epipolar_rms_px, 0.5);
  EXPECT_NE(back->notes.find("rectification error"), std::string::npos);
  ASSERT_EQ(back->views.size(), 12u);
  for (std::size_t i = 0; i < back->views.size(); ++i) {
    const store::StereoViewRecord& v = back->views[i];
    EXPECT_EQ(v.view_index, static_cast<int>(i));
    EXPECT_TRUE(v.accepted) << v.rejection_reason;
    EXPECT_GT(v.rms_px, 0.0);
    EXPECT_EQ(store->ReadImage(v.left_image),
              Bytes(dir / ("view_" + std::to_string(i) + "_left.png")));
    EXPECT_EQ(store->ReadImage(v.right_image),
              Bytes(dir / ("view_" + std::to_string(i) + "_right.png")));
  }
  // The exported JSON carries the RMS and the verdict.
  SessionExportPaths paths;
  paths.json = db_dir / "calib.json";
  session.Export(r, paths);
  const StereoCalibrationFile file = LoadStereoCalibration(paths.json);
  EXPECT_EQ(file.rms_px, r.rms_px);
  EXPECT_EQ(file.rms_left_px, r.rms_left_px);
  EXPECT_EQ(file.verdict.level, std::string(ToString(r.verdict.level())));
  EXPECT_EQ(file.verdict.reasons.size(), r.verdict.reasons().size());
  EXPECT_EQ(file.rig_serial, "RIG-TEST-1");
}

TEST(StereoCalibrationSession, SaveWithoutAStoreIsRefused) {
  StereoCalibrationSession session = GoodSession();
  const StereoCalibrationSessionResult r = session.Solve();
  ASSERT_TRUE(r.solved);
  EXPECT_THROW(session.Save(r, true), BadInput);
}

TEST(StereoCalibrationSession, MonoPathJudgesOneCamera) {
  StereoCalibrationSession session = GoodSession();
  const StereoCalibrationSessionResult r = session.Solve(SessionCameras::kRight);
  ASSERT_TRUE(r.solved) << r.message;
  EXPECT_NEAR(r.mono.camera.intrinsics().fx, 312.5, 2.0);
  ASSERT_NE(Find(r.verdict, "mono.rms_px"), nullptr);
  EXPECT_EQ(Find(r.verdict, "calibration.views_used")->value, 12.0);
  EXPECT_TRUE(r.right_coverage.has_value());
  EXPECT_FALSE(r.left_coverage.has_value());
  EXPECT_NE(session.Report(r).find("Mono calibration of the right camera"), std::string::npos);
}

TEST(StereoCalibrationSession, CoverageAdvisesTheNextPlacement) {
  StereoCalibrationSession session = SessionWith({Rendered().pairs[0]});
  const CoverageReport coverage = session.Coverage(true);
  EXPECT_LT(coverage.score, 0.8);
  EXPECT_FALSE(coverage.advice.empty());
}

TEST(StereoCalibrationSession, BadOptionsAreAllReported) {
  StereoCalibrationSessionOptions options;
  options.good_rms_px = -1.0;
  options.good_coverage = 2.0;
  options.disagreement_factor = 0.5;
  const auto problems = options.Validate();
  EXPECT_EQ(problems.size(), 3u);
  EXPECT_THROW({ const StereoCalibrationSession session(Chessboard(), options); }, BadInput);
}

TEST(StereoCalibrationSession, LiveViewsOfAnotherSizeAreRefused) {
  StereoCalibrationSession session(Chessboard());
  session.AddView(Rendered().pairs[0]);
  FramePair small;
  small.left = Image8(32, 24);
  small.right = Image8(32, 24);
  EXPECT_THROW(session.AddView(small), BadInput);
}

}  // namespace
}  // namespace waymark::workflows
