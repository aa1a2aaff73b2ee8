// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One pick, place or pick-place job on the simulated two-station cell (sim_job_cell.h), the way
// `waymark-cli job run`, `waymark-cli demo` and the pick-place experiment run it: the calibrated
// rig, hand-eye and maps handed in (from the store or from earlier sessions), the robot behind a
// robot::SafeRobot, the observer rendering and detecting (or projecting, for speed), the job
// sessions of job_session.h, and afterwards the simulator's ground truth of the grip: the true
// TCP error at the pick and at the place (labelled reference numbers, never an input).

#include <optional>
#include <string>
#include <vector>

#include "engine/camera/stereo_rig.h"
#include "engine/mapping/map.h"
#include "engine/mapping/map_use.h"
#include "engine/store/store.h"
#include "engine/workflows/job_session.h"
#include "engine/workflows/sim_job_cell.h"

namespace waymark::workflows {

enum class SimObserverKind {
  kRendered,   // SimulatedCameraPair renders, markers::DetectStereo detects (the real path)
  kProjected,  // the as-built marker points projected with pixel noise (fast; no images)
};
const char* ToString(SimObserverKind kind);  // "rendered", "projected"

struct SimJobInputs {
  StereoRig rig;                           // the stereo calibration
  Pose flange_from_camera;                 // the hand-eye calibration
  mapping::MarkerMap pick_map;             // M2M of the pick station (pick, pick-place)
  mapping::MarkerMap place_map;            // M2O of the place station (place, pick-place)
  store::MapId pick_map_id, place_map_id;  // their store ids (may be invalid)
  store::Store* store = nullptr;           // the job log (nullptr: not logged)
  store::RobotId robot;                    // the job records' robot (may be invalid)
};

struct SimJobOptions {
  JobKind kind = JobKind::kPickPlace;
  SimObserverKind observer = SimObserverKind::kRendered;
  JobOptions job;                      // support points, extrapolation, retreat, verdict
  mapping::LocateOptions locate;       // the maps' consistency check (both observers)
  ProjectedObserverOptions projected;  // kProjected: noise, seed (its locate is `locate`)
  double max_step_mm = 0.0;            // SafeRobot's largest move, mm; 0: its default (the
                                       // approach splits longer moves into segments)

  std::vector<std::string> Validate() const;  // every problem, each naming its field
};

// The simulator's truth of one gripper action (reference only).
struct SimGripTruth {
  JobStation station = JobStation::kPick;
  double error_mm = 0.0, error_deg = 0.0;                  // |grasp_from_tool|
  Eigen::Vector3d error_xyz_mm = Eigen::Vector3d::Zero();  // in the grasp frame, mm
  bool holding_after = false;
};

struct SimJobRun {
  JobResult result;
  std::vector<SimGripTruth> truth;  // one per gripper action, in order
  int dockings = 0;                 // platform dockings during the job
};

// Runs the job on `cell`: pick at the pick station (the cell is docked there when it is not),
// place at the place station (a redocking first; for a place alone the part is put into the
// gripper). Throws BadInput for invalid options or a map of the wrong kind.
SimJobRun RunSimJob(SimJobCell& cell, const SimJobInputs& inputs, const SimJobOptions& options,
                    const CancellationToken& cancel = {},
                    ProgressSink& progress = NullProgress::Instance());

}  // namespace waymark::workflows
