// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The LINE-2D baseline of the object-accuracy experiment and the detection bench: OpenCV's
// cv::linemod (rgbd module) with its colour-gradient modality only (LINE-2D, Hinterstoisser et
// al.), templates from renders of the CAD model over the shape model's pose range.
//
// Templates. One view per (latitude, longitude, distance) sample of the pose range is rendered
// by the simulator's renderer (the CAD mesh alone, lit from above, black background; the mask is
// where the mesh was hit) with a small pinhole camera of the calibrated focal lengths whose
// principal point is the crop centre and whose optical axis passes through the part's origin.
// Rotating that image about the principal point is exactly a rotation of the camera about its
// optical axis (pinhole, no distortion), so the in-plane rotations are image rotations of the
// rendered views.
// Pose from a match: the template's pose, its origin moved onto the ray of the matched origin
// pixel (undistorted with the calibrated camera) at the template's distance, the rotation turned
// with the ray (the same perspective correction the SBM search applies).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/cad/mesh.h"
#include "engine/camera/camera_model.h"
#include "engine/camera/frame_pair.h"
#include "engine/detection/shape_model.h"
#include "engine/geometry/pose.h"
#include "engine/sim/scenario.h"

namespace waymark::experiments {

struct Line2dOptions {
  double latitude_step_deg = 12.0;  // view sampling of the pose range
  double longitude_step_deg = 20.0;
  int distances = 2;             // distance samples over [min, max]
  double roll_step_deg = 15.0;   // in-plane rotations
  double min_similarity = 80.0;  // linemod match threshold (percent)
  int num_features = 63;         // features per template (linemod's default)
};

struct Line2dMatch {
  Pose camera_from_object;
  double similarity = 0.0;  // percent
  double seconds = 0.0;     // match + pose
};

class Line2dDetector {
 public:
  // Renders and trains the templates for `camera` (the calibrated left camera).
  Line2dDetector(const cad::Mesh& cad_mesh, const CameraModel& camera,
                 const detection::PoseRange& range, const sim::Scenario& scenario,
                 const Line2dOptions& options = {});
  ~Line2dDetector();
  Line2dDetector(const Line2dDetector&) = delete;
  Line2dDetector& operator=(const Line2dDetector&) = delete;

  // Best match in the raw image, nullopt below min_similarity.
  std::optional<Line2dMatch> Detect(const Image8& image) const;

  int templates() const;
  double training_seconds() const { return training_seconds_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double training_seconds_ = 0.0;
};

}  // namespace waymark::experiments
