// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// MapBuildSession: the supervised creation of a marker map (thesis 4.2, 5.6; issue 14), the one
// session the technician's wizard, `waymark-cli map build` and the map experiment drive.
//  (a) RunLive: from the start pose (the camera looking at the object and its markers) the
//      session plans N camera poses around the object (PlanMapViews: reachable by IK, inside the
//      depth of field, the object and at least three markers in both images, varied viewing
//      directions), drives the robot through them, waits for the flange to settle, grabs K stereo
//      pairs per pose, detects the object (M2O) and the markers in every pair. Cancellable at any
//      time: the robot is stopped, nothing is returned but the cancelled status.
//  (b) RunCapture: a map capture directory (docs/capture.md, kind "map": views of K pairs each).
//  (c) Solve: grabs already observed elsewhere (mapping::ViewObservation per view).
// Every way ends in mapping::BuildMap, with the evidence a person judges at a glance per view
// (ViewEvidence: projected CAD contours and marker centres in both raw images, detection scores)
// and the automatic proposal. Rebuild() applies the technician's decisions without detecting
// again. The verdict says whether the map is good enough to use.
//
// Frames and units: as engine/mapping (camera = left camera, metres, radians; reports in mm and
// degrees). Robot commands go through the Robot interface (wrap it in robot::SafeRobot).

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/camera/camera_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/core/progress.h"
#include "engine/detection/stereo_detection.h"
#include "engine/mapping/map_build.h"
#include "engine/markers/marker.h"
#include "engine/markers/stereo_pose.h"
#include "engine/robot/kinematics.h"
#include "engine/robot/robot.h"
#include "engine/workflows/verdict.h"

namespace waymark::workflows {

// How the N views are placed around the object (thesis 5.6: 10 views from about 450 mm).
struct MapViewPlanOptions {
  int views = 10;                   // camera poses to visit, [2, 100]
  double distance_mm = 450.0;       // camera centre to the object origin (depth of field)
  double max_tilt_deg = 25.0;       // largest angle of the viewing direction from the start's
  double max_roll_deg = 20.0;       // largest turn about the line of sight to the object, ±
  double min_separation_deg = 5.0;  // smallest angle between two views' directions
  double min_depth_mm = 417.0;      // depth of field (thesis rig, Eq. 12): every object point's
  double max_depth_mm = 488.0;      // depth in the camera inside [min, max]
  int candidates = 300;             // random candidate poses drawn before the selection
  int min_markers_in_view = 3;      // map markers that must project inside both images
  double image_margin_px = 20.0;    // projected object and markers stay this far from the border
  std::uint64_t seed = 1;           // the random part of the placement (deterministic)

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// One planned camera pose.
struct PlannedMapView {
  Pose base_from_flange;     // the command (nominal kinematics)
  Pose camera_from_object;   // expected (from the start view's detection)
  int markers_expected = 0;  // map markers expected inside both images
  double tilt_deg = 0.0;     // viewing direction vs the start's
};

struct MapViewPlan {
  bool ok = false;
  std::string message;  // plain words: how many were planned, why some were not
  std::vector<PlannedMapView> views;
  std::vector<std::string> rejected_candidates;  // why candidate poses were dropped (first 20)
};

// The geometry the planner needs (the start view's detections and the robot).
struct MapPlanInput {
  Pose base_from_flange_start;                       // reported pose at the start
  robot::JointVector joints_start{};                 // joints at the start (IK nearest to them)
  Pose flange_from_camera;                           // hand-eye X
  Pose camera_from_object_start;                     // object (M2O) or reference frame (M2M)
  std::vector<markers::MarkerPose3d> markers_start;  // markers seen at the start
  std::vector<markers::MarkerLayout> layouts;        // their layouts (corner points projected)
  StereoRig rig;
  robot::Ur10Kinematics kinematics;  // for IK (the identified model when there is one)
  // The object's extent in OCS (bounding box corners, or CAD vertices), metres: projected to
  // check that the object stays inside both images.
  std::vector<Eigen::Vector3d> object_points_m;
};

MapViewPlan PlanMapViews(const MapPlanInput& input, const MapViewPlanOptions& options = {});

struct MapBuildSessionOptions {
  MapViewPlanOptions plan;                      // live: the automatic poses
  int grabs_per_view = 5;                       // K (thesis: 35)
  double settle_s = 0.6;                        // live: wait after each move before grabbing
  mapping::MapBuildOptions build;               // means, proposals, joint estimate
  detection::StereoDetectionOptions detection;  // object detection (M2O)
  markers::StereoPoseOptions marker_pose;       // marker poses
  bool keep_images = false;                     // keep each view's first pair (to save, show)
  // Live and capture: after the first detection, search the object near the pose predicted from
  // the previous one (the whole-image search costs ~3 s per image at full size, with a prior
  // ~50 ms). Between views the robot's absolute error (±1 mm, ±1.5°) moves the prediction.
  bool use_prior = true;
  double prior_view_range_mm = 25.0;  // first grab of a view: predicted through the robot pose
  double prior_view_range_deg = 6.0;
  double prior_grab_range_mm = 5.0;  // later grabs of a view: the view's first detection
  double prior_grab_range_deg = 3.0;

  std::vector<std::string> Validate() const;  // every problem, each naming its field
};

// What the map is of.
struct MapTarget {
  mapping::MapKind kind = mapping::MapKind::kMarkerToObject;
  std::optional<mapping::MarkerKey> reference_marker;     // M2M: the marker standing for the object
  std::vector<mapping::MarkerKey> virtual_frame_markers;  // M2M without a reference marker
  std::vector<mapping::MarkerKey> markers;  // the map's markers; empty: every marker seen
};

// The at-a-glance evidence of one view (first pair of the view), in raw pixels.
struct ImageEvidence {
  std::vector<std::vector<Eigen::Vector2d>> contours_px;  // projected CAD contours (M2O)
  std::vector<std::pair<mapping::MarkerKey, Eigen::Vector2d>> marker_centres_px;
};
struct ViewEvidence {
  ImageEvidence left, right;
  std::optional<double> score_left, score_right;  // SBM scores of the object (M2O)
  int markers_seen = 0;                           // map markers with a pose in the first pair
  std::optional<Pose> base_from_flange;           // live / capture: the reported robot pose
  FramePair images;                               // kept when options.keep_images / capture
  std::filesystem::path left_file, right_file;    // capture: the first pair's files
};

enum class MapBuildSessionStatus {
  kOk,              // a map was built (see the verdict for how good)
  kNothingAtStart,  // live: the object or too few markers seen at the start pose
  kPlanFailed,      // live: fewer reachable views than needed
  kBuildFailed,     // BuildMap gave no map (too few views, no relations)
  kCancelled,
  kRobotFailed,
  kCameraFailed,
};
std::string ToString(MapBuildSessionStatus status);

struct MapBuildSessionResult {
  MapBuildSessionStatus status = MapBuildSessionStatus::kBuildFailed;
  std::string message;  // plain words
  MapTarget target;
  MapViewPlan plan;                    // live only
  mapping::MapBuildInput input;        // every observation (Rebuild() needs them)
  mapping::MapBuildResult build;       // proposals, decisions, relations (view mean and joint)
  std::vector<ViewEvidence> evidence;  // one per view, same order as build.views
  Verdict verdict;
  double seconds = 0.0;  // wall time

  bool IsUsable() const { return status == MapBuildSessionStatus::kOk && verdict.IsUsable(); }
  // The map in plain words: relations per marker (mm, degrees, spreads), views accepted and
  // rejected with their reasons, the verdict.
  std::string Report() const;
};

// How the live session moves the robot.
struct MapRobotSetup {
  Pose flange_from_camera;           // hand-eye X (calibrated)
  robot::Ur10Kinematics kinematics;  // nominal, or the identified model
  std::function<void(double)> wait;  // lets time pass: a sleep, or the simulator's clock
};

class MapBuildSession {
 public:
  // `object` is required for M2O (nullptr for M2M). Throws BadInput listing every problem of
  // `options`, and for M2O without an object detector.
  MapBuildSession(StereoRig rig, std::shared_ptr<const markers::MarkerDetector> marker_detector,
                  std::shared_ptr<const detection::ObjectDetector> object, MapTarget target,
                  MapBuildSessionOptions options = {});

  // (a) Live.
  MapBuildSessionResult RunLive(robot::Robot& robot, CameraPair& cameras,
                                const MapRobotSetup& setup, const CancellationToken& cancel = {},
                                ProgressSink& progress = NullProgress::Instance());
  // (b) A map capture directory. Throws BadInput naming the file for a manifest that is not a
  // map capture, missing images, or images of another size than the rig's.
  MapBuildSessionResult RunCapture(const std::filesystem::path& directory,
                                   const CancellationToken& cancel = {},
                                   ProgressSink& progress = NullProgress::Instance());
  // (c) Views observed elsewhere. The evidence's contours, marker centres and scores are computed
  // from the observations (first grab of each view); images, files and robot poses are kept
  // from `evidence` when it is handed in (one per view).
  MapBuildSessionResult Solve(std::vector<mapping::ViewObservation> views,
                              std::vector<ViewEvidence> evidence = {},
                              const CancellationToken& cancel = {},
                              ProgressSink& progress = NullProgress::Instance());

  // One grab: detect the object and the markers in a pair (what every way does per pair).
  mapping::GrabObservation Observe(const FramePair& frames) const;

  // Applies the technician's decisions (one per view) to a finished result: BuildMap again on
  // the same observations, the verdict again. Throws BadInput when the count differs.
  MapBuildSessionResult Rebuild(const MapBuildSessionResult& result,
                                const std::vector<mapping::ViewVerdict>& verdicts) const;

  const StereoRig& rig() const { return rig_; }
  const MapTarget& target() const { return target_; }
  const MapBuildSessionOptions& options() const { return options_; }

 private:
  StereoRig rig_;
  std::shared_ptr<const markers::MarkerDetector> marker_detector_;
  std::shared_ptr<const detection::ObjectDetector> object_;
  MapTarget target_;
  MapBuildSessionOptions options_;
};

// The verdict on a built map (rules "map.*": accepted views, relation spreads, joint vs mean).
Verdict JudgeMap(const MapBuildSessionResult& result);

}  // namespace waymark::workflows
