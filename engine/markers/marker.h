// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The common vocabulary of the 3D markers (thesis 4.4): marker types, the layout of a marker's
// feature points in its own frame, what a detector finds in one raw image, and the interface
// every detector implements. The vector patterns themselves live in engine/pattern (one geometry
// for the renderer, the detectors and the sheet printer); detectors are in this module.
//
// Frames and units: marker frame MCS_i: origin at the marker centre, x to the right and y up on
// the printed sheet as seen from the front, z out of the sheet towards the viewer, metres.
// Pixels are raw (distorted) image coordinates, pixel centres at integers (camera_model.h).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/camera/camera_model.h"
#include "engine/camera/frame_pair.h"

namespace waymark::markers {

enum class MarkerType {
  kArtmMono,       // 3D ARToolKit marker, monocular pose from the four corners (4.4.1)
  kArtmBinocular,  // same marker, four triangulated corners (4.4.2)
  kQrcm,           // 3D QR-code marker: five QR codes (4.4.3)
  kFpm,            // 3D Fiducial Propeller marker: five circular sub-markers (4.4.4)
  kAprilTag,       // AprilTag 3 (libapriltag), comparison baseline
  kAruco,          // OpenCV ArUco, comparison baseline
};

// Command-line and file names: "artm-m", "artm-b", "qrcm", "fpm", "apriltag", "aruco".
std::string_view MarkerTypeName(MarkerType type);
std::optional<MarkerType> ParseMarkerType(std::string_view name);
const std::vector<MarkerType>& AllMarkerTypes();

// One feature point of a marker layout (a corner, a sub-marker centre), in the marker frame.
struct LayoutPoint {
  std::string name;                                      // "corner_0", "ref", "x_axis", "sub_1" ...
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // on the plane z = 0, metres
};

// The nominal geometry a detector expects (and the sheet printer prints) for one marker.
struct MarkerLayout {
  MarkerType type = MarkerType::kFpm;
  int id = 0;
  double size_m = 0.0;              // outer side of the black square, metres
  std::vector<LayoutPoint> points;  // the points whose image positions the detector reports
};

// The layout of a square marker whose four outer corners are its feature points: "corner_0".."3"
// at (-s/2, -s/2), (+s/2, -s/2), (+s/2, +s/2), (-s/2, +s/2) (ARTM, AprilTag, ArUco).
MarkerLayout SquareCornerLayout(MarkerType type, int id, double size_m);

// One marker found in one image.
struct Detection2d {
  MarkerType type = MarkerType::kFpm;
  int id = 0;
  // Raw pixel positions of the layout points, in layout order; nullopt where a point was not
  // located (a partly hidden marker still reports the points it has).
  std::vector<std::optional<Eigen::Vector2d>> points_px;
  std::vector<Eigen::Vector2d> outline_px;  // outer border (for the GUI overlay), raw pixels
  double confidence = 0.0;                  // 0..1: code probability / template score
};

// A candidate a detector looked at and did not accept, with the reason in plain words.
struct RejectedCandidate {
  Eigen::Vector2d position_px = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> outline_px;
  std::string reason;  // "area 310 px² below 400", "code 17 not in the table", "id unreadable"
};

struct ImageDetections {
  std::vector<Detection2d> markers;  // sorted by id; an id appears at most once
  std::vector<RejectedCandidate> rejected;
};

// A detector of one marker type. Detect() works on the raw (distorted) image; the camera model
// is there for detectors that need undistorted geometry (line fits, ellipse sampling), and
// must not be used to resample the image.
class MarkerDetector {
 public:
  virtual ~MarkerDetector() = default;
  virtual MarkerType type() const = 0;
  // Nominal layout of marker `id` (the one Detection2d::points_px refers to).
  virtual MarkerLayout Layout(int id) const = 0;
  virtual ImageDetections Detect(const Image8& image, const CameraModel& camera) const = 0;
};

}  // namespace waymark::markers
