// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The simulated world of a pick/place job (issue 15), reused by the job tests, `waymark-cli job
// run`, `waymark-cli demo` and the experiments: two workstations on one long table, the mobile
// platform carrying the simulated UR10 with the simulated stereo pair and the simulated gripper.
//  * Place station: the scenario's own workstation (the demo part with its M2O markers) at the
//    world origin; the job places at the part's pose through its M2O map.
//  * Pick station: a copy of the part and of its markers (ids shifted, so the two stations'
//    markers differ) turned and shifted along the table; the job picks through its M2M map, whose
//    object frame is the first pick marker. Where the part lies in that frame is the station's
//    layout (thesis 5.10: the M2M map has no object; an initial place step put the part at the
//    M2M target), given to the job as object_from_grasp like a fixture drawing.
//  * Platform: one sim::Platform per station; DockAt() drives there and docks at a new random
//    base pose around the station's nominal docking (DockingOptions of the scenario), then moves
//    the arm to the station's look pose (taught relative to the platform: the tool above the
//    station's nominal grasp, from the nominal docking), from which the job starts.
//  * Cameras follow the robot: the left camera's true pose is the true base (docking) times the
//    robot's true flange (vibration included) times the true hand-eye.
// Ground truth (Truth*, True*) is for tests and experiments only, labelled as such; the
// algorithms see the robot, camera and gripper interfaces and what they calibrate themselves.
//
// Frames: world = the place station's workstation frame (table top z = 0). Metres and radians.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/camera/stereo_rig.h"
#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/geometry/pose.h"
#include "engine/mapping/map.h"
#include "engine/mapping/map_use.h"
#include "engine/markers/marker.h"
#include "engine/markers/stereo_pose.h"
#include "engine/servoing/servo.h"
#include "engine/sim/faulty_robot.h"
#include "engine/sim/platform.h"
#include "engine/sim/scenario.h"
#include "engine/sim/sim_gripper.h"
#include "engine/sim/sim_robot.h"
#include "engine/sim/simulated_camera_pair.h"
#include "engine/workflows/map_build_session.h"
#include "engine/workflows/sim_capture.h"

namespace waymark::workflows {

enum class JobStation { kPick, kPlace };
const char* ToString(JobStation station);  // "pick", "place"

struct SimJobCellOptions {
  int width_px = 0;                   // camera resolution; 0: the scenario's (field of view kept)
  int height_px = 0;                  // 0: the scenario's
  bool perfect_robot = false;         // no kinematic error, noise or vibration
  std::optional<std::uint64_t> seed;  // overrides the scenario's seed (robot, docking, noise)
  std::optional<Pose> flange_from_tool;  // the gripper's TCP; default: on the left camera's
                                         // optical axis, 450 mm from the camera less the look
                                         // offset (the part centred in view when looking)
  Pose object_from_grasp =
      Pose(Eigen::Matrix3d(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()) *
                           Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ())),
           Eigen::Vector3d::Zero());   // tool pose at the grasp in the part frame: tool z into
                                       // the part (pointing down), turned 180° about it so the
                                       // camera keeps 3 demo markers in view down to 250 mm
  double pick_station_x_mm = -1100.0;  // pick station origin along the table, world, mm
  double pick_station_y_mm = 0.0;      // ... across the table, mm
  double pick_station_yaw_deg = 25.0;  // pick station turned about the vertical, degrees
  int pick_marker_id_shift = 4;        // pick markers: the place markers' ids plus this
  double look_offset_mm = 350.0;       // after docking the tool looks from this offset above
                                       // the station's nominal grasp, mm
  sim::SimGripperOptions gripper;      // the jaws' capture tolerance

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// One station's layout and ground truth.
struct SimStationTruth {
  std::string name;  // workstation name ("pick station", "place station")
  mapping::MapKind kind = mapping::MapKind::kMarkerToObject;
  std::optional<mapping::MarkerKey> reference_marker;  // M2M: the marker standing for the object
  std::vector<mapping::MarkerKey> markers;             // the map's markers
  std::vector<std::string> marker_patterns;            // their scenario pattern names
  std::string part;                                    // the part's scenario name
  Pose world_from_station;       // station frame (the nominal docking is relative to it)
  Pose world_from_part;          // true part pose
  Pose world_from_map_frame;     // true pose of the map's object frame (M2O: the part;
                                 // M2M: the reference marker)
  Pose map_frame_from_grasp;     // the job's object_from_grasp at this station
  Pose world_from_nominal_base;  // nominal docking
};

// A servoing::ObjectObserver that does not render: the as-built marker points projected through
// the TRUE cameras at the TRUE camera pose, Gaussian pixel noise added, triangulated with the
// given (calibrated) rig and fitted as markers::DetectStereo does, then located through the map
// (mapping::LocateObject). Fast enough for many jobs; the experiments' rendered runs use the
// cameras instead.
struct ProjectedObserverOptions {
  double sigma_px = 0.03;         // pixel noise of each marker point (FPM at 450 mm: 0.026)
  double grab_s = 0.05;           // simulated acquisition time per sighting, s
  double image_margin_px = 2.0;   // points closer to the border are not seen
  mapping::LocateOptions locate;  // the map's consistency check
  std::uint64_t seed = 1;         // noise draws

  std::vector<std::string> Validate() const;
};

class ProjectedMarkerObserver final : public servoing::ObjectObserver {
 public:
  struct Marker {
    markers::MarkerLayout layout;
    std::vector<Eigen::Vector3d> true_points_world;  // as built, in layout order
  };
  using WorldFromLeft = std::function<Pose()>;  // true left camera pose now
  using Clock = std::function<void(double)>;    // lets the acquisition time pass

  ProjectedMarkerObserver(std::vector<Marker> markers, StereoRig true_rig, StereoRig rig,
                          mapping::MarkerMap map, WorldFromLeft world_from_left, Clock clock,
                          ProjectedObserverOptions options);

  servoing::ObjectSighting Observe() override;
  // The marker detections a grab from `world_from_left` gives (image points of both cameras and
  // the fitted marker poses, as markers::DetectStereo reports them); no clock, no fault.
  markers::StereoDetections SeeMarkers(const Pose& world_from_left);
  // The sighting `after_sightings` from now throws EnvironmentError(kCamera), as a lost camera.
  void InjectFailure(const std::string& message, int after_sightings = 0);
  // From the next sighting on, only these markers are seen (empty: all; too few markers).
  void HideAllBut(std::vector<mapping::MarkerKey> visible) { visible_ = std::move(visible); }
  int sightings() const { return sightings_; }

 private:
  std::vector<Marker> markers_;
  StereoRig true_rig_;
  StereoRig rig_;
  mapping::MarkerMap map_;
  WorldFromLeft world_from_left_;
  Clock clock_;
  ProjectedObserverOptions options_;
  Random random_;
  std::optional<std::string> failure_;
  int failure_after_ = 0;
  std::optional<std::vector<mapping::MarkerKey>> visible_;
  int sightings_ = 0;
};

class SimJobCell {
 public:
  // Builds the two-station world from `scenario` (its workstation becomes the place station; it
  // needs one part and at least two marker patterns). Throws BadInput listing every problem of
  // `options` and of the scenario for this use. The platform starts docked at the pick station.
  SimJobCell(const sim::Scenario& scenario, const SimJobCellOptions& options = {});
  SimJobCell(const SimJobCell&) = delete;
  SimJobCell& operator=(const SimJobCell&) = delete;

  // --- the devices, as a job sees them ---
  robot::Robot& robot() { return *faulty_; }  // the simulated UR10 (fault injection on top)
  sim::SimulatedCameraPair& cameras() { return *cameras_; }
  robot::Gripper& gripper() { return *gripper_; }
  // Lets simulated time pass (settling): the robot's clock.
  std::function<void(double)> Wait();

  // The platform drives to `station` and docks (a new random base pose), the arm moves to the
  // station's look pose. Clears a robot stop first (the operator's restart). Returns the docking
  // number. Throws std::runtime_error when the look pose is unreachable.
  int DockAt(JobStation station);
  JobStation docked_at() const { return docked_at_; }

  // --- what a job is given (design values of the stations) ---
  const sim::Scenario& scenario() const { return scenario_; }  // the two-station world
  const SimJobCellOptions& options() const { return options_; }
  // The gripper's TCP (the mechanical drawing's: known to the jobs).
  const Pose& flange_from_tool() const { return flange_from_tool_; }
  const SimStationTruth& Station(JobStation station) const;
  markers::MarkerType marker_type() const { return marker_type_; }
  double marker_size_mm() const { return marker_size_mm_; }
  // The map target MapBuildSession needs for `station`.
  MapTarget Target(JobStation station) const;
  // The marker layouts of `station`'s markers (nominal, as the detector expects).
  std::vector<markers::MarkerLayout> Layouts(JobStation station) const;

  // --- ground truth: tests and experiments only ---
  sim::SimulatedRobot& true_robot() { return *robot_; }
  sim::FaultyRobot& faulty_robot() { return *faulty_; }
  sim::SimulatedGripper& sim_gripper() { return *gripper_; }
  StereoRig TrueRig() const;
  Pose TrueFlangeFromCamera() const { return scenario_.rig.flange_from_camera; }
  Pose TrueWorldFromBase() const { return world_from_base_; }
  Pose TrueWorldFromLeft() const;
  Pose TrueWorldFromTool() const;
  // The true map of `station` (relations from the scenario's marker and part poses), labelled:
  // tests use it where the map's own error is not under test.
  mapping::MarkerMap TrueMap(JobStation station) const;
  // Sets the gripper's true grasp target for `station` (what the TCP error is measured against).
  void ArmGripperTruth(JobStation station);

  // An observer through `map` with the calibrated `rig` at the current station (projected).
  std::unique_ptr<ProjectedMarkerObserver> ProjectedObserver(
      JobStation station, const mapping::MarkerMap& map, const StereoRig& rig,
      const ProjectedObserverOptions& options = {});

 private:
  SimStationTruth& StationRef(JobStation station);
  // The frame a detector measures on marker `index` of `station`: the nominal layout fitted to
  // its as-built points (print tolerance), world frame.
  Pose FittedWorldFromMarker(const SimStationTruth& station, std::size_t index) const;

  sim::Scenario scenario_;
  SimJobCellOptions options_;
  markers::MarkerType marker_type_ = markers::MarkerType::kFpm;
  double marker_size_mm_ = 60.0;
  SimStationTruth pick_, place_;
  std::unique_ptr<sim::Platform> pick_platform_, place_platform_;
  std::unique_ptr<sim::SimulatedRobot> robot_;
  std::unique_ptr<sim::FaultyRobot> faulty_;
  std::unique_ptr<sim::SimulatedCameraPair> cameras_;
  std::unique_ptr<sim::SimulatedGripper> gripper_;
  Pose flange_from_tool_;
  Pose world_from_base_;
  JobStation docked_at_ = JobStation::kPick;
};

}  // namespace waymark::workflows
