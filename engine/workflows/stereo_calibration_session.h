// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// StereoCalibrationSession: the whole stereo (or mono) camera calibration a technician runs,
// from the wizard with live frames or from the CLI with a capture directory (docs/capture.md).
//  1. Views: AddView(FramePair) / GrabView(CameraPair) one at a time, or AddCaptureDirectory()
//     (every image's size is checked before anything is detected). Each view gets its detection
//     feedback per camera: found or not, and why.
//  2. Coverage() and its advice say where to put the plate next (calibration_quality.h).
//  3. Solve(): the calibration of engine/calibration/capture.h (perspective-corrected circle
//     marks included), then the session's checks: pairs on which the two cameras disagree (taken
//     at different moments) are left out and the rig solved again; a right camera found on the
//     left side, a stereo RMS far above each camera's own, too few views, poor coverage. Every
//     rule becomes a VerdictReason (rule id, source, value, limit, unit, plain message).
//  4. Save() into the store (stereo calibration with its views and images, active by choice);
//     Export() the JSON, OpenCV YAML and ROS camera_info files.
//
// Frames and units: as camera_calibration.h (metres, radians inside; pixels raw, distorted).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/calibration/calibration_quality.h"
#include "engine/calibration/capture.h"
#include "engine/calibration/plate_description.h"
#include "engine/camera/camera_pair.h"
#include "engine/camera/frame_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/core/progress.h"
#include "engine/store/store.h"
#include "engine/workflows/verdict.h"

namespace waymark::workflows {

struct StereoCalibrationSessionOptions {
  calibration::CaptureDetectionOptions detection;      // plate detection in each image
  calibration::CaptureCalibrationOptions calibration;  // the solver, perspective correction
  double good_rms_px = 0.5;            // reprojection RMS above this: not good enough
  double good_rectification_px = 0.1;  // Eq. 39 error above this: not good enough (thesis 0.071)
  int recommended_views = 10;          // fewer views used (in both cameras): not good enough
  double good_coverage = 0.8;          // coverage score (calibration_quality.h) below: not good
  bool leave_out_disagreeing_pairs = true;  // solve again without pairs the cameras disagree on
  double disagreement_factor = 5.0;         // a pair's transfer error above factor * median ...
  double min_disagreement_px = 2.0;         // ... and above this (px): the cameras disagree on it
  double max_stereo_to_mono_rms = 3.0;  // stereo RMS above this * each camera's own: unsynchronised
  bool keep_images = true;              // live views: keep the PNG bytes for Save()

  // Every problem at once, each naming the field, its value and the rule.
  std::vector<std::string> Validate() const;
};

// What Solve() calibrates.
enum class SessionCameras { kStereo, kLeft, kRight };

// Detection feedback of one view, per camera.
struct CameraViewFeedback {
  bool loaded = false;  // the image was looked at (mono sessions skip the other camera)
  bool found = false;
  int points = 0;       // plate marks identified
  std::string message;  // the detector's plain words: what was found, or why not
};
struct ViewFeedback {
  int view = 0;
  std::string left_name;  // file name, or "live pair N"
  std::string right_name;
  CameraViewFeedback left;
  CameraViewFeedback right;
};

// One view after the solve.
struct ViewOutcome {
  int view = 0;
  bool used_left = false;  // entered the final solve in this camera
  bool used_right = false;
  bool outlier = false;   // flagged by the solver (its reprojection error is far above others)
  bool left_out = false;  // left out: the two cameras disagree on this pair
  int left_points = 0;
  int right_points = 0;
  double left_rms_px = 0.0;
  double right_rms_px = 0.0;
  double disagreement_px = 0.0;  // stereo: RMS of the right marks predicted from the left
  std::string status;            // "ok", "left only", "right only", "not used: ...", "OUTLIER: ..."
};

struct StereoCalibrationSessionResult {
  bool solved = false;  // a calibration came out (its verdict may still be not good enough)
  std::string message;  // when not solved: why, in plain words
  calibration::CalibrationStatus status = calibration::CalibrationStatus::kInvalidInput;
  SessionCameras cameras = SessionCameras::kStereo;
  int width = 0;
  int height = 0;
  calibration::StereoCalibrationResult stereo;  // kStereo: the final solve (the evidence)
  calibration::MonoCalibrationResult mono;      // kLeft / kRight
  double rms_left_px = 0.0;  // each camera calibrated alone (stereo: the mono solves)
  double rms_right_px = 0.0;
  double rms_px = 0.0;  // stereo: the joint solve; mono: the camera's
  std::vector<ViewOutcome> views;
  std::vector<int> disagreeing_pairs;  // left out of the final solve
  std::optional<calibration::CoverageReport> left_coverage;
  std::optional<calibration::CoverageReport> right_coverage;
  Verdict verdict;
  double seconds = 0.0;  // detection and solve

  const StereoRig& rig() const;  // kStereo and solved
};

// Where Export() writes; empty paths are skipped.
struct SessionExportPaths {
  std::filesystem::path json;         // our JSON (stereo: calibration_io.h; mono: its file)
  std::filesystem::path opencv_yaml;  // OpenCV FileStorage YAML
  std::filesystem::path ros_dir;      // stereo: ROS camera_info left.yaml and right.yaml
};

class StereoCalibrationSession {
 public:
  // `store` may be null (then Save() refuses). Throws BadInput when the options are invalid.
  explicit StereoCalibrationSession(calibration::PlateDescription plate,
                                    StereoCalibrationSessionOptions options = {},
                                    store::Store* store = nullptr);

  // Live views. Both images must have the size of the first view's (BadInput otherwise).
  const ViewFeedback& AddView(const FramePair& pair);
  const ViewFeedback& GrabView(CameraPair& cameras);

  // Every view of a capture directory: the manifest, the size of every image (before any
  // detection), then the detection of `cameras` (mono: only that camera's images). BadInput
  // for a missing or malformed manifest, a missing image or a mismatched size.
  const std::vector<ViewFeedback>& AddCaptureDirectory(
      const std::filesystem::path& directory, SessionCameras cameras = SessionCameras::kStereo,
      const CancellationToken& cancel = {}, ProgressSink& progress = NullProgress::Instance());

  int ViewCount() const { return static_cast<int>(feedback_.size()); }
  int Width() const { return detections_.width; }
  int Height() const { return detections_.height; }
  const std::vector<ViewFeedback>& Feedback() const { return feedback_; }
  const calibration::PlateDescription& plate() const { return plate_; }
  const StereoCalibrationSessionOptions& options() const { return options_; }
  // The capture's rig identification (manifest "source"), empty for live views.
  const std::string& source() const { return source_; }

  // How well the views found so far cover one camera's image and tilt range, with advice on the
  // next placement. `camera`: a model of that camera (nominal intrinsics are enough); without
  // one, a 50-degree lens centred on the image is assumed.
  calibration::CoverageReport Coverage(bool left_camera,
                                       const std::optional<CameraModel>& camera = {}) const;

  // The detection feedback in plain words, identical messages collapsed ("...; the same in 58
  // other images"); when no image shows the plate, says the plate description is probably wrong
  // and what the detector saw instead.
  std::string DetectionReport(SessionCameras cameras = SessionCameras::kStereo) const;

  StereoCalibrationSessionResult Solve(SessionCameras cameras = SessionCameras::kStereo,
                                       const CancellationToken& cancel = {},
                                       ProgressSink& progress = NullProgress::Instance());

  // The readable report of a result: views, per-view table, cameras, errors, coverage, verdict.
  std::string Report(const StereoCalibrationSessionResult& result) const;

  // Saves a solved stereo result into the store: the rig (found by serial or created), each view
  // with its images (PNG bytes, by hash), the metrics; `activate` makes it the rig's active
  // calibration. `rig_serial` empty: the capture's source, else "unknown rig". BadInput when
  // there is no store or the result is not a solved stereo calibration.
  store::StereoCalibrationId Save(const StereoCalibrationSessionResult& result, bool activate,
                                  const std::string& rig_serial = {});

  // Writes the files of a solved result. EnvironmentError when a file cannot be written.
  std::vector<std::filesystem::path> Export(const StereoCalibrationSessionResult& result,
                                            const SessionExportPaths& paths) const;

 private:
  const ViewFeedback& Append(const Image8& left, const Image8& right, const std::string& name);
  std::string PlateMismatchAdvice(SessionCameras cameras) const;
  std::vector<std::uint8_t> ImageBytes(int view, bool left) const;

  calibration::PlateDescription plate_;
  StereoCalibrationSessionOptions options_;
  store::Store* store_ = nullptr;
  calibration::CaptureDetections detections_;
  // Live views: one board detector per camera, so a same-parity chessboard keeps its orientation.
  calibration::PlateDetector left_boards_;
  calibration::PlateDetector right_boards_;
  std::vector<ViewFeedback> feedback_;
  std::filesystem::path directory_;                  // capture directory, empty for live views
  std::vector<calibration::CaptureView> files_;      // capture directory: file names per view
  std::vector<std::vector<std::uint8_t>> left_png_;  // live views: PNG bytes
  std::vector<std::vector<std::uint8_t>> right_png_;
  std::optional<Image8> first_left_;  // the first image, for the plate-mismatch probe (live)
  std::string source_;
  double detection_seconds_ = 0.0;
};

}  // namespace waymark::workflows
