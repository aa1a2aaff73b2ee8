// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/detection: the search of shape-based 3D matching (thesis 4.3.1, HALCON's
// find_shape_model_3d rebuilt): a gradient-direction similarity that ignores contrast polarity
// and tolerates occlusion (mean |cos| between model normals and image gradient directions),
// coarse to fine through the image pyramid and the view hierarchy over position and in-plane
// rotation, with a perspective correction of views found away from the image centre; then the
// Levenberg–Marquardt refinement of the six pose parameters (pose_refinement.h). An optional prior
// (a predicted pose with a range, as the map and the servo loop give) restricts the search.
//
// No object in view: no result. Every result carries its evidence.

#include <optional>
#include <string>
#include <vector>

#include "engine/camera/camera_model.h"
#include "engine/camera/frame_pair.h"
#include "engine/detection/contours.h"
#include "engine/detection/edge_image.h"
#include "engine/detection/pose_refinement.h"
#include "engine/detection/shape_model.h"
#include "engine/geometry/pose.h"

namespace waymark::detection {

struct PosePrior {
  Pose camera_from_object;         // predicted pose
  double position_range_m = 0.01;  // the true pose is within this distance
  double angle_range_deg = 5.0;    // and this rotation angle
};

struct SearchOptions {
  double min_score = 0.7;    // similarity a match must reach at level 0
  double greediness = 0.8;   // 0: exhaustive, 1: stop a candidate as soon as it cannot make it
  int max_matches = 1;       // best matches returned (non-overlapping)
  double max_overlap = 0.5;  // two matches overlapping more are one
  std::optional<PosePrior> prior;
  bool refine = true;  // run RefinePose on each match
  RefineOptions refinement;

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

struct ObjectMatch {
  Pose camera_from_object;  // refined when options.refine, else from the matched view
  double score = 0.0;       // similarity at level 0, [0, 1]
  int view = -1;            // matched view of the model
  Eigen::Vector2d position_px = Eigen::Vector2d::Zero();  // reference point in the raw image
  double roll_deg = 0.0;                                  // in-plane rotation of the match
  RefinedPose refined;  // evidence of the refinement (residual, support, covariance)
  double search_seconds = 0.0;
};

// Finds the model in one raw image taken with `camera` (the calibrated camera: the model camera
// may differ slightly). Sorted by score, best first; empty when nothing reaches min_score.
std::vector<ObjectMatch> FindShapeModel(const ShapeModel& model, const ContourProjector& projector,
                                        const Image8& image, const CameraModel& camera,
                                        const SearchOptions& options = {});

}  // namespace waymark::detection
