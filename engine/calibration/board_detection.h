// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Detection of chessboard and ChArUco calibration boards (plate_description.h) in a raw 8-bit
// image, returning the same PlateObservation the calibration takes, plus what was rejected and
// why. DetectPlate() dispatches on the plate kind so callers can take any plate file.
//
// Chessboard: OpenCV's findChessboardCornersSB (Duda & Frese's localised Radon transform, with
// its accuracy mode), then cornerSubPix refinement (window a quarter of the local square). OpenCV
// orders the inner corners row by row but may start from any corner: the order is fixed here by the
// handedness of the printed face (its +z faces the camera, so board x and y appear mirrored in the
// image, y down) and by the dark square at the board's (-x, -y) corner (boards.h). ChArUco:
// OpenCV 4.6 aruco (contrib): detectMarkers, then interpolateCornersCharuco (local homographies and
// cornerSubPix), then cornerSubPix again (4.6 returns the corners shifted by +0.5 px, OpenCV issue
// 25539). Partial views are fine: each corner carries its own id. Units: pixels (raw, distorted,
// pixel centres at integers), ids index PlateDescription::Points().

#include <string>
#include <vector>

#include "engine/calibration/camera_calibration.h"
#include "engine/calibration/plate_description.h"
#include "engine/calibration/plate_detection.h"
#include "engine/camera/frame_pair.h"

namespace waymark::calibration {

struct BoardDetectionOptions {
  int min_corners = 6;            // fewer identified corners: board not found
  bool corner_subpix = true;      // chessboard: refine the SB corners with cornerSubPix as well
                                  // (halves the SB error on tilted boards in the simulator)
  int subpix_half_window_px = 4;  // largest cornerSubPix half window, px (smaller where squares
                                  // are small)
  int min_charuco_markers = 2;    // ChArUco: a corner needs this many neighbouring markers

  // Every problem at once, each naming the field, its value and the rule.
  std::vector<std::string> Validate() const;
};

struct BoardDetection {
  bool found = false;
  std::string message;           // plain English: what was found, or what to do
  PlateObservation observation;  // identified points, sorted by id
  std::vector<RejectedCandidate> rejected;
  int markers = 0;  // ChArUco: ArUco markers of this board identified
};

BoardDetection DetectChessboard(const Image8& image, const ChessboardPlate& plate,
                                const BoardDetectionOptions& options = {});
BoardDetection DetectCharuco(const Image8& image, const CharucoPlate& plate,
                             const BoardDetectionOptions& options = {});

// Any plate kind. For the circle plate, the observation holds the raw ellipse centres
// (CorrectMarkCentres() needs a camera and pose; the calibration pipeline applies it).
BoardDetection DetectPlate(const Image8& image, const PlateDescription& plate,
                           const BoardDetectionOptions& board_options = {},
                           const PlateDetectionOptions& circle_options = {});

}  // namespace waymark::calibration
