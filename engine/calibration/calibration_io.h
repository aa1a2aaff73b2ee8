// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Calibration files. Our own JSON (with a schema version) round-trips a stereo rig and its
// quality figures exactly; OpenCV FileStorage YAML and ROS camera_info YAML are exports for other
// tools. Units in files: pixels for intrinsics, metres for translations (the formats' own
// conventions), rotations as 3x3 matrices.

#include <filesystem>
#include <string>

#include "engine/camera/stereo_rig.h"

namespace waymark::calibration {

inline constexpr int kCalibrationFileSchemaVersion = 1;

struct StereoCalibrationFile {
  StereoRig rig;
  std::string rig_serial;     // camera pair identification, free text
  std::string created_utc;    // ISO 8601
  double mean_error_left_px = 0.0;
  double mean_error_right_px = 0.0;
  double rectification_error_px = 0.0;
  int view_count = 0;
};

// Writes atomically (temporary file + rename). Throws EnvironmentError on I/O failure.
void SaveStereoCalibration(const std::filesystem::path& path, const StereoCalibrationFile& file);
// Throws std::invalid_argument naming the file and field when malformed or of a newer schema
// version, EnvironmentError when unreadable.
StereoCalibrationFile LoadStereoCalibration(const std::filesystem::path& path);

// OpenCV FileStorage YAML of one camera: camera_matrix, distortion_coefficients (k1 k2 p1 p2 k3),
// image_width, image_height — readable with cv::FileStorage.
void ExportOpenCvYaml(const std::filesystem::path& path, const CameraModel& camera);
// OpenCV stereo YAML: both cameras plus R, T (right_from_left), R1, R2, P1, P2.
void ExportOpenCvStereoYaml(const std::filesystem::path& path, const StereoRig& rig);

// ROS sensor_msgs/CameraInfo YAML (camera_calibration_parsers format, plumb_bob model) for one
// camera of the rig, with its rectification rotation and projection matrix.
std::string RosCameraInfoYaml(const StereoRig& rig, bool left, const std::string& camera_name);
void ExportRosCameraInfo(const std::filesystem::path& path, const StereoRig& rig, bool left,
                         const std::string& camera_name);

}  // namespace waymark::calibration
