// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Experiment `map-accuracy` (thesis 5.6, issue 14) on the simulator, end to end:
//  0. the stereo pair calibrated from rendered views of the calibration plate
//     (rendered_calibration.h), the hand-eye by workflows::HandEyeSession in a plate cell of the
//     same robot (handeye_experiment.h: CalibrateCellHandEye), the demo part's shape models built
//     for the ESTIMATED rig; the simulator's truth only in labelled comparisons;
//  1. M2O: the demo workstation (the part, FPM markers 5–8 around it); the map built by
//     workflows::MapBuildSession::RunLive (its planned views, K grabs each, SBM-ECT and the FPM
//     detector, the automatic proposal): Figure 117 (marker_i_from_object, Eq. 52 and the joint
//     estimate, beside the truth); then `static_grabs` static grabs from the start pose: Table 25
//     (camera_from_object through each marker), Table 26 (the Eq. 53 mean beside the direct
//     SBM-ECT detection), Table 27 (range_rep / tol_rep of the mean), and the true error of
//     camera_from_object through the Eq. 52 map and through the joint map;
//  2. two views whose object detection is wrong, which the automatic proposal must reject: (a)
//     "bad light": two of the map's views grabbed again under a grazing light (the markers still
//     lit), (b) "injected": the object pose of every grab of two views moved by a known wrong
//     offset (labelled as injected). Each case re-solved by MapBuildSession::Solve; per view the
//     true error of its mean object pose against the proposal (target: every view more than
//     0.5 mm off rejected, at most one good view in 10 rejected);
//  3. the moved marker: after the map was built, each marker in turn moved by `moved_marker_mm`
//     (5: +x, 6: +y, 7: lifted, 8: diagonal in the table plane), `moved_grabs` grabs from the
//     start pose: LocateObject must drop it every time and find the object from the others within
//     the target; CheckMap over the grabs must name it;
//  4. M2M (Figure 119, Tables 28–30): FPM markers 10–14 (13 in the middle stands for the object),
//     the same steps as 1 with marker 13's own detection beside the mean (Table 29) and the true
//     error through the map (marker 13 not used).
// Units in the results: mm and degrees as the thesis's tables; seconds.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/progress.h"
#include "engine/detection/shape_model.h"
#include "engine/geometry/pose.h"
#include "engine/mapping/map.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/handeye_experiment.h"  // ExperimentReport, ObservationMode
#include "tests/experiments/pose_spread.h"
#include "tests/experiments/rendered_calibration.h"

namespace waymark::experiments {

struct MapAccuracyOptions {
  // The demo workstation (resources/demo/scenario.json: the part, FPM 5–8, the calibration plate
  // the rig and the hand-eye are calibrated from); its view pose is the start pose of the map and
  // of the static grabs. The default's markers are square markers: set it (the CLI loads the
  // demo's file); Validate() refuses a scenario without FPM markers, a part or a plate.
  sim::Scenario m2o_scenario = sim::DefaultScenario();
  // Markers only (resources/scenarios/m2m_fpm.json: FPM 10–14, 13 in the middle).
  sim::Scenario m2m_scenario = sim::DefaultScenario();
  bool run_m2o = true;  // the M2O map (Figure 117, Tables 25–27, bad views, moved marker)
  bool run_m2m = true;  // the M2M map (Tables 28–30)
  int width_px = 1280;  // both scenarios rendered at this size (field of view kept)
  int height_px = 1024;
  int views = 10;                         // map views (thesis: 10)
  int grabs_per_view = 5;                 // K (thesis: 35)
  int static_grabs = 70;                  // static grabs of Tables 25–27 / 28–30 (thesis: 70)
  int direct_grabs = 10;                  // of those, searched by the direct SBM-ECT too (Table 26)
  int bad_views = 2;                      // views of each bad-view case
  double injected_error_mm = 1.0;         // injected case: the object origin moved by this..
  double injected_error_deg = 0.3;        // ..and turned by this (about the object's x axis)
  double bad_light_elevation_deg = 10.0;  // bad-light case: the one light's elevation
  double moved_marker_mm = 1.0;           // moved-marker case: how far each marker is moved
  int moved_grabs = 10;                   // grabs per moved marker
  int handeye_poses = 10;                 // automatic hand-eye poses
  // Largest tilt of a planned map view from the start's viewing direction, degrees; 0: the
  // session's default (MapViewPlanOptions::max_tilt_deg).
  double max_tilt_deg = 0.0;
  ObservationMode handeye_images = ObservationMode::kRendered;  // or projected plate marks
  // Pixel noise of the FPM points the map and LocateObject assume; 0: from the resolution
  // (0.026 px at 2560, 0.035 px at 1280, measured).
  double marker_sigma_px = 0.0;
  RenderedCalibrationOptions calibration;                // the stereo calibration's views
  std::optional<RenderedCalibration> given_calibration;  // reuse one (same scenario and size)
  detection::ShapeModelOptions model;                    // range: DemoPartPoseRange()
  std::filesystem::path model_cache;  // shape-model cache folder; empty: build every run
  std::uint64_t seed = 1;             // every scenario's seed (the same simulated robot)

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// True error of a set of poses against the truth (mm, degrees).
struct TruthError {
  int count = 0;
  double mean_mm = 0.0, max_mm = 0.0, mean_deg = 0.0, max_deg = 0.0;
};

// Figure 117: one marker's relation marker_i_from_object, [X Y Z mm, α β γ deg].
struct RelationRow {
  int id = 0;
  Vector6d eq52 = Vector6d::Zero(), joint = Vector6d::Zero(), truth = Vector6d::Zero();
  bool has_joint = false;
  double eq52_error_mm = 0.0, eq52_error_deg = 0.0;  // against the truth
  double joint_error_mm = 0.0, joint_error_deg = 0.0;
  double joint_sigma_mm = 0.0;  // largest translation sigma of the joint covariance
  int views = 0;
};

// Tables 25/26/27 (M2O) or 28/29/30 (M2M) with one map's relations.
struct StaticRow {
  mapping::RelationMethod method = mapping::RelationMethod::kJoint;
  int grabs = 0;
  int located = 0;
  std::vector<std::pair<int, Vector6d>> per_marker;  // Table 25/28: mean through each marker
  std::vector<std::pair<int, int>> per_marker_seen;  // grabs each marker was seen in
  Vector6d mean = Vector6d::Zero();                  // Table 26/29: mean of the located poses
  Spread6 repeatability;                             // Table 27/30
  TruthError truth;                                  // located pose vs the truth, per grab
  TruthError mean_truth;                             // the mean pose vs the truth
  int grabs_with_drops = 0;                          // a marker dropped although none moved
};

// Table 26's direct SBM-ECT (M2O) or Table 29's marker 13 (M2M).
struct DirectRow {
  std::string name;
  int attempts = 0, found = 0, flagged = 0;
  Vector6d mean = Vector6d::Zero();
  TruthError truth;
  double mean_seconds = 0.0;
};

// One map view against the truth and its proposal.
struct ViewCheck {
  int view = 0;
  bool has_truth = false;
  double true_error_mm = 0.0, true_error_deg = 0.0;  // the view's mean object pose vs the truth
  bool altered = false;                              // one of the case's bad views
  bool accepted = false;                             // after the proposal
  std::string reasons;                               // rule ids, "; "-joined
};

struct ViewCase {
  std::string name;  // "as built", "bad light", "injected"
  std::string status;
  std::vector<ViewCheck> views;
  int off_views = 0, off_rejected = 0;    // true error above 0.5 mm
  int good_views = 0, good_rejected = 0;  // the rest
  TruthError through_map;                 // the case's map on the static grabs
};

struct MovedMarkerRow {
  int id = 0;
  Eigen::Vector3d shift_mm = Eigen::Vector3d::Zero();  // in the world frame
  int grabs = 0, located = 0, dropped = 0;             // dropped: this marker, per grab
  int others_dropped = 0;                              // grabs where another marker was dropped
  double mean_moved_mm = 0.0;                          // how far LocateObject said it moved
  TruthError truth;                                    // the object pose from the rest
  std::string check_status;                            // CheckMap over the grabs
  std::string check_message;
  bool check_named = false;  // CheckMap said this marker moved (and no other)
};

struct MapRun {
  mapping::MapKind kind = mapping::MapKind::kMarkerToObject;
  std::string status, message;  // MapBuildSession
  std::string verdict;          // its verdict, in one line
  std::string joint_report;
  int views = 0, views_accepted = 0;
  double build_seconds = 0.0;
  std::vector<RelationRow> relations;
  std::vector<StaticRow> rows;  // Eq. 52 map, joint map
  std::optional<DirectRow> direct;
  std::vector<ViewCase> cases;  // as built (+ bad light, injected for M2O)
  std::vector<MovedMarkerRow> moved;
};

struct MapAccuracyResult {
  int width_px = 0, height_px = 0;
  std::uint64_t seed = 0;
  std::optional<RenderedCalibration> calibration;
  std::string handeye_status;
  double handeye_error_mm = 0.0, handeye_error_deg = 0.0;  // flange_from_camera vs the truth
  int handeye_poses_used = 0;
  double shape_model_seconds = 0.0;
  double marker_sigma_px = 0.0;
  std::optional<MapRun> m2o, m2m;
  double seconds = 0.0;
};

// Throws BadInput listing every problem of the options.
MapAccuracyResult RunMapAccuracy(const MapAccuracyOptions& options,
                                 ProgressSink& progress = NullProgress::Instance());

// JSON (the thesis's values beside ours, labelled) and Markdown tables.
ExperimentReport FormatMapAccuracy(const MapAccuracyResult& result,
                                   const MapAccuracyOptions& options);

}  // namespace waymark::experiments
