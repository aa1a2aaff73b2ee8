// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/servoing: the extended visual servoing of thesis 4.5.2–4.5.3 (issue 15).
//  * Position-based control (4.5.2): the initial move through the kinematic chain (Eq. 88, 90),
//    then the pose evaluation without it (Eq. 91) and flange corrections (Eq. 92) until the
//    remaining offset is below the pose offset threshold (POT, Table 37: 0.15 mm / 0.17°).
//  * Support points (4.5.3): N offsets evenly between two values along the tool z axis; at each,
//    PBVS on position only, recording base_from_object (Eq. 88) with its marker count and
//    uncertainty; the orientation corrected once at the end (Figure 67 d–e).
//  * Extrapolation (extrapolation.h) of base_from_object to offset 0 and the final move.
// Every command goes through the Robot interface the caller hands in: a robot::SafeRobot
// (workspace box, maximum step), and this loop adds its own checks — a bounded number of
// iterations, a minimum number of consistent markers, and a wild-detection guard (a sighting
// that jumps from the prediction by more than max_jump is never commanded: the object is static,
// so its pose in the base frame only drifts by the robot's error along the path; the prediction
// is the last accepted sighting, the previous support point's pose, or — before an initial move
// without one — a second sighting from the same standstill). A failed check stops the robot and
// ends with a status, never a guess. An EnvironmentError from the robot (link lost) is rethrown
// after a best-effort Stop(); one from the observer ends with kCameraLost.
// The robot's own error: with an identified model (ServoSetup::kinematics), the flange pose in
// Eq. 88 is that model's forward kinematics of the reported joints, and every target is sent
// through CommandFor (the nominal pose of the joints that put the true flange there).
//
// Frames: base (RCS), flange (FCS), tool (TCS), camera = left camera (CCS), object (OCS).
// base_from_object = base_from_flange * flange_from_camera * camera_from_object (Eq. 88).
// Offsets are along the tool z axis: the tool at offset h sits at object_from_tool = Tz(-h) of
// the grasp pose (the tool's z axis points into the object). Metres and radians inside.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/progress.h"
#include "engine/geometry/pose.h"
#include "engine/mapping/map.h"
#include "engine/robot/kinematics.h"
#include "engine/robot/robot.h"
#include "engine/servoing/extrapolation.h"

namespace waymark::servoing {

using Matrix6d = mapping::Matrix6d;

// One look at the object: what the observer (grab + marker detection + map) found now.
struct ObjectSighting {
  bool located = false;
  std::string why;                         // plain words when not located
  Pose camera_from_object;                 // OCS -> CCS
  Matrix6d covariance = Matrix6d::Zero();  // right perturbation (OCS), as engine/mapping
  int markers_used = 0;
  std::vector<mapping::MarkerKey> dropped;  // markers that disagreed with the map
  double seconds = 0.0;                     // grab + detection + map, wall time
};

// Where sightings come from: the live cameras through a map (map_observer.h), or projected
// marker points in experiments. Throws EnvironmentError (kCamera) when the camera is lost.
class ObjectObserver {
 public:
  virtual ~ObjectObserver() = default;
  virtual ObjectSighting Observe() = 0;
};

// The calibrated chain the loop commands through.
struct ServoSetup {
  Pose flange_from_camera;           // hand-eye X
  Pose flange_from_tool;             // the gripper's TCP
  Pose object_from_grasp;            // tool pose at offset 0 relative to the object (OCS)
  robot::Ur10Kinematics kinematics;  // the identified model (nominal when none): commands are
                                     // computed for the true flange, then sent as the
                                     // controller's nominal pose of the same joints
  std::function<void(double)> wait;  // lets time pass (settling): a sleep or the sim's clock
};

struct PbvsOptions {
  double pot_mm = 0.15;           // pose offset threshold, translation (Table 37)
  double pot_deg = 0.17;          // pose offset threshold, rotation (Table 37)
  int max_iterations = 10;        // corrections after the initial move
  double settle_s = 0.5;          // wait after each move before looking (thesis 5.9)
  int min_markers = 2;            // fewer consistent markers: stop
  double max_jump_mm = 3.0;       // a sighting further from the prediction: wild, not commanded
  double max_jump_deg = 1.0;      // same, rotation
  bool position_only = false;     // correct position only (support points, Figure 67 d)
  double max_segment_mm = 100.0;  // long moves (initial, final) are split into straight
  double max_segment_deg = 15.0;  // segments no larger than this (SafeRobot's max step)

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

enum class ServoStatus {
  kReached,        // remaining offset below the POT
  kMaxIterations,  // not below the POT after max_iterations corrections (robot stopped)
  kNotLocated,     // too few consistent markers (robot stopped)
  kWildDetection,  // a sighting jumped: not commanded (robot stopped)
  kRobotRefused,   // the robot (SafeRobot) refused a command (robot stopped)
  kCancelled,      // robot stopped
  kCameraLost,     // the observer threw EnvironmentError (robot stopped)
};
std::string ToString(ServoStatus status);

// One control cycle: what was seen and what was commanded.
struct ServoIteration {
  int index = 0;  // 0 = the initial move
  ObjectSighting sighting;
  Pose base_from_object;  // Eq. 88 with the flange pose of ServoSetup::kinematics
  Pose remaining;         // Eq. 91: t2_from_object
  double remaining_mm = 0.0, remaining_deg = 0.0;
  std::optional<Pose> commanded;  // base_from_flange sent (nullopt: none)
  robot::MoveStatus move = robot::MoveStatus::kDone;
  double motion_s = 0.0;  // robot motion time
};

struct ServoResult {
  ServoStatus status = ServoStatus::kNotLocated;
  std::string message;  // plain words
  std::vector<ServoIteration> iterations;
  Pose base_from_object;  // last evaluated (Eq. 88)
  bool reached() const { return status == ServoStatus::kReached; }
};

// PBVS to the tool offset `offset_m` above the grasp (Eq. 90 initial move when `initial_move`,
// then Eq. 91–92 until below the POT).
ServoResult ServoToOffset(robot::Robot& robot, ObjectObserver& observer, const ServoSetup& setup,
                          double offset_m, bool initial_move, const PbvsOptions& options,
                          const CancellationToken& cancel = {},
                          ProgressSink& progress = NullProgress::Instance());
// The same with a prediction of base_from_object for the wild-detection guard of the first
// sighting (the approach passes the previous support point's pose).
ServoResult ServoToOffset(robot::Robot& robot, ObjectObserver& observer, const ServoSetup& setup,
                          double offset_m, bool initial_move, const PbvsOptions& options,
                          const std::optional<Pose>& expected_base_from_object,
                          const CancellationToken& cancel = {},
                          ProgressSink& progress = NullProgress::Instance());

struct ApproachOptions {
  int support_points = 15;         // N (thesis 5.8: 7, 15, 30)
  double start_offset_mm = 350.0;  // first support point along the tool z axis
  double end_offset_mm = 200.0;    // last support point
  PbvsOptions pbvs;                // per support point (position_only is forced on)
  ExtrapolationOptions extrapolation;
  bool final_move = true;        // move to offset 0 (else stop at the extrapolated offset pose)
  double final_offset_mm = 0.0;  // where the final move ends (0: the grasp pose)

  std::vector<std::string> Validate() const;
};

enum class ApproachStatus {
  kDone,         // final move made (or the extrapolated pose computed, final_move = false)
  kServoFailed,  // a support point's PBVS failed (its status in `servo_status`)
  kExtrapolationFailed,
  kRobotRefused,
  kCancelled,
};
std::string ToString(ApproachStatus status);

// One support point's record (what the job log keeps).
struct SupportPoint {
  int index = 0;
  double offset_m = 0.0;
  ServoResult servo;      // the PBVS at this support point
  Pose base_from_object;  // Eq. 88 at the end of the PBVS (the extrapolation sample)
  Matrix6d covariance = Matrix6d::Zero();
  int markers_used = 0;
  Pose base_from_flange;     // reported pose at the end of the PBVS
  double detection_s = 0.0;  // compute time of its sightings
  double motion_s = 0.0;     // robot motion time
};

struct ApproachResult {
  ApproachStatus status = ApproachStatus::kServoFailed;
  std::optional<ServoStatus> servo_status;  // kServoFailed: why
  std::string message;
  std::vector<SupportPoint> support_points;
  ExtrapolationResult extrapolation;  // base_from_object at offset 0
  std::optional<Pose> final_command;  // base_from_flange of the final move
  double motion_s = 0.0, compute_s = 0.0;
};

// The whole approach (support points, extrapolation, final move). `correction` is the learned
// per-workstation correction (extrapolation.h), nullptr for none.
ApproachResult Approach(robot::Robot& robot, ObjectObserver& observer, const ServoSetup& setup,
                        const ApproachOptions& options,
                        const LearnedCorrection* correction = nullptr,
                        const CancellationToken& cancel = {},
                        ProgressSink& progress = NullProgress::Instance());

// The flange command that puts the TRUE flange (per `setup.kinematics`) at `base_from_flange`,
// expressed as the controller's nominal pose of the joints that reach it (identity of the two
// models: the target itself). Throws std::runtime_error when it is unreachable.
Pose CommandFor(const robot::Robot& robot, const robot::Ur10Kinematics& identified,
                const Pose& base_from_flange);

}  // namespace waymark::servoing
