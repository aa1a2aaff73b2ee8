// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/capture.h"

#include <gtest/gtest.h>

#include <fstream>

#include "engine/core/errors.h"

namespace waymark::calibration {
namespace {

std::filesystem::path FreshDirectory(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("waymark_capture_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::string LoadError(const std::filesystem::path& dir) {
  try {
    LoadCaptureManifest(dir);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

void WriteManifest(const std::filesystem::path& dir, const std::string& text) {
  std::ofstream(dir / kCaptureManifestName) << text;
}

TEST(CaptureManifest, RoundTripsViewsAndRobotPoses) {
  const auto dir = FreshDirectory("round_trip");
  CaptureManifest m;
  m.kind = CaptureKind::kHandEye;
  m.source = "test";
  m.views.push_back({"a_left.png", "a_right.png",
                     Pose::FromTranslationRotationVector({0.5, -0.1, 0.4}, {3.0, 0.1, -0.2})});
  m.views.push_back({"b_left.png", "b_right.png",
                     Pose::FromTranslationRotationVector({0.45, 0.05, 0.42}, {2.9, -0.3, 0.1})});
  SaveCaptureManifest(dir, m);
  const CaptureManifest back = LoadCaptureManifest(dir);
  EXPECT_EQ(back.kind, CaptureKind::kHandEye);
  EXPECT_EQ(back.source, "test");
  ASSERT_EQ(back.views.size(), 2u);
  EXPECT_EQ(back.views[1].left, "b_left.png");
  EXPECT_EQ(back.views[1].right, "b_right.png");
  ASSERT_TRUE(back.views[1].base_from_flange.has_value());
  const PoseDifference d =
      Difference(*back.views[1].base_from_flange, *m.views[1].base_from_flange);
  EXPECT_LT(d.translation_m, 1e-9);
  EXPECT_LT(d.rotation_rad, 1e-9);
}

TEST(CaptureManifest, MapCapturesRoundTripTheirPairs) {
  const auto dir = FreshDirectory("map_round_trip");
  CaptureManifest m;
  m.kind = CaptureKind::kMap;
  CaptureView a;
  a.pairs = {{"a0_l.png", "a0_r.png"}, {"a1_l.png", "a1_r.png"}, {"a2_l.png", "a2_r.png"}};
  a.base_from_flange = Pose::FromTranslationRotationVector({0.5, -0.1, 0.4}, {3.0, 0.1, -0.2});
  CaptureView b;  // no robot pose (optional in a map capture)
  b.pairs = {{"b0_l.png", "b0_r.png"}};
  m.views = {a, b};
  SaveCaptureManifest(dir, m);
  const CaptureManifest back = LoadCaptureManifest(dir);
  EXPECT_EQ(back.kind, CaptureKind::kMap);
  ASSERT_EQ(back.views.size(), 2u);
  ASSERT_EQ(back.views[0].pairs.size(), 3u);
  EXPECT_EQ(back.views[0].pairs[2].right, "a2_r.png");
  EXPECT_EQ(back.views[0].left, "a0_l.png");  // the first pair, for code that reads one pair
  EXPECT_EQ(back.views[0].right, "a0_r.png");
  ASSERT_TRUE(back.views[0].base_from_flange.has_value());
  EXPECT_FALSE(back.views[1].base_from_flange.has_value());
  ASSERT_EQ(back.views[1].pairs.size(), 1u);
  EXPECT_EQ(ToString(CaptureKind::kMap), "map");
  // Every pair's image is checked, not only the first.
  for (const auto& name :
       {"a0_l.png", "a0_r.png", "a1_l.png", "a1_r.png", "a2_l.png", "b0_l.png", "b0_r.png"}) {
    SaveGreyImage(dir / name, Image8(16, 12, 50));
  }
  SaveGreyImage(dir / "a2_r.png", Image8(8, 6, 50));
  try {
    CheckCaptureImageSizes(dir, back, CaptureCameras::kBoth);
    FAIL() << "a pair of another size was accepted";
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("a2_r.png: image is 8 x 6"), std::string::npos)
        << e.what();
  }
  // A stereo capture written and read as before (version 1, left/right per view).
  CaptureManifest stereo;
  stereo.views.push_back({"l.png", "r.png", std::nullopt});
  SaveCaptureManifest(dir, stereo);
  const CaptureManifest stereo_back = LoadCaptureManifest(dir);
  EXPECT_EQ(stereo_back.kind, CaptureKind::kStereo);
  EXPECT_TRUE(stereo_back.views[0].pairs.empty());
}

TEST(CaptureManifestBadInput, MapViewsListPairs) {
  const auto dir = FreshDirectory("map_bad");
  const std::string head = R"({"format": "waymark-capture", "version": 1, "kind": "map", )";
  WriteManifest(dir, head + R"("views": [{"left": "l.png", "right": "r.png"}]})");
  EXPECT_NE(LoadError(dir).find("views[0].left: unknown field (a map view lists its images in "
                                "\"pairs\")"),
            std::string::npos)
      << LoadError(dir);
  WriteManifest(dir, head + R"("views": [{"pairs": []}]})");
  EXPECT_NE(LoadError(dir).find("views[0].pairs: missing or empty"), std::string::npos)
      << LoadError(dir);
  WriteManifest(dir, head + R"("views": [{"pairs": [{"left": "l.png"}]}]})");
  EXPECT_NE(LoadError(dir).find("views[0].pairs[0].right: missing"), std::string::npos)
      << LoadError(dir);
  WriteManifest(dir, head + R"("views": [{"pairs": [{"left": "l.png", "right": "r.png",
      "middle": "m.png"}]}]})");
  EXPECT_NE(LoadError(dir).find("views[0].pairs[0].middle: unknown field"), std::string::npos)
      << LoadError(dir);
  // A stereo view with pairs is not a map view.
  WriteManifest(dir, R"({"format": "waymark-capture", "version": 1, "kind": "stereo",
      "views": [{"left": "l.png", "right": "r.png", "pairs": []}]})");
  EXPECT_NE(LoadError(dir).find("views[0].pairs: unknown field"), std::string::npos)
      << LoadError(dir);
}

TEST(CaptureManifestBadInput, EachProblemNamesFileAndField) {
  EXPECT_NE(LoadError("/nonexistent/capture").find("not a directory"), std::string::npos);
  const auto dir = FreshDirectory("bad");
  EXPECT_NE(LoadError(dir).find("capture.json: missing"), std::string::npos);
  const std::string head = R"({"format": "waymark-capture", "version": 1, )";
  WriteManifest(dir, head + R"("kind": "stereo", "views": []})");
  EXPECT_NE(LoadError(dir).find("views: empty"), std::string::npos);
  WriteManifest(dir, head + R"("kind": "mono", "views": []})");
  EXPECT_NE(LoadError(dir).find("kind: expected \"stereo\", \"handeye\" or \"map\""),
            std::string::npos);
  WriteManifest(dir, head + R"("kind": "stereo", "views": [{"left": "l.png"}]})");
  EXPECT_NE(LoadError(dir).find("views[0].right: missing"), std::string::npos) << LoadError(dir);
  WriteManifest(dir,
                head + R"("kind": "stereo", "views": [{"left": "/abs/l.png", "right": "r.png"}]})");
  EXPECT_NE(LoadError(dir).find("views[0].left: must be relative"), std::string::npos);
  WriteManifest(dir,
                head + R"("kind": "handeye", "views": [{"left": "l.png", "right": "r.png"}]})");
  EXPECT_NE(LoadError(dir).find("views[0].base_from_flange: missing"), std::string::npos);
  WriteManifest(dir, head + R"("kind": "handeye", "views": [{"left": "l.png", "right": "r.png",
      "base_from_flange": {"xyz_mm": [1, 2], "rotvec_rad": [0, 0, 0]}}]})");
  EXPECT_NE(LoadError(dir).find("views[0].base_from_flange.xyz_mm: expected [x, y, z]"),
            std::string::npos);
  WriteManifest(dir,
                R"({"format": "waymark-capture", "version": 7, "kind": "stereo", "views": []})");
  EXPECT_NE(LoadError(dir).find("version: 7 is not supported"), std::string::npos);
  WriteManifest(dir, R"({"format": "other", "version": 1, "kind": "stereo", "views": []})");
  EXPECT_NE(LoadError(dir).find("format: expected \"waymark-capture\""), std::string::npos);
  WriteManifest(dir, head + R"("kind": "stereo", "extra": 1, "views": []})");
  EXPECT_NE(LoadError(dir).find("extra: unknown field"), std::string::npos);
  WriteManifest(dir, "{oops");
  EXPECT_NE(LoadError(dir).find("not valid JSON"), std::string::npos);
}

TEST(CaptureImages, DifferentSizesAndMissingFilesAreBadInput) {
  const auto dir = FreshDirectory("images");
  SaveGreyImage(dir / "l0.png", Image8(64, 48, 100));
  SaveGreyImage(dir / "r0.png", Image8(64, 48, 100));
  SaveGreyImage(dir / "l1.png", Image8(64, 48, 100));
  SaveGreyImage(dir / "r1.png", Image8(32, 24, 100));
  const Image8 back = LoadGreyImage(dir / "l0.png");
  EXPECT_EQ(back.width, 64);
  EXPECT_EQ(back.height, 48);
  EXPECT_EQ(back.at(10, 10), 100);
  CaptureManifest m;
  m.views = {{"l0.png", "r0.png", std::nullopt}, {"l1.png", "r1.png", std::nullopt}};
  PlateDescription plate;  // circle plate: nothing is found in flat images, which is fine here
  try {
    DetectCapture(dir, m, plate, CaptureCameras::kBoth);
    FAIL() << "differing sizes were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("r1.png: image is 32 x 24, but"), std::string::npos)
        << e.what();
  }
  // One camera only: the right images are not read.
  const CaptureDetections left = DetectCapture(dir, m, plate, CaptureCameras::kLeft);
  EXPECT_EQ(left.width, 64);
  EXPECT_FALSE(left.left[0].found);
  m.views[0].left = "missing.png";
  EXPECT_THROW(DetectCapture(dir, m, plate, CaptureCameras::kLeft), std::invalid_argument);
  std::ofstream(dir / "junk.png") << "not a png";
  EXPECT_THROW(LoadGreyImage(dir / "junk.png"), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::calibration
