// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/sim_job.h"

#include <cmath>
#include <memory>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/validation.h"
#include "engine/markers/detector_factory.h"
#include "engine/robot/move_check.h"
#include "engine/servoing/map_observer.h"

namespace waymark::workflows {

const char* ToString(SimObserverKind kind) {
  return kind == SimObserverKind::kRendered ? "rendered" : "projected";
}

std::vector<std::string> SimJobOptions::Validate() const {
  std::vector<std::string> problems;
  for (const std::string& p : job.Validate()) problems.push_back("job." + p);
  for (const std::string& p : locate.Validate()) problems.push_back("locate." + p);
  for (const std::string& p : projected.Validate()) problems.push_back("projected." + p);
  if (!(std::isfinite(max_step_mm) && max_step_mm >= 0.0)) {
    problems.push_back("max_step_mm: must be >= 0, got " + Fixed(max_step_mm, 1));
  }
  return problems;
}

namespace {

// servoing::MapObserver with the detector, rig and map it refers to.
class OwnedMapObserver final : public servoing::ObjectObserver {
 public:
  OwnedMapObserver(CameraPair& cameras, std::unique_ptr<markers::MarkerDetector> detector,
                   StereoRig rig, mapping::MarkerMap map, const mapping::LocateOptions& locate)
      : detector_(std::move(detector)),
        rig_(std::move(rig)),
        map_(std::move(map)),
        observer_(cameras, *detector_, rig_, map_, locate) {}
  servoing::ObjectSighting Observe() override { return observer_.Observe(); }

 private:
  std::unique_ptr<markers::MarkerDetector> detector_;
  StereoRig rig_;
  mapping::MarkerMap map_;
  servoing::MapObserver observer_;
};

std::unique_ptr<servoing::ObjectObserver> MakeObserver(SimJobCell& cell, JobStation station,
                                                       const mapping::MarkerMap& map,
                                                       const SimJobInputs& inputs,
                                                       const SimJobOptions& options) {
  if (options.observer == SimObserverKind::kProjected) {
    ProjectedObserverOptions o = options.projected;
    o.locate = options.locate;
    o.seed = o.seed * 2 + (station == JobStation::kPick ? 0 : 1);
    return cell.ProjectedObserver(station, map, inputs.rig, o);
  }
  markers::DetectorRequest request;
  request.type = cell.marker_type();
  request.size_mm = cell.marker_size_mm();
  for (const mapping::MarkerKey& k : cell.Station(station).markers) request.ids.push_back(k.id);
  request.image_width_px = cell.cameras().Width();
  markers::DetectorResult made = markers::MakeDetector(request);
  Require(made.detector != nullptr, "no detector for the cell's markers: " + made.failure);
  if (cell.cameras().Width() != inputs.rig.left().width() ||
      cell.cameras().Height() != inputs.rig.left().height()) {
    ThrowBadInput("the cameras give " + std::to_string(cell.cameras().Width()) + " x " +
                  std::to_string(cell.cameras().Height()) +
                  " images but the stereo calibration is for " +
                  std::to_string(inputs.rig.left().width()) + " x " +
                  std::to_string(inputs.rig.left().height()) +
                  ": use the calibration made at this resolution");
  }
  return std::make_unique<OwnedMapObserver>(cell.cameras(), std::move(made.detector), inputs.rig,
                                            map, options.locate);
}

JobStationSetup StationSetup(const SimJobCell& cell, JobStation station, store::MapId map,
                             servoing::ObjectObserver& observer) {
  JobStationSetup s;
  s.workstation = cell.Station(station).name;
  s.map = map;
  s.observer = &observer;
  s.object_from_grasp = cell.Station(station).map_frame_from_grasp;
  return s;
}

void RequireKind(const mapping::MarkerMap& map, mapping::MapKind kind, const std::string& what) {
  if (map.kind != kind || map.relations.empty()) {
    ThrowBadInput(what + ": expected a " + mapping::ToString(kind) + " map with relations, got " +
                  mapping::ToString(map.kind) + " with " + std::to_string(map.relations.size()) +
                  " relations");
  }
}

}  // namespace

SimJobRun RunSimJob(SimJobCell& cell, const SimJobInputs& inputs, const SimJobOptions& options,
                    const CancellationToken& cancel, ProgressSink& progress) {
  ThrowIfProblems("sim job options", options.Validate());
  const bool picks = options.kind != JobKind::kPlace;
  const bool places = options.kind != JobKind::kPick;
  if (picks) RequireKind(inputs.pick_map, mapping::MapKind::kMarkerToMarker, "pick map");
  if (places) RequireKind(inputs.place_map, mapping::MapKind::kMarkerToObject, "place map");

  robot::MoveCheckOptions checks;
  if (options.max_step_mm > 0.0) checks.max_step_mm = options.max_step_mm;
  robot::SafeRobot safe(cell.robot(), checks);
  JobDevices devices;
  devices.robot = &safe;
  devices.gripper = &cell.gripper();
  devices.flange_from_camera = inputs.flange_from_camera;
  devices.flange_from_tool = cell.flange_from_tool();
  devices.wait = cell.Wait();
  devices.store = inputs.store;
  devices.robot_id = inputs.robot;

  SimJobRun run;
  const std::size_t events_before = cell.sim_gripper().events().size();
  std::unique_ptr<servoing::ObjectObserver> pick_observer, place_observer;
  if (options.kind == JobKind::kPick || options.kind == JobKind::kPickPlace) {
    if (cell.docked_at() != JobStation::kPick) {
      cell.DockAt(JobStation::kPick);
      ++run.dockings;
    }
    pick_observer = MakeObserver(cell, JobStation::kPick, inputs.pick_map, inputs, options);
  }
  if (options.kind == JobKind::kPick) {
    run.result = PickJob(devices, options.job)
                     .Run(StationSetup(cell, JobStation::kPick, inputs.pick_map_id, *pick_observer),
                          cancel, progress);
  } else if (options.kind == JobKind::kPlace) {
    if (cell.docked_at() != JobStation::kPlace) {
      cell.DockAt(JobStation::kPlace);
      ++run.dockings;
    }
    if (cell.gripper().State() != robot::GripperState::kHolding) {
      cell.sim_gripper().LoadPart(cell.Station(JobStation::kPick).part);
    }
    place_observer = MakeObserver(cell, JobStation::kPlace, inputs.place_map, inputs, options);
    run.result =
        PlaceJob(devices, options.job)
            .Run(StationSetup(cell, JobStation::kPlace, inputs.place_map_id, *place_observer),
                 cancel, progress);
  } else {
    run.result = PickPlaceJob(devices, options.job)
                     .Run(
                         StationSetup(cell, JobStation::kPick, inputs.pick_map_id, *pick_observer),
                         [&] {
                           cell.DockAt(JobStation::kPlace);
                           ++run.dockings;
                         },
                         [&] {
                           place_observer = MakeObserver(cell, JobStation::kPlace, inputs.place_map,
                                                         inputs, options);
                           return StationSetup(cell, JobStation::kPlace, inputs.place_map_id,
                                               *place_observer);
                         },
                         cancel, progress);
  }
  const auto& events = cell.sim_gripper().events();
  for (std::size_t i = events_before; i < events.size(); ++i) {
    const sim::GripperEvent& e = events[i];
    SimGripTruth t;
    t.station =
        e.target == cell.Station(JobStation::kPick).name ? JobStation::kPick : JobStation::kPlace;
    t.error_mm = e.error_mm;
    t.error_deg = e.error_deg;
    if (e.grasp_from_tool) t.error_xyz_mm = e.grasp_from_tool->translation() * 1000.0;
    t.holding_after = e.holding_after;
    run.truth.push_back(t);
  }
  return run;
}

}  // namespace waymark::workflows
