// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Detection of chessboard and ChArUco calibration boards (plate_description.h) in a raw 8-bit
// image, returning the same PlateObservation the calibration takes, plus what was rejected and
// why. DetectPlate() dispatches on the plate kind so callers can take any plate file.
//
// Chessboard: OpenCV's classic findChessboardCorners first (quads of a thresholded image; fast
// check; on a copy downscaled by an integer factor for large images), and only where it fails
// but checkChessboard sees a chessboard, findChessboardCornersSB (Duda & Frese's localised Radon
// transform, with its accuracy mode, ~100x slower on VGA); either way the corners are then refined
// by cornerSubPix at full resolution (window a quarter of the local square), which sets the
// accuracy whatever the first detector (tests/bench/board_detection_bench.cc measures both against
// the ground truth). OpenCV orders the inner corners row by row but may start from any corner: the
// order is fixed here by the handedness of the printed face (its +z faces the camera, so board x
// and y appear mirrored in the image, y down) and by the dark square at the board's (-x, -y) corner
// (boards.h). A board whose square counts have the same parity looks the same turned by 180°
// (ChessboardPlate::SymmetryDeg): among the orientations the squares allow, the one whose x axis
// points closest to a reference image direction is taken: the plate file's stated direction, or
// (first_view) the previous view's x axis, given by the caller (PlateDetector keeps it from view to
// view), or the image's right for the first view. A view whose x axis lies too near halfway between
// two orientations is left out with a message rather than guessed. ChArUco (ArUco or AprilTag
// dictionaries): OpenCV 4.6 aruco (contrib): detectMarkers, then interpolateCornersCharuco (local
// homographies and cornerSubPix), then cornerSubPix again (4.6 returns the corners shifted by +0.5
// px, OpenCV issue 25539). Partial views are fine: each corner carries its own id. Units: pixels
// (raw, distorted, pixel centres at integers), ids index PlateDescription::Points().

#include <optional>
#include <string>
#include <vector>

#include "engine/calibration/camera_calibration.h"
#include "engine/calibration/plate_description.h"
#include "engine/calibration/plate_detection.h"
#include "engine/camera/frame_pair.h"

namespace waymark::calibration {

struct BoardDetectionOptions {
  int min_corners = 6;             // fewer identified corners: board not found
  bool classic_first = true;       // chessboard: try OpenCV's classic findChessboardCorners before
                                   // findChessboardCornersSB (same accuracy after cornerSubPix)
  int classic_max_side_px = 1280;  // chessboard: the classic detector runs on a copy downscaled
                                   // by an integer factor so that its longer side is at most this
  bool sb_needs_check = true;      // chessboard: where the classic detector fails, run the SB one
                                   // only when OpenCV's quick checkChessboard sees a chessboard at
                                   // all (a view without the board then costs ~10 ms, not ~1 s)
  bool corner_subpix = true;       // chessboard: refine the detector's corners with cornerSubPix
                                   // (halves the SB error on tilted boards in the simulator)
  int subpix_half_window_px = 4;   // largest cornerSubPix half window, px (smaller where squares
                                   // are small)
  double orientation_margin_deg = 15.0;  // same-parity chessboard: a view whose x axis is within
                                         // this of halfway between two orientations is left out
  int min_charuco_markers = 2;           // ChArUco: a corner needs this many neighbouring markers

  // Every problem at once, each naming the field, its value and the rule.
  std::vector<std::string> Validate() const;
};

struct BoardDetection {
  bool found = false;
  std::string message;           // plain English: what was found, or what to do
  PlateObservation observation;  // identified points, sorted by id
  std::vector<RejectedCandidate> rejected;
  int markers = 0;  // ChArUco: ArUco markers of this board identified
  // Chessboard: what oriented the board in this view, plain words ("the printed dark corner
  // square", "the previous view", "the plate file (x axis to the right)", "the first view (x axis
  // taken towards the image's right)"), and the image direction (unit) of the board's +x axis.
  std::string orientation;
  Eigen::Vector2d x_direction = Eigen::Vector2d::Zero();
  bool classic = false;  // chessboard: found by the classic detector (false: by the SB one)
};

// `previous_x_direction`: for a same-parity chessboard oriented by the views (first_view), the
// x_direction of the previous detection of the same capture (none for the first view); ignored
// otherwise. PlateDetector passes it for you.
BoardDetection DetectChessboard(const Image8& image, const ChessboardPlate& plate,
                                const BoardDetectionOptions& options = {},
                                const std::optional<Eigen::Vector2d>& previous_x_direction = {});
BoardDetection DetectCharuco(const Image8& image, const CharucoPlate& plate,
                             const BoardDetectionOptions& options = {});

// Any plate kind. For the circle plate, the observation holds the raw ellipse centres
// (CorrectMarkCentres() needs a camera and pose; the calibration pipeline applies it).
BoardDetection DetectPlate(const Image8& image, const PlateDescription& plate,
                           const BoardDetectionOptions& board_options = {},
                           const PlateDetectionOptions& circle_options = {},
                           const std::optional<Eigen::Vector2d>& previous_x_direction = {});

// Detects one plate in the images of one capture, in capture order (for a stereo capture: the
// left then the right image of each view), so that a chessboard that looks the same turned by
// 180° keeps one orientation over all of them (the previous detection's x axis is the next one's
// reference). For every other plate it is DetectPlate.
class PlateDetector {
 public:
  explicit PlateDetector(PlateDescription plate, BoardDetectionOptions board_options = {},
                         PlateDetectionOptions circle_options = {});
  BoardDetection Detect(const Image8& image);
  // What orients the plate, in plain words for the person (empty for the circle and ChArUco
  // plates, whose marks are all distinct).
  std::string OrientationText() const;

 private:
  PlateDescription plate_;
  BoardDetectionOptions board_options_;
  PlateDetectionOptions circle_options_;
  std::optional<Eigen::Vector2d> previous_x_direction_;
};

}  // namespace waymark::calibration
