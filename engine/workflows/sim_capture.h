// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Simulated capture directories (docs/capture.md) rendered from a scenario, what `waymark-cli sim
// capture`, tests and experiments use to get calibration images with their ground truth:
//   stereo:  the scenario's calibration plate moved and tilted in front of the still pair, at the
//            placements of sim::PlanStereoCapture (every one seen whole by both cameras);
//   handeye: the simulated UR10 (with the scenario's robot errors) drives the automatic hand-eye
//            poses of hand_eye_poses.h from a start pose 450 mm above the plate; the manifest holds
//            the poses the controller reports, the images show the true ones;
//   map:     the simulated UR10 drives the map views of map_build_session.h (PlanMapViews) from
//            the scenario's view pose around its first part (or, without a part, its first
//            marker) and its markers, K pairs per view; the manifest holds the reported poses.
// Writes the view PNGs, capture.json, plate.json and scenario.json; returns the ground truth
// (ground_truth.json is the caller's to write: the CLI's JSON vocabulary).
//
// Also the one mapping from a scenario's plate pattern to the plate description the detectors
// take (DescribeScenarioPlate).
//
// Frames and units: world (workstation), robot base, flange, left camera; metres.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/calibration/capture.h"
#include "engine/calibration/plate_description.h"
#include "engine/camera/camera_model.h"
#include "engine/core/progress.h"
#include "engine/geometry/pose.h"
#include "engine/markers/marker.h"
#include "engine/sim/capture_plan.h"
#include "engine/sim/ground_truth.h"
#include "engine/sim/scenario.h"
#include "engine/workflows/hand_eye_poses.h"
#include "engine/workflows/map_build_session.h"

namespace waymark::workflows {

// Whether a pattern kind is a calibration plate (calibration_plate, chessboard, charuco).
bool IsCalibrationPlate(sim::PatternKind kind);
// The scenario's first calibration plate; nullptr when it has none.
const sim::PatternPlacement* FindCalibrationPlate(const sim::Scenario& scenario);
// The plate description of a rendered plate pattern (mm in the scenario, metres here). Throws
// BadInput when the pattern is not a calibration plate.
calibration::PlateDescription DescribeScenarioPlate(const sim::PatternPlacement& pattern);

// Where the simulated robot starts a hand-eye calibration on a scenario's plate: the left camera
// 450 mm above the plate, the plate centre where the two cameras' views meet, the IK solution on
// the shoulder+/elbow+/wrist+ branches where there is one (the pose a technician jogs the robot
// to before pressing start). Uses the scenario's nominal docking and true hand-eye: for the
// simulator only, never handed to a session as a measurement.
struct SimHandEyeStart {
  robot::JointVector joints{};  // the start joints
  double aim_offset_x_m = 0.0;  // the planner's aim (HandEyePosePlanOptions::aim_offset_x_m)
  Pose base_from_plate;         // the plate in the nominal base frame
};
// Throws std::runtime_error when the robot cannot reach the start pose.
SimHandEyeStart PlanSimHandEyeStart(const sim::Scenario& scenario,
                                    const sim::PatternPlacement& plate);

struct SimCaptureOptions {
  calibration::CaptureKind kind = calibration::CaptureKind::kStereo;  // stereo, handeye or map
  int views = 12;                                                     // views to render, [3, 500]
  int map_grabs = 5;            // map: stereo pairs per view (K), [1, 100]
  MapViewPlanOptions map_plan;  // map: the view planner (views and seed are set from `views`
                                // and the scenario seed)
  sim::StereoCapturePlanOptions stereo;  // stereo placements (view_count and seed are
                                         // set from `views` and the scenario seed)
  std::string source;                    // manifest "source"; empty: "simulator, seed N"

  std::vector<std::string> Validate() const;
};

// Truth of one rendered view.
struct SimViewTruth {
  std::string left;  // image file names
  std::string right;
  Pose left_from_plate;                           // true plate pose in the left camera (map:
                                                  // identity, no plate)
  std::optional<Pose> left_from_object;           // map: the true part pose (first pair)
  std::optional<Pose> base_from_flange_reported;  // hand-eye: what the controller reported
  std::optional<Pose> base_from_flange_true;      // and where the flange was
};

struct SimCaptureResult {
  std::filesystem::path directory;
  calibration::CaptureManifest manifest;
  calibration::PlateDescription plate;
  std::string plate_name;              // the scenario pattern's name
  sim::StereoCapturePlan stereo_plan;  // stereo captures: the placements and their checks
  HandEyePosePlan hand_eye_plan;       // hand-eye captures: the planned poses
  MapViewPlan map_plan;                // map captures: the planned views
  // Ground truth (for tests and experiments only).
  CameraModel left;
  CameraModel right;
  Pose right_from_left;
  Pose flange_from_camera;
  Pose base_from_plate;
  std::vector<sim::FeatureTruth> plate_features;
  std::optional<Pose> world_from_object;  // map: the true part pose (M2O)
  std::vector<sim::PlaneTruth> markers;   // map: the true marker planes
  Pose world_from_base;                   // map and hand-eye: the robot base
  std::vector<SimViewTruth> views;
  std::string summary;  // plain words: what was rendered, how it was planned
};

// Renders the capture into `directory` (created). Throws BadInput for invalid options, a scenario
// without a calibration plate or a plate the cameras cannot see (the planner's message), a map
// capture of a scenario without markers or whose map views cannot be planned;
// std::runtime_error when the robot cannot reach the hand-eye poses; EnvironmentError when a file
// cannot be written; Cancelled when `cancel` fires between views.
SimCaptureResult RenderSimCapture(const sim::Scenario& scenario,
                                  const std::filesystem::path& directory,
                                  const SimCaptureOptions& options,
                                  const CancellationToken& cancel = {},
                                  ProgressSink& progress = NullProgress::Instance());

// The marker type a scenario pattern kind is read with (fpm, square_marker -> artm-b, apriltag,
// aruco, qrcm); nullopt for other kinds.
std::optional<markers::MarkerType> MarkerTypeOfPattern(sim::PatternKind kind);

}  // namespace waymark::workflows
