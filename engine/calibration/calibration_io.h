// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Calibration files. Our own JSON (with a schema version) round-trips a stereo rig and its
// quality figures exactly; OpenCV FileStorage YAML and ROS camera_info YAML are exports for other
// tools. Units in files: pixels for intrinsics, metres for translations (the formats' own
// conventions), rotations as 3x3 matrices.

#include <filesystem>
#include <string>
#include <vector>

#include "engine/camera/stereo_rig.h"

namespace waymark::calibration {

inline constexpr int kCalibrationFileSchemaVersion = 1;

// The verdict of the calibration (engine/workflows/verdict.h), as text and numbers in the file.
struct CalibrationFileReason {
  std::string level;    // "good", "usable", "not good enough"
  std::string rule;     // e.g. "stereo.rms_px"
  std::string source;   // where the rule comes from
  double value = 0.0;   // measured, in `unit`
  double limit = 0.0;   // the rule's limit, in `unit`
  std::string unit;     // "px", "views", "" (a score)
  std::string message;  // plain words
};
struct CalibrationFileVerdict {
  std::string level;  // empty: the file carries no verdict (files written before it existed)
  std::vector<CalibrationFileReason> reasons;
};

struct StereoCalibrationFile {
  StereoRig rig;
  std::string rig_serial;   // camera pair identification, free text
  std::string created_utc;  // ISO 8601
  double mean_error_left_px = 0.0;
  double mean_error_right_px = 0.0;
  double rectification_error_px = 0.0;
  int view_count = 0;
  double rms_left_px = 0.0;   // reprojection RMS of the left camera calibrated alone
  double rms_right_px = 0.0;  // and of the right camera
  double rms_px = 0.0;        // reprojection RMS of the joint stereo solve
  CalibrationFileVerdict verdict;
};

// Writes atomically (temporary file + rename). Throws EnvironmentError on I/O failure.
void SaveStereoCalibration(const std::filesystem::path& path, const StereoCalibrationFile& file);
// Throws std::invalid_argument naming the file and field when malformed or of a newer schema
// version, EnvironmentError when unreadable.
StereoCalibrationFile LoadStereoCalibration(const std::filesystem::path& path);

// One camera calibrated alone (`waymark-cli calibrate mono`).
struct MonoCalibrationFile {
  CameraModel camera;
  std::string camera_name;            // "left" or "right"
  std::vector<double> parameter_std;  // CameraModel::Parameters order; empty if unknown
  double rms_px = 0.0;                // reprojection RMS
  double mean_error_px = 0.0;         // mean |r| (thesis Table 7)
  struct View {
    int view = 0;
    bool used = false;
    bool outlier = false;
    std::string reason;
    int points = 0;
    double rms_px = 0.0;
  };
  std::vector<View> views;
  CalibrationFileVerdict verdict;
};
// Writes atomically; EnvironmentError on I/O failure.
void SaveMonoCalibration(const std::filesystem::path& path, const MonoCalibrationFile& file);

// OpenCV FileStorage YAML of one camera: camera_matrix, distortion_coefficients (k1 k2 p1 p2 k3),
// image_width, image_height — readable with cv::FileStorage.
void ExportOpenCvYaml(const std::filesystem::path& path, const CameraModel& camera);
// OpenCV stereo YAML: both cameras plus R, T (right_from_left), E, F (raw pixels, undistorted:
// x_right^T F x_left = 0) and the rectification R1, R2, P1, P2, Q (as cv::stereoRectify).
void ExportOpenCvStereoYaml(const std::filesystem::path& path, const StereoRig& rig);

// ROS sensor_msgs/CameraInfo YAML (camera_calibration_parsers format, plumb_bob model) for one
// camera of the rig, with its rectification rotation and projection matrix.
std::string RosCameraInfoYaml(const StereoRig& rig, bool left, const std::string& camera_name);
void ExportRosCameraInfo(const std::filesystem::path& path, const StereoRig& rig, bool left,
                         const std::string& camera_name);

}  // namespace waymark::calibration
