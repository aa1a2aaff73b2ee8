// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Automatic hand-eye calibration poses (issue 6): from a rough plate position (one detection at
// the start pose) generate N flange poses that look at the plate from varied directions — tilts
// of 15–35° from the plate normal, rotations about the optical axis (a full turn by default),
// distances inside the depth of field — each reachable by the UR10 (analytic IK within joint
// limits), on the start pose's shoulder/elbow/wrist branches (no wrist flip between
// neighbours), keeping the flange and the camera a margin above the table, ordered for short
// joint travel.
//
// Frames: base (RCS), plate (z up, out of its printed face), flange, camera (left). Metres.

#include <cstdint>
#include <string>
#include <vector>

#include "engine/geometry/pose.h"
#include "engine/robot/kinematics.h"

namespace waymark::workflows {

using robot::JointVector;
using robot::Ur10Kinematics;

struct HandEyePosePlanOptions {
  int pose_count = 20;         // poses to plan
  double min_tilt_deg = 15.0;  // angle between optical axis and plate normal, degrees
  double max_tilt_deg = 35.0;
  double max_roll_deg = 180.0;    // rotation about the optical axis, ± degrees. A full turn
                                  // (the farthest-point selection spreads the rolls evenly)
                                  // averages out orientation errors fixed in the wrist before
                                  // joint 6 — a reversal measurement: with the simulated UR10
                                  // the true X error drops from 0.99 mm / 0.27° (±45°) to
                                  // 0.36 mm / 0.10° (60 poses, median of 6 robots)
  double min_distance_m = 0.425;  // camera to plate centre, inside the depth of field (m)
  double max_distance_m = 0.475;
  double aim_offset_x_m = 0.057;  // aim the left camera this far left of the plate centre
                                  // (half the baseline) so both cameras see the plate
  double clearance_m = 0.08;      // flange and camera stay this high above the plate plane
  int candidates = 800;           // random candidates drawn before selection
  std::uint64_t seed = 1;         // candidates are deterministic for a seed

  std::vector<std::string> Validate() const;
};

struct PlannedPose {
  Pose base_from_flange;
  JointVector joints{};
  double tilt_deg = 0.0;     // optical axis vs plate normal
  double azimuth_deg = 0.0;  // direction of the tilt around the plate normal
  double roll_deg = 0.0;     // about the optical axis
  double distance_m = 0.0;   // camera centre to plate centre
};

struct HandEyePosePlan {
  bool ok = false;
  std::string message;             // plain words
  std::vector<PlannedPose> poses;  // in driving order
  double total_travel_rad = 0.0;   // sum over moves of the largest joint change
  int rejected_unreachable = 0;    // candidates without an IK solution on the start branches
  int rejected_clearance = 0;      // candidates too close to the table
};

HandEyePosePlan PlanHandEyePoses(const Ur10Kinematics& kinematics, const JointVector& start,
                                 const Pose& base_from_plate, const Pose& flange_from_camera,
                                 const HandEyePosePlanOptions& options = {});

}  // namespace waymark::workflows
