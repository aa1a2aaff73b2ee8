// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Building a marker map (thesis 4.2, 5.6) from N views of K grabs each:
//  1. per view, proper SE(3) means over the grabs of the object pose and of every marker pose,
//     and marker_i_from_object for the view (Eq. 51);
//  2. an automatic proposal per view: accept, or reject with the reason (the detection's own
//     flags, too few grabs or markers, a view inconsistent with the others, a marker relation that
//     moved); the technician's decision overrides it, rejected views are kept with their reason;
//  3. the relations over the accepted views: the Eq. 52 mean, and (beyond the thesis) the joint
//     Ceres estimate of joint_map.h, each with a covariance.
// The map session (engine/workflows) drives the robot, grabs and detects; this is pure maths on
// what it collected, so it is testable on synthetic observations.
//
// Frames and units as in map.h: camera_from_object / camera_from_marker map OCS / MCS_i to the
// left camera frame CCS of the view; metres, radians; thresholds in options carry their units.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/camera/stereo_rig.h"
#include "engine/detection/stereo_detection.h"
#include "engine/geometry/pose_stats.h"
#include "engine/mapping/map.h"
#include "engine/markers/stereo_pose.h"

namespace waymark::mapping {

// One grab at a view: the object detection (M2O; nullopt when the object was not found, unused
// for M2M) and the stereo marker detections with both images' raw pixels.
struct GrabObservation {
  std::optional<detection::StereoObjectDetection> object;
  markers::StereoDetections markers;
};

// One camera pose: K grabs of the static scene.
struct ViewObservation {
  std::vector<GrabObservation> grabs;
};

// What the map is built from.
struct MapBuildInput {
  MapKind kind = MapKind::kMarkerToObject;
  std::optional<MarkerKey> reference_marker;     // M2M: the marker standing for the object
  std::vector<MarkerKey> virtual_frame_markers;  // M2M without reference: the frame's markers
  StereoRig rig;                                 // the calibrated pair the views were seen with
  // Nominal layout of every marker (detector.Layout(id)); the joint estimate reprojects them.
  std::vector<markers::MarkerLayout> layouts;
  std::vector<ViewObservation> views;
};

struct MapBuildOptions {
  int min_grabs = 3;                      // fewest usable grabs for a view's means
  int min_markers_per_view = 1;           // fewest map markers a view must show
  int min_views_per_marker = 2;           // a marker seen in fewer accepted views gets no relation
  double max_view_error_mm = 0.35;        // view's object pose vs the others' relations (origin)
  double max_view_error_deg = 0.25;       // same, rotation
  double max_relation_change_mm = 0.35;   // one marker's relation in a view vs the others'
  double max_relation_change_deg = 0.25;  // same, rotation
  double marker_sigma_px = 0.03;          // pixel noise of the marker points (FPM at 450 mm: 0.026)
  bool joint = true;                      // also estimate the joint relations (joint_map.h)
  RelationMethod map_method = RelationMethod::kJoint;  // which relations the map carries
  int max_joint_iterations = 50;                       // Ceres iterations of the joint estimate

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// The means of one view (step 1).
struct ViewSummary {
  int grabs = 0;         // grabs in the view
  int object_grabs = 0;  // grabs whose object pose entered the mean
  // Fewer than min_grabs unflagged grabs: the mean is over every grab, flagged ones included.
  bool object_from_flagged_grabs = false;
  std::optional<PoseMean> camera_from_object;     // mean over the usable grabs
  Matrix6d object_covariance = Matrix6d::Zero();  // right perturbation of the mean (OCS)
  // Detection flags of the object detections, per rule id, how many grabs had it (flagged
  // grabs are left out of the mean while enough clean ones remain).
  std::map<std::string, int> flagged_grabs;
  std::vector<detection::DetectionFlag> flags;       // one example flag per rule (for the message)
  std::map<MarkerKey, PoseMean> camera_from_marker;  // markers in >= min_grabs grabs
  std::map<MarkerKey, Pose> marker_from_object;      // Eq. 51 for the view
};

// Why a view is (proposed to be) rejected. Rule ids are stable: "object_not_found",
// "low_edge_support", "left_right_disagreement" (and every other detection flag rule),
// "too_few_markers", "inconsistent_view", "marker_relation_moved".
struct ViewReason {
  std::string rule;
  double value = 0.0;
  double limit = 0.0;
  std::string unit;                 // "mm", "deg", "grabs", "markers"
  std::optional<MarkerKey> marker;  // marker_relation_moved: which marker
  std::string message;              // plain words: found, expected, what to do
};

struct ViewProposal {
  bool accept = true;
  std::vector<ViewReason> reasons;  // empty when accepted
  // Evidence for the technician: the view's object pose against the one predicted from the
  // other views' relations (nullopt where the view could not be compared).
  std::optional<Pose> predicted_camera_from_object;
  double error_mm = 0.0, error_deg = 0.0;
};

// The technician's word on a view.
enum class ViewDecision { kFollowProposal, kAccept, kReject };
struct ViewVerdict {
  ViewDecision decision = ViewDecision::kFollowProposal;
  std::string note;  // the technician's reason (kept with a rejected view)
};

// One view in the result: its summary, the proposal, the decision and the outcome.
struct ViewRecord {
  ViewSummary summary;
  ViewProposal proposal;
  ViewVerdict verdict;
  bool accepted = false;  // outcome after the decision
};

enum class MapBuildStatus {
  kBuilt,        // relations for every marker seen in enough accepted views
  kTooFewViews,  // fewer than two accepted views
  kNoRelations,  // no marker in enough accepted views
};
const char* ToString(MapBuildStatus status);

struct MapBuildResult {
  MapBuildStatus status = MapBuildStatus::kTooFewViews;
  std::string message;            // plain words
  std::vector<ViewRecord> views;  // every view, accepted or rejected, in input order
  MarkerMap map;                  // the relations of options.map_method (empty unless built)
  std::vector<MarkerRelation> view_mean;  // Eq. 52 relations
  std::vector<MarkerRelation> joint;      // joint relations (empty when not run or failed)
  std::string joint_report;               // Ceres brief report or why the joint was not used
  // Markers left without a relation and why ("fpm 9: seen in 1 accepted view, need 2").
  std::vector<std::string> unmapped;
  bool IsUsable() const { return status == MapBuildStatus::kBuilt; }
};

// Step 1 for one view.
ViewSummary SummariseView(const MapBuildInput& input, const ViewObservation& view,
                          const MapBuildOptions& options = {});

// Steps 1–2: the summaries and proposals of every view (what the session shows the technician).
std::vector<ViewRecord> ProposeViews(const MapBuildInput& input,
                                     const MapBuildOptions& options = {});

// Eq. 52 over the given views (their Eq. 51 relations): one relation per marker seen in at least
// options.min_views_per_marker of them; covariance = spread / number of views.
std::vector<MarkerRelation> MeanRelations(const std::vector<const ViewSummary*>& views,
                                          const MapBuildOptions& options = {});

// Steps 1–3. `verdicts` is empty (follow every proposal) or one per view. Throws BadInput when
// the options are invalid or verdicts and views differ in number.
MapBuildResult BuildMap(const MapBuildInput& input, const std::vector<ViewVerdict>& verdicts = {},
                        const MapBuildOptions& options = {});

}  // namespace waymark::mapping
