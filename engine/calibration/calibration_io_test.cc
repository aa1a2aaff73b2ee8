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
  StereoCalibrationFile f;
  f.rig = Rig();
  f.rig_serial = "GO-5000 #1234/#1235";
  f.created_utc = "2026-12-13T08:00:00Z";
  f.mean_error_left_px = 0.0968;
  f.mean_error_right_px = 0.0971;
  f.rectification_error_px = 0.071;
  f.view_count = 60;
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
  StereoCalibrationFile f;
  f.rig = Rig();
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

TEST(CalibrationIo, StereoYamlCarriesEssentialFundamentalAndQ) {
  const StereoRig rig = Rig();
  const auto path = TempPath("stereo_q.yaml");
  ExportOpenCvStereoYaml(path, rig);
  cv::FileStorage fs(path.string(), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat e, f, q, r1, p2;
  fs["E"] >> e;
  fs["F"] >> f;
  fs["Q"] >> q;
  fs["R1"] >> r1;
  fs["P2"] >> p2;
  ASSERT_EQ(e.rows, 3);
  ASSERT_EQ(f.rows, 3);
  ASSERT_EQ(q.rows, 4);
  ASSERT_EQ(r1.rows, 3);
  ASSERT_EQ(p2.cols, 4);
  Eigen::Matrix3d fe, ee;
  Eigen::Matrix4d qe;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      fe(r, c) = f.at<double>(r, c);
      ee(r, c) = e.at<double>(r, c);
    }
  }
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) qe(r, c) = q.at<double>(r, c);
  }
  // A point in front of the rig: its (distortion-free) pixels satisfy the epipolar constraint.
  const Eigen::Vector3d point(0.03, -0.02, 0.5);
  const Eigen::Vector3d in_right = rig.right_from_left() * point;
  const Eigen::Vector3d xl = rig.left().K() * (point / point.z());
  const Eigen::Vector3d xr = rig.right().K() * (in_right / in_right.z());
  EXPECT_NEAR(xr.dot(fe * xl) / (fe * xl).head<2>().norm(), 0.0, 1e-9);  // px from the line
  const Eigen::Vector3d yl = point / point.z();
  const Eigen::Vector3d yr = in_right / in_right.z();
  EXPECT_NEAR(yr.dot(ee * yl), 0.0, 1e-12);
  // Q turns a rectified pixel and its disparity back into the point (rectified left frame).
  const Rectification& rect = rig.ComputeRectification();
  const Eigen::Vector3d in_rect = rect.rect_from_left * point;
  const Eigen::Vector3d ul = rect.projection_left * in_rect.homogeneous();
  const Eigen::Vector3d ur = rect.projection_right * in_rect.homogeneous();
  const double disparity = ul.x() / ul.z() - ur.x() / ur.z();
  const Eigen::Vector4d back =
      qe * Eigen::Vector4d(ul.x() / ul.z(), ul.y() / ul.z(), disparity, 1.0);
  EXPECT_LT((back.head<3>() / back.w() - in_rect).norm(), 1e-9);
}

TEST(CalibrationIo, JsonCarriesTheRmsAndTheVerdict) {
  StereoCalibrationFile f;
  f.rig = Rig();
  f.rig_serial = "sim";
  f.rms_left_px = 0.11;
  f.rms_right_px = 0.12;
  f.rms_px = 0.13;
  f.verdict.level = "usable";
  f.verdict.reasons.push_back({"usable", "stereo.views", "session option", 8, 10, "views",
                               "8 views used in both cameras; capture at least 10"});
  const auto path = TempPath("verdict.json");
  SaveStereoCalibration(path, f);
  const StereoCalibrationFile back = LoadStereoCalibration(path);
  EXPECT_DOUBLE_EQ(back.rms_left_px, 0.11);
  EXPECT_DOUBLE_EQ(back.rms_right_px, 0.12);
  EXPECT_DOUBLE_EQ(back.rms_px, 0.13);
  EXPECT_EQ(back.verdict.level, "usable");
  ASSERT_EQ(back.verdict.reasons.size(), 1u);
  EXPECT_EQ(back.verdict.reasons[0].rule, "stereo.views");
  EXPECT_DOUBLE_EQ(back.verdict.reasons[0].limit, 10.0);
  EXPECT_EQ(back.verdict.reasons[0].message, f.verdict.reasons[0].message);
}

TEST(CalibrationIo, RosCameraInfoHasTheRequiredKeys) {
  const StereoRig rig = Rig();
  const std::string yaml = RosCameraInfoYaml(rig, false, "waymark_right");
  for (const char* key :
       {"image_width: 2560", "image_height: 2048", "camera_name: waymark_right",
        "camera_matrix:", "distortion_model: plumb_bob", "distortion_coefficients:",
        "rectification_matrix:", "projection_matrix:\n  rows: 3\n  cols: 4"}) {
    EXPECT_NE(yaml.find(key), std::string::npos) << key;
  }
  // The right projection matrix carries Tx = -f * baseline.
  const double tx = rig.ComputeRectification().projection_right(0, 3);
  EXPECT_NEAR(tx, -rig.ComputeRectification().projection_right(0, 0) * rig.BaselineM(), 1e-9);
}

}  // namespace
}  // namespace waymark::calibration
