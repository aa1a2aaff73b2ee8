// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/calibration_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/core.hpp>

#include "engine/calibration/synthetic_views_test_util.h"
#include "engine/core/errors.h"

namespace waymark::calibration {
namespace {

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("waymark_calib_io_" + name);
}

StereoRig Rig() { return StereoRig(TrueLeft(), TrueRight(), TrueRightFromLeft()); }

TEST(CalibrationIo, JsonRoundTripIsExact) {
  StereoCalibrationFile f{Rig(), "GO-5000 #1234/#1235", "2026-12-13T08:00:00Z", 0.0968, 0.0971,
                          0.071, 60};
  const auto path = TempPath("rig.json");
  SaveStereoCalibration(path, f);
  const StereoCalibrationFile back = LoadStereoCalibration(path);
  EXPECT_EQ(back.rig.left().Parameters(), f.rig.left().Parameters());
  EXPECT_EQ(back.rig.right().Parameters(), f.rig.right().Parameters());
  EXPECT_TRUE(back.rig.right_from_left().IsApprox(f.rig.right_from_left(), 1e-15, 1e-14));
  EXPECT_EQ(back.rig_serial, f.rig_serial);
  EXPECT_EQ(back.view_count, 60);
  EXPECT_DOUBLE_EQ(back.rectification_error_px, 0.071);
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
}

TEST(CalibrationIo, BadFilesNameTheProblem) {
  const auto path = TempPath("bad.json");
  auto message_for = [&](const std::string& text) -> std::string {
    std::ofstream(path) << text;
    try {
      LoadStereoCalibration(path);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message_for("{").find("not valid JSON"), std::string::npos);
  EXPECT_NE(message_for(R"({"schema_version": 99, "kind": "waymark.stereo_calibration"})")
                .find("newer than this Waymark"),
            std::string::npos);
  EXPECT_NE(message_for(R"({"schema_version": 1, "kind": "other"})").find(".kind"),
            std::string::npos);
  // A field missing inside the left camera is named with its path.
  StereoCalibrationFile f{Rig(), "", "", 0.0, 0.0, 0.0, 0};
  SaveStereoCalibration(path, f);
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto pos = text.find("\"fx\"");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 4, "\"fX\"");
  EXPECT_NE(message_for(text).find(".left.fx"), std::string::npos) << message_for(text);
  EXPECT_THROW(LoadStereoCalibration("/nonexistent/rig.json"), EnvironmentError);
  EXPECT_THROW(SaveStereoCalibration("/nonexistent/dir/rig.json", f), EnvironmentError);
}

TEST(CalibrationIo, OpenCvYamlReadsBackWithFileStorage) {
  const auto path = TempPath("opencv_stereo.yaml");
  const StereoRig rig = Rig();
  ExportOpenCvStereoYaml(path, rig);
  cv::FileStorage fs(path.string(), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat k, d, t;
  fs["camera_matrix_left"] >> k;
  fs["distortion_coefficients_left"] >> d;
  fs["T"] >> t;
  EXPECT_DOUBLE_EQ(k.at<double>(0, 0), rig.left().intrinsics().fx);
  EXPECT_DOUBLE_EQ(k.at<double>(1, 2), rig.left().intrinsics().cy);
  EXPECT_DOUBLE_EQ(d.at<double>(0, 4), rig.left().distortion().k3);  // OpenCV order k1 k2 p1 p2 k3
  EXPECT_DOUBLE_EQ(d.at<double>(0, 2), rig.left().distortion().p1);
  EXPECT_NEAR(t.at<double>(0), rig.right_from_left().translation().x(), 1e-15);
  EXPECT_EQ(static_cast<int>(fs["image_width_left"]), 2560);
}

TEST(CalibrationIo, RosCameraInfoHasTheRequiredKeys) {
  const StereoRig rig = Rig();
  const std::string yaml = RosCameraInfoYaml(rig, false, "waymark_right");
  for (const char* key : {"image_width: 2560", "image_height: 2048", "camera_name: waymark_right",
                          "camera_matrix:", "distortion_model: plumb_bob",
                          "distortion_coefficients:", "rectification_matrix:",
                          "projection_matrix:\n  rows: 3\n  cols: 4"}) {
    EXPECT_NE(yaml.find(key), std::string::npos) << key;
  }
  // The right projection matrix carries Tx = -f * baseline.
  const double tx = rig.ComputeRectification().projection_right(0, 3);
  EXPECT_NEAR(tx, -rig.ComputeRectification().projection_right(0, 0) * rig.BaselineM(), 1e-9);
}

}  // namespace
}  // namespace waymark::calibration
