// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Stereo capture planning: where to hold a calibration plate in front of a still stereo pair so
// that BOTH cameras see it whole, for any lens and sensor. The placements follow the thesis's
// 5.2 (20 of 60 plate positions moved and rotated in a plane, the other 40 additionally tilted):
// a third of the views flat, the rest tilted, the plate centre spread over the image (corners,
// edges and middle first, then a Halton sequence, so any count covers the image evenly), the
// spin about the plate normal free.
//
// A placement is accepted only when the plate body (its outline, sampled densely enough to follow
// the lens distortion) projects through both true camera models at least `image_margin` inside
// each image, both cameras see the printed face at no more than `max_view_angle_deg`, and, when
// the scenario renders defocus, no point of the plate is blurred by more than `max_blur_px`. A
// placement that fails is replaced by a less ambitious one (the plate pulled towards the middle
// of the view both cameras share, then its spin turned by 90° or squared with the image, then
// moved to the middle of the distance range, then the tilt reduced), never rendered blind. A
// plate that does not fit even flat in the middle of the shared view is bad input
// (ThrowBadInput), with the sizes in the message.
//
// Distances: the plate centre stays inside the depth of field of both cameras (thesis Eq. 12,
// one pixel of blur: CameraOptions::DepthOfFieldNearM/FarM) and no farther than where the plate
// would fill less than `min_fill` of the image's shorter side. Without defocus only the fill
// bounds apply.
//
// Frames and units: the left camera frame (CCS of camera c1), metres, radians inside (degrees in
// the options, as named). The plate frame as in planar_pattern.h: printed face towards +z.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/geometry/pose.h"
#include "engine/pattern/planar_pattern.h"
#include "engine/sim/scenario.h"

namespace waymark::sim {

struct StereoCapturePlanOptions {
  int view_count = 12;               // placements to plan
  double flat_fraction = 1.0 / 3.0;  // share of flat views (thesis 5.2: 20 of 60), taken first
  double max_tilt_deg = 35.0;        // tilted views: plate normal vs the line of sight, at most
  double min_tilt_deg = 12.0;        // and at least (before a replacement reduces it), degrees
  double max_view_angle_deg = 50.0;  // either camera sees the printed face at most this obliquely
  double image_margin = 0.02;        // free border kept inside each image, fraction of its width
  double max_blur_px = 2.0;          // defocus blur allowed at any plate point, px (the plate
                                     // centre stays inside the one-pixel depth of field, Eq. 12;
                                     // the thesis's own tilted views were partly out of focus)
  double min_fill = 0.3;             // far limit: the plate's longer side spans at least this
                                     // share of the shorter image side
  double max_fill = 0.7;             // near limit without defocus: at most this share
  int outline_samples = 16;          // points per side of the plate outline checked
  std::uint64_t seed = 1;            // positions, tilts and spins are deterministic for a seed

  std::vector<std::string> Validate() const;
};

// Where one placement lands in both images, and whether it is usable.
struct PlacementVisibility {
  bool visible = false;         // whole plate inside both images (margin kept), face towards
                                // both cameras within the view angle, blur within the limit
  std::string problem;          // plain words when not visible ("right image: plate crosses the
                                // left border by 34 px")
  double left_margin_px = 0.0;  // smallest distance of the outline from a border (< 0: outside)
  double right_margin_px = 0.0;
  double max_blur_px = 0.0;         // largest defocus blur of an outline point (0 without defocus)
  double max_view_angle_deg = 0.0;  // larger of the two cameras' viewing angles of the face
};

struct PlannedPlacement {
  Pose left_from_plate;     // the plate in the left camera frame
  bool flat = true;         // a flat view (thesis 5.2's in-plane moves) or a tilted one
  double distance_m = 0.0;  // plate centre depth in the left camera
  double tilt_deg = 0.0;    // plate normal vs the line of sight to the rig's middle
  double spin_deg = 0.0;    // rotation about the plate normal
  Eigen::Vector2d target = Eigen::Vector2d::Zero();  // asked position across the left image,
                                                     // [-1, 1]^2 (0: shared view's middle)
  double reach = 1.0;  // share of the way to `target` the accepted placement went
  int replaced = 0;    // candidates rejected (not seen whole) before this one
  PlacementVisibility visibility;
};

struct StereoCapturePlan {
  std::vector<PlannedPlacement> placements;
  double near_m = 0.0;  // distance range used for the plate centre
  double far_m = 0.0;
  int replaced = 0;     // candidates rejected over all placements
  std::string summary;  // plain words: views, flat/tilted, distance range, replacements
};

// The plate's own outline and the rig: used by the planner, and by tests to check any placement.
// `plate` is the pattern as built (its extent is the plate body).
PlacementVisibility CheckStereoPlacement(const Scenario& scenario,
                                         const pattern::PlanarPattern& plate,
                                         const Pose& left_from_plate,
                                         const StereoCapturePlanOptions& options = {});

// The middle of the view both cameras share at depth z (left camera frame): halfway between the
// two optical axes where they cross that depth (for the thesis rig's toed-in right camera almost
// on the left camera's axis; for a parallel rig half a baseline beside it).
Eigen::Vector3d SharedViewMiddle(const Scenario& scenario, double depth_m);

// Plans options.view_count placements of `plate` for the scenario's rig (true camera models,
// right_from_left, defocus setting). Throws BadInput for invalid options (every problem) and
// when the plate cannot be seen whole by both cameras anywhere in the distance range.
StereoCapturePlan PlanStereoCapture(const Scenario& scenario, const pattern::PlanarPattern& plate,
                                    const StereoCapturePlanOptions& options = {});

}  // namespace waymark::sim
