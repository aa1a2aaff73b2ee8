// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/detection: verification of a search candidate before it is refined and accepted (no
// object in view: no result). The SBM score (mean |cos| of model normals and image gradients)
// of dense texture is about 2/π ≈ 0.64 for any pose, so a cluttered scene can reach the
// search's min_score without any part in it. A candidate is accepted only when
//   1. contour support: at full resolution, enough of the model's visible contour samples
//      (silhouette and feature edges, hidden lines removed) have a subpixel image edge within
//      support_distance_px along their normal whose gradient agrees with the normal within
//      support_angle_deg, in the left image;
//   2. stereo consistency: the right image's search, restricted to where the rig maps the left
//      candidate, finds the part there; the object origin triangulated from both matches
//      reprojects within max_left_right_px, both orientations agree within max_left_right_deg,
//      and the left match's distance (from its size) agrees with the triangulated one within
//      max_depth_ratio;
//   3. the stereo pose (triangulated reference point, mean orientation of both matches) has
//      the contour support min_right_support in the right image (lower: the unrefined
//      orientations differ by up to ~11°).
// Thresholds from held-out scenes (seeds the experiment does not use; 640 x 512, search
// threshold lowered to 0.5 for false candidates): true part, 8 placements: left support
// 0.77–0.91, right (left orientation) 0.46–0.96, reprojection ≤ 0.4 px, orientation ≤ 10.9°,
// depth ≤ 1.8 %; false candidates on clutter, 9: left support 0.38–0.51, right 0.04–0.19,
// orientation 11.8–35°, depth 1.7–44 %.
// Failed rules are reported as DetectionFlags (rule ids stable: "low_contour_support",
// "no_right_match", "left_right_mismatch", "depth_mismatch", "low_right_support").

#include <string>
#include <vector>

#include "engine/camera/camera_model.h"
#include "engine/detection/contours.h"
#include "engine/detection/edge_image.h"
#include "engine/geometry/pose.h"

namespace waymark::detection {

struct VerifyOptions {
  bool enabled = true;                   // false: the best search match is taken as found
  int candidates = 3;                    // search matches tried in turn (best first)
  double support_distance_px = 2.0;      // an image edge this close along the normal supports
  double support_angle_deg = 15.0;       // gradient vs contour normal (polarity-free)
  double sample_step_px = 2.0;           // contour sample spacing (full resolution)
  double min_support = 0.6;              // fraction of samples supported, left image
  double min_right_support = 0.35;       // the same for the stereo pose in the right image
  double right_position_range_m = 0.03;  // right search window about the left candidate
  double right_angle_range_deg = 10.0;   // and its rotation window
  // The right search's threshold (at most the search's min_score): it only confirms the left
  // candidate, and the rules after it judge the match.
  double right_min_score = 0.6;
  double max_left_right_px = 2.0;    // reprojection RMS of the triangulated origin
  double max_left_right_deg = 15.0;  // unrefined left vs right orientation (tilt is weak)
  double max_depth_ratio = 0.05;     // |left match distance / triangulated - 1|

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// The fraction of visible contour samples of the model at `camera_from_object` with a
// supporting image edge (see VerifyOptions); 0 when no sample is visible.
struct ContourSupport {
  int samples = 0;
  int supported = 0;
  double fraction() const { return samples > 0 ? static_cast<double>(supported) / samples : 0.0; }
};
ContourSupport MeasureContourSupport(const ContourProjector& projector, const CameraModel& camera,
                                     const EdgeImage& edges, const Pose& camera_from_object,
                                     const VerifyOptions& options = {});

}  // namespace waymark::detection
