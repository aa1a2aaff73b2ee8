// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Capture directories (docs/capture.md) and the calibrations that run on them. A capture
// directory holds the stereo image pairs of one calibration session and a manifest,
// `capture.json`, listing the views (left/right PNG file names) and, for a hand-eye capture, the
// robot's reported base_from_flange per view (mm and UR rotation vector in radians, as the
// controller reports it). The same pipeline serves `waymark-cli calibrate ...` and the wizard:
// load and detect view by view (images are not kept), check that every image has the same size,
// calibrate, and for the circle-mark plate correct the mark centres for perspective (plate
// poses from the first solve) and solve again.
//
// Frames and units: as camera_calibration.h and hand_eye.h (metres, radians inside).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/calibration/board_detection.h"
#include "engine/calibration/camera_calibration.h"
#include "engine/calibration/hand_eye.h"
#include "engine/calibration/plate_description.h"
#include "engine/camera/frame_pair.h"
#include "engine/camera/image_io.h"  // LoadGreyImage, SaveGreyImage of the capture images
#include "engine/camera/stereo_rig.h"
#include "engine/core/progress.h"
#include "engine/geometry/pose.h"

namespace waymark::calibration {

inline constexpr int kCaptureFormatVersion = 1;
inline constexpr const char* kCaptureManifestName = "capture.json";

enum class CaptureKind {
  kStereo,   // plate views for mono/stereo calibration
  kHandEye,  // plate views with the robot's reported pose
  kMap,      // marker map views (workflows/map_build_session.h): K pairs per camera pose
};
std::string ToString(CaptureKind kind);  // "stereo", "handeye", "map"

// One stereo pair of a map view.
struct CapturePair {
  std::string left;
  std::string right;
};

struct CaptureView {
  std::string left;                      // file name of the left image, relative to the directory
  std::string right;                     // and of the right image (map: of the first pair)
  std::optional<Pose> base_from_flange;  // hand-eye captures: the robot's reported pose (map:
                                         // optional)
  std::vector<CapturePair> pairs = {};   // map captures: the view's K pairs (pairs[0] is
                                         // left/right above); empty for the other kinds
};

struct CaptureManifest {
  CaptureKind kind = CaptureKind::kStereo;
  std::vector<CaptureView> views;
  std::string source;  // free text: "simulator", camera serials, ...
};

// Reads DIR/capture.json. Throws std::invalid_argument naming the file and field
// ("DIR/capture.json: views[3].right: missing") for a missing directory or manifest, malformed
// content, no views, missing poses in a hand-eye capture, a map view without pairs;
// EnvironmentError when unreadable.
CaptureManifest LoadCaptureManifest(const std::filesystem::path& directory);
void SaveCaptureManifest(const std::filesystem::path& directory, const CaptureManifest& manifest);

enum class CaptureCameras { kBoth, kLeft, kRight };

// The fast pass before any detection: every image of `cameras` (map captures: of every pair)
// exists and has the size of the first one. Returns that size; throws BadInput naming the file, its
// size and the expected size.
ImageFileSize CheckCaptureImageSizes(const std::filesystem::path& directory,
                                     const CaptureManifest& manifest, CaptureCameras cameras);

struct CaptureDetectionOptions {
  BoardDetectionOptions board;   // chessboard / ChArUco
  PlateDetectionOptions circle;  // circle-mark plate
};

struct CaptureDetections {
  int width = 0;  // common image size
  int height = 0;
  std::vector<BoardDetection> left;  // per view (empty detections for cameras not loaded)
  std::vector<BoardDetection> right;
  std::vector<PlateDetection> left_circle;  // circle plate only: the full detections
  std::vector<PlateDetection> right_circle;
};

// The plate in one image, as DetectCapture finds it. `circle` (circle-mark plate only, else
// ignored) receives the full detection. `boards` (chessboard and ChArUco plates), when given,
// is the camera's detector that has seen the earlier views, so a same-parity chessboard keeps
// the orientation of the previous view (board_detection.h PlateDetector); keep one per camera.
BoardDetection DetectCaptureImage(const Image8& image, const PlateDescription& plate,
                                  const CaptureDetectionOptions& options = {},
                                  PlateDetection* circle = nullptr,
                                  PlateDetector* boards = nullptr);

// Checks every image's size first (CheckCaptureImageSizes), then loads and detects every view.
// Throws BadInput naming the file when an image is missing, unreadable or of a different size
// than the first one.
CaptureDetections DetectCapture(const std::filesystem::path& directory,
                                const CaptureManifest& manifest, const PlateDescription& plate,
                                CaptureCameras cameras, const CaptureDetectionOptions& options = {},
                                const CancellationToken& cancel = {},
                                ProgressSink& progress = NullProgress::Instance());

struct CaptureCalibrationOptions {
  CalibrationOptions calibration;
  bool correct_perspective = true;  // circle plate: second solve with corrected mark centres
};

// The observations of one camera, one per view (empty where the plate was not found).
std::vector<PlateObservation> Observations(const std::vector<BoardDetection>& detections);

MonoCalibrationResult CalibrateMonoCapture(const CaptureDetections& detections,
                                           const PlateDescription& plate, bool left_camera,
                                           const CaptureCalibrationOptions& options = {},
                                           const CancellationToken& cancel = {},
                                           ProgressSink& progress = NullProgress::Instance());

StereoCalibrationResult CalibrateStereoCapture(const CaptureDetections& detections,
                                               const PlateDescription& plate,
                                               const CaptureCalibrationOptions& options = {},
                                               const CancellationToken& cancel = {},
                                               ProgressSink& progress = NullProgress::Instance());

// Hand-eye on a hand-eye capture with a finished stereo calibration. Views where either camera
// did not find the plate enter as empty observations (CalibrateHandEye reports them unusable).
HandEyeResult CalibrateHandEyeCapture(const CaptureDetections& detections,
                                      const CaptureManifest& manifest,
                                      const PlateDescription& plate, const StereoRig& rig,
                                      bool correct_perspective = true,
                                      const HandEyeOptions& options = {},
                                      const CancellationToken& cancel = {},
                                      ProgressSink& progress = NullProgress::Instance());

}  // namespace waymark::calibration
