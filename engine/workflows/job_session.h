// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The operator's jobs (thesis 4.5.3, 5.10; issue 15): PickJob, PlaceJob and PickPlaceJob, the
// sessions the jobs panel, `waymark-cli job run`, `waymark-cli demo` and the pick-place
// experiment drive. One pick or place at a workstation is:
//  1. the approach through servoing::Approach: the initial move through the kinematic chain,
//     PBVS to each support point (position only), the extrapolation of base_from_object to
//     offset 0 and the final move to the grasp (Eq. 88–95);
//  2. the grip: Gripper::Close() at a pick (it must then hold the part), Open() at a place;
//  3. the retreat along the tool z axis.
// PickPlaceJob picks at one workstation (an M2M map, thesis 5.10), has the platform drive to the
// other (a new docking: the robot base moves, the markers find the workstation again) and places
// there (an M2O map).
//
// Every job is logged in the store while it runs (store::Store StartJob / AppendJobStep /
// FinishJob): the job record at its workstation with its map, one step per support point (where
// the tool was sent relative to the object, base_from_object seen there, the flange command,
// detection and motion times) and one for the final move, then the outcome. A pick-place is two
// job records ("pick", then "place"). Faults — a lost camera, a lost robot link, too few markers,
// a protective stop, a refused command, cancellation — end the job with the robot stopped, the
// record finished as failed (cancelled) with the reason, and the steps appended so far as its log;
// nothing else is written.
//
// Frames: base (RCS), flange, tool (TCS), camera (left), object (the map's object frame: the part
// for M2O, the reference marker or virtual frame for M2M). Metres and radians inside; reports in
// mm and degrees.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/progress.h"
#include "engine/geometry/pose.h"
#include "engine/robot/gripper.h"
#include "engine/robot/kinematics.h"
#include "engine/robot/robot.h"
#include "engine/servoing/servo.h"
#include "engine/store/store.h"
#include "engine/workflows/verdict.h"

namespace waymark::workflows {

// The rules the job's verdict applies. Each reason names its rule ("job.<field>").
struct JobVerdictRules {
  double max_extrapolation_step_mm = 2.0;  // the final move's correction beyond the last
                                           // support point's base_from_object: above, usable
                                           // only (a drift the map or the robot should explain)
  double max_extrapolation_rms_mm = 0.3;   // RMS of the fit's residuals: above, usable only
  int min_markers = 3;                     // fewest markers used at a support point: usable only

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

struct JobOptions {
  servoing::ApproachOptions approach;  // support points, PBVS, extrapolation, final move
  double grip_settle_s = 0.5;          // wait after the final move before the gripper acts, s
  double retreat_mm = 100.0;           // back along the tool z axis after the grip, mm (0: none)
  JobVerdictRules rules;               // the verdict

  std::vector<std::string> Validate() const;  // every problem, each naming its field
};

// The calibrated chain and the devices of the cell (the same for every workstation).
struct JobDevices {
  robot::Robot* robot = nullptr;  // wrap it in robot::SafeRobot for the workspace checks
  robot::Gripper* gripper = nullptr;
  Pose flange_from_camera;           // hand-eye X (calibrated)
  Pose flange_from_tool;             // the gripper's TCP
  robot::Ur10Kinematics kinematics;  // nominal, or the identified model
  std::function<void(double)> wait;  // lets time pass: a sleep, or the simulator's clock
  store::Store* store = nullptr;     // the job log; nullptr: not logged
  store::RobotId robot_id;           // the job record's robot (may be invalid)
};

// One workstation as a job sees it.
struct JobStationSetup {
  std::string workstation;                       // name (the store's workstation, created if new)
  store::MapId map;                              // the map used (may be invalid)
  servoing::ObjectObserver* observer = nullptr;  // sightings through the station's map
  Pose object_from_grasp;                        // the tool's pose at the grasp (pick) or at the
                                                 // place, in the map's object frame
  const servoing::LearnedCorrection* correction = nullptr;  // learned extrapolation (may be null)
};

enum class JobKind { kPick, kPlace, kPickPlace };
const char* ToString(JobKind kind);  // "pick", "place", "pick-place"

enum class JobStatus {
  kSucceeded,
  kTooFewMarkers,   // a support point saw too few consistent markers
  kCameraLost,      // the cameras failed (EnvironmentError kCamera)
  kRobotLinkLost,   // the robot connection failed (EnvironmentError kRobot)
  kProtectiveStop,  // the robot went to kError
  kRobotRefused,    // a command was refused (SafeRobot, unreachable)
  kApproachFailed,  // PBVS did not converge, a wild detection, the extrapolation failed
  kGripFailed,      // the gripper closed empty, or failed
  kNotHolding,      // a place without a part in the gripper
  kRedockFailed,    // pick-place: the platform did not reach the place station
  kCancelled,
};
std::string ToString(JobStatus status);

// One pick or one place.
struct JobPhase {
  JobKind kind = JobKind::kPick;  // kPick or kPlace
  std::string workstation;
  store::JobId job;  // its record (invalid when not logged)
  JobStatus status = JobStatus::kApproachFailed;
  std::string message;  // plain words
  servoing::ApproachResult approach;
  std::optional<Pose> base_from_flange_at_grip;  // reported pose when the gripper acted
  bool gripper_holding = false;                  // after the grip
  bool retreated = false;
  int steps_logged = 0;
  double seconds = 0.0;  // wall time

  bool succeeded() const { return status == JobStatus::kSucceeded; }
};

struct JobResult {
  JobKind kind = JobKind::kPick;
  JobStatus status = JobStatus::kApproachFailed;
  std::string message;           // plain words: what happened, what to do
  std::vector<JobPhase> phases;  // pick, place (as far as the job got)
  bool robot_stopped = false;    // the job stopped the robot (every failure does)
  Verdict verdict;
  double motion_s = 0.0;   // robot motion time (the simulator's model on the simulator)
  double compute_s = 0.0;  // detection and extrapolation compute time
  double seconds = 0.0;    // wall time

  bool succeeded() const { return status == JobStatus::kSucceeded; }
  // The job in plain words: per phase the support points (offset, markers, base_from_object),
  // the extrapolation, the final move, the grip; the verdict.
  std::string Report() const;
};

// A pick or a place at one workstation.
class PickJob {
 public:
  // Throws BadInput listing every problem of `options`; invalid_argument without robot/gripper.
  PickJob(JobDevices devices, JobOptions options = {});
  JobResult Run(const JobStationSetup& station, const CancellationToken& cancel = {},
                ProgressSink& progress = NullProgress::Instance());

 private:
  JobDevices devices_;
  JobOptions options_;
};

class PlaceJob {
 public:
  PlaceJob(JobDevices devices, JobOptions options = {});
  // Refuses (kNotHolding, nothing logged but the failed record) when the gripper holds nothing.
  JobResult Run(const JobStationSetup& station, const CancellationToken& cancel = {},
                ProgressSink& progress = NullProgress::Instance());

 private:
  JobDevices devices_;
  JobOptions options_;
};

class PickPlaceJob {
 public:
  // `redock` drives the platform to the place station and docks (the arm at its look pose
  // there); it throws on failure (EnvironmentError, std::runtime_error).
  using Redock = std::function<void()>;
  PickPlaceJob(JobDevices devices, JobOptions options = {});
  // `place` is read after the redocking (its observer may depend on the new docking).
  JobResult Run(const JobStationSetup& pick, const Redock& redock,
                const std::function<JobStationSetup()>& place, const CancellationToken& cancel = {},
                ProgressSink& progress = NullProgress::Instance());

 private:
  JobDevices devices_;
  JobOptions options_;
};

// The verdict on a finished job (exposed for tests and the GUI).
Verdict JudgeJob(const JobResult& result, const JobOptions& options);

}  // namespace waymark::workflows
