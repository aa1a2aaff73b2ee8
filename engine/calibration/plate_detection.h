// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Detection of a circle-mark calibration plate (plate.h) in a raw (distorted) 8-bit image.
//
// 1. Dark regions (adaptive threshold) and their contour tree; the plate frame is a dark convex
//    quadrilateral whose hole holds at least `min_marks` dark blobs. The orientation triangle
//    cuts the hole's corner at P0, which fixes the plate's orientation.
// 2. A homography from the frame corners predicts the marks; blobs are identified by the nearest
//    predicted mark (then again with a homography from the identified marks).
// 3. Subpixel mark edges: along rays from each blob centre the grey profile crosses the mid level
//    between mark and plate (bilinear interpolation); a direct least-squares ellipse fit
//    (Fitzgibbon, numerically stable form of Halir & Flusser) in double precision gives the
//    ellipse centre.
// 4. Perspective bias: the image of a circle's centre is not the centre of the circle's image
//    ellipse (the known failure of OpenCV's circle-grid detector, OpenCV issue 7312). Given a
//    camera model and the plate pose, CorrectMarkCentres() predicts each mark's ellipse-centre
//    offset by projecting the mark's rim through the full lens model and removes it.
// Partial visibility: when no complete frame is found, every round dark blob becomes a candidate;
// the candidates are grown into a lattice from a seed (local prediction follows perspective),
// and each way of placing that lattice on the plate (8 symmetries, every offset that fits; the
// printed face's handedness removes 4) is scored by sampling where the plate must be dark
// (frame sides, orientation triangle) and light (the band between marks and frame, the three
// other inner corners). A clear winner identifies the marks; a tie is reported as ambiguous.
// Marks cut by the image border are rejected.
// Every detection reports what it rejected and why.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "engine/calibration/camera_calibration.h"
#include "engine/calibration/plate.h"
#include "engine/camera/frame_pair.h"

namespace waymark::calibration {

struct PlateDetectionOptions {
  int min_marks = 12;                     // fewer identified marks: plate not found
  double min_circularity = 0.55;          // 4 pi area / perimeter^2 of a mark blob (1 = circle)
  int min_mark_area_px = 12;              // smaller blobs are noise
  int rays = 64;                          // edge rays per mark
  double max_ellipse_rms_px = 0.35;       // edge points further from their ellipse: mark rejected
  double max_identification_error = 0.3;  // blob to predicted mark, fraction of the pitch

  std::vector<std::string> Validate() const;
};

struct DetectedMark {
  int id = 0;                                           // row * cols + col
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  // best estimate (corrected when done)
  Eigen::Vector2d ellipse_centre_px = Eigen::Vector2d::Zero();  // raw ellipse-fit centre
  double semi_major_px = 0.0;
  double semi_minor_px = 0.0;
  double angle_rad = 0.0;
  int edge_points = 0;
  double ellipse_rms_px = 0.0;
  bool perspective_corrected = false;
};

struct RejectedCandidate {
  Eigen::Vector2d position_px = Eigen::Vector2d::Zero();
  std::string reason;
};

struct PlateDetection {
  bool found = false;
  std::string message;  // plain English: what was found, or what is missing and what to do
  std::vector<DetectedMark> marks;                    // sorted by id
  std::array<Eigen::Vector2d, 4> frame_corners_px{};  // P0..P3, pixel accuracy (may lie
                                                      // outside the image when partial)
  bool partial = false;  // the frame was not wholly visible: marks identified as a grid, then
                         // placed on the plate by the visible frame sides and the triangle
  std::vector<RejectedCandidate> rejected;

  PlateObservation ToObservation() const;
};

PlateDetection DetectCirclePlate(const Image8& image, const CirclePlate& plate,
                                 const PlateDetectionOptions& options = {});

// Replaces each mark's centre by its ellipse centre minus the ellipse-centre offset predicted for
// `camera` at `camera_from_plate` (metres). Marks whose rim does not project are left unchanged.
void CorrectMarkCentres(PlateDetection& detection, const CirclePlate& plate,
                        const CameraModel& camera, const Pose& camera_from_plate);

// Centre of the least-squares ellipse through the points (exposed for tests); nullopt when the
// points do not determine an ellipse.
struct Ellipse {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double semi_major = 0.0;
  double semi_minor = 0.0;
  double angle_rad = 0.0;  // of the major axis, from +x
  double rms = 0.0;        // approximate geometric distance of the points from the ellipse
};
std::optional<Ellipse> FitEllipse(const std::vector<Eigen::Vector2d>& points);

}  // namespace waymark::calibration
