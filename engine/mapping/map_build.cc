// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/mapping/map_build.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/mapping/joint_map.h"
#include "engine/mapping/pose_uncertainty.h"

namespace waymark::mapping {
namespace {

MarkerKey KeyOf(const markers::MarkerPose3d& m) { return {m.type, m.id}; }

Pose CameraFromObject(const Pose& pose) {
  return pose.WithFrames(Frame::Camera(), Frame::Object());
}

// A view's object frame for M2M: the reference marker or the virtual frame of its markers.
void SummariseMarkerObject(const MapBuildInput& input, ViewSummary& summary) {
  if (input.reference_marker) {
    const auto it = summary.camera_from_marker.find(*input.reference_marker);
    if (it == summary.camera_from_marker.end()) return;
    PoseMean mean = it->second;
    mean.mean = CameraFromObject(mean.mean);
    summary.camera_from_object = mean;
    summary.object_grabs = summary.grabs;
    return;
  }
  // The virtual frame: origin at the centroid of the markers' origins, axes of the first
  // marker (a rotation mean of markers turned 0/90/180/270° about z, the thesis's layout, is
  // degenerate).
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const MarkerKey& key : input.virtual_frame_markers) {
    const auto it = summary.camera_from_marker.find(key);
    if (it == summary.camera_from_marker.end()) return;
    centroid += it->second.mean.translation();
  }
  if (input.virtual_frame_markers.empty()) return;
  centroid /= static_cast<double>(input.virtual_frame_markers.size());
  PoseMean mean;
  mean.mean =
      Pose(summary.camera_from_marker.at(input.virtual_frame_markers.front()).mean.rotation(),
           centroid, Frame::Camera(), Frame::Object());
  summary.camera_from_object = mean;
  summary.object_grabs = summary.grabs;
}

struct Prediction {
  std::optional<Pose> object;                // mean over the markers' predictions
  std::map<MarkerKey, Pose> through_marker;  // per marker: camera_from_marker * relation
};

Prediction Predict(const ViewSummary& view, const std::vector<MarkerRelation>& relations) {
  Prediction out;
  std::vector<Pose> poses;
  for (const MarkerRelation& r : relations) {
    const auto it = view.camera_from_marker.find(r.marker);
    if (it == view.camera_from_marker.end() || !view.marker_from_object.count(r.marker)) continue;
    const Pose p = CameraFromObject(it->second.mean * r.marker_from_object);
    out.through_marker[r.marker] = p;
    poses.push_back(p);
  }
  if (!poses.empty()) out.object = MeanPose(poses).mean;
  return out;
}

// Relations from every candidate view except `skip`.
std::vector<MarkerRelation> LeaveOneOut(const std::vector<ViewRecord>& records,
                                        const std::set<std::size_t>& candidates, std::size_t skip,
                                        const MapBuildOptions& options) {
  std::vector<const ViewSummary*> others;
  for (const std::size_t k : candidates) {
    if (k != skip) others.push_back(&records[k].summary);
  }
  MapBuildOptions one = options;
  one.min_views_per_marker = 1;
  return MeanRelations(others, one);
}

}  // namespace

std::vector<std::string> MapBuildOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(min_grabs >= 1, "min_grabs", min_grabs, "must be >= 1");
  check(min_markers_per_view >= 1, "min_markers_per_view", min_markers_per_view, "must be >= 1");
  check(min_views_per_marker >= 2, "min_views_per_marker", min_views_per_marker, "must be >= 2");
  check(max_view_error_mm > 0.0, "max_view_error_mm", max_view_error_mm, "must be > 0");
  check(max_view_error_deg > 0.0, "max_view_error_deg", max_view_error_deg, "must be > 0");
  check(max_relation_change_mm > 0.0, "max_relation_change_mm", max_relation_change_mm,
        "must be > 0");
  check(max_relation_change_deg > 0.0, "max_relation_change_deg", max_relation_change_deg,
        "must be > 0");
  check(marker_sigma_px > 0.0 && std::isfinite(marker_sigma_px), "marker_sigma_px", marker_sigma_px,
        "must be > 0");
  check(max_joint_iterations >= 1, "max_joint_iterations", max_joint_iterations, "must be >= 1");
  return problems;
}

const char* ToString(MapBuildStatus status) {
  switch (status) {
    case MapBuildStatus::kBuilt:
      return "built";
    case MapBuildStatus::kTooFewViews:
      return "too_few_views";
    case MapBuildStatus::kNoRelations:
      return "no_relations";
  }
  return "?";
}

ViewSummary SummariseView(const MapBuildInput& input, const ViewObservation& view,
                          const MapBuildOptions& options) {
  ViewSummary summary;
  summary.grabs = static_cast<int>(view.grabs.size());
  std::map<MarkerKey, std::vector<Pose>> marker_poses;
  std::vector<Pose> object_poses, flagged_poses;
  Matrix6d left_covariance_sum = Matrix6d::Zero(), flagged_covariance_sum = Matrix6d::Zero();
  for (const GrabObservation& grab : view.grabs) {
    for (const markers::MarkerPose3d& m : grab.markers.markers) {
      marker_poses[KeyOf(m)].push_back(
          m.camera_from_marker.WithFrames(Frame::Camera(), Frame::Marker(m.id)));
    }
    if (input.kind != MapKind::kMarkerToObject || !grab.object) continue;
    if (grab.object->flagged()) {
      for (const detection::DetectionFlag& flag : grab.object->flags) {
        if (summary.flagged_grabs[flag.rule]++ == 0) summary.flags.push_back(flag);
      }
      flagged_poses.push_back(CameraFromObject(grab.object->camera_from_object));
      flagged_covariance_sum += grab.object->covariance;
      continue;
    }
    object_poses.push_back(CameraFromObject(grab.object->camera_from_object));
    left_covariance_sum += grab.object->covariance;
  }
  for (const auto& [key, poses] : marker_poses) {
    if (static_cast<int>(poses.size()) >= options.min_grabs) {
      summary.camera_from_marker[key] = MeanPose(poses);
    }
  }
  if (input.kind == MapKind::kMarkerToObject) {
    if (static_cast<int>(object_poses.size()) < options.min_grabs && !flagged_poses.empty()) {
      // Too few clean grabs: the mean over every grab, so that the technician can still accept
      // the view against the proposal (which rejects it for the flags).
      summary.object_from_flagged_grabs = true;
      object_poses.insert(object_poses.end(), flagged_poses.begin(), flagged_poses.end());
      left_covariance_sum += flagged_covariance_sum;
    }
    summary.object_grabs = static_cast<int>(object_poses.size());
    if (summary.object_grabs >= options.min_grabs) {
      summary.camera_from_object = MeanPose(object_poses);
      // Grabs of one static view share their systematic error: the mean covariance, not / K.
      summary.object_covariance = RightFromLeftCovariance(
          summary.camera_from_object->mean, left_covariance_sum / summary.object_grabs);
    }
  } else {
    SummariseMarkerObject(input, summary);
  }
  if (!summary.camera_from_object) return summary;
  for (const auto& [key, mean] : summary.camera_from_marker) {
    if (input.reference_marker && key == *input.reference_marker) continue;
    // Eq. 51: marker_ij_from_object = camera_j_from_marker_i^-1 * camera_j_from_object.
    summary.marker_from_object[key] = mean.mean.inverse() * summary.camera_from_object->mean;
  }
  return summary;
}

std::vector<MarkerRelation> MeanRelations(const std::vector<const ViewSummary*>& views,
                                          const MapBuildOptions& options) {
  std::map<MarkerKey, std::vector<Pose>> per_marker;
  for (const ViewSummary* view : views) {
    for (const auto& [key, relation] : view->marker_from_object) {
      per_marker[key].push_back(relation);
    }
  }
  std::vector<MarkerRelation> relations;
  for (const auto& [key, poses] : per_marker) {
    if (static_cast<int>(poses.size()) < options.min_views_per_marker) continue;
    // Eq. 52 as a proper SE(3) mean.
    const PoseMean mean = MeanPose(poses);
    MarkerRelation r;
    r.marker = key;
    r.marker_from_object = mean.mean;
    r.views = static_cast<int>(poses.size());
    r.spread_translation_m = mean.rms_translation_m;
    r.spread_rotation_rad = mean.rms_rotation_rad;
    r.max_translation_m = mean.max_translation_m;
    r.max_rotation_rad = mean.max_rotation_rad;
    if (poses.size() >= 2) {
      Matrix6d scatter = Matrix6d::Zero();
      for (const Pose& p : poses) {
        const Vector6d xi = Local(mean.mean, p);
        scatter += xi * xi.transpose();
      }
      const double n = static_cast<double>(poses.size());
      r.covariance = scatter / ((n - 1.0) * n);  // standard error of the mean
    }
    relations.push_back(r);
  }
  return relations;
}

std::vector<ViewRecord> ProposeViews(const MapBuildInput& input, const MapBuildOptions& options) {
  ThrowIfProblems("MapBuildOptions", options.Validate());
  std::vector<ViewRecord> records(input.views.size());
  std::set<std::size_t> candidates;
  for (std::size_t j = 0; j < input.views.size(); ++j) {
    ViewRecord& record = records[j];
    record.summary = SummariseView(input, input.views[j], options);
    const ViewSummary& s = record.summary;
    ViewProposal& p = record.proposal;
    if (!s.camera_from_object || s.object_from_flagged_grabs) {
      if (!s.flags.empty()) {
        // The detection's own suspicion: name the most frequent rule.
        const auto worst =
            std::max_element(s.flagged_grabs.begin(), s.flagged_grabs.end(),
                             [](const auto& a, const auto& b) { return a.second < b.second; });
        const auto flag = std::find_if(s.flags.begin(), s.flags.end(),
                                       [&](const auto& f) { return f.rule == worst->first; });
        p.reasons.push_back({flag->rule, flag->value, flag->limit, flag->unit, std::nullopt,
                             std::to_string(worst->second) + " of " + std::to_string(s.grabs) +
                                 " grabs flagged: " + flag->message +
                                 "; move the camera or improve the lighting and capture again"});
      } else {
        const bool m2o = input.kind == MapKind::kMarkerToObject;
        p.reasons.push_back(
            {"object_not_found", static_cast<double>(s.object_grabs),
             static_cast<double>(options.min_grabs), "grabs", std::nullopt,
             std::string(m2o ? "the object was found" : "the object frame's markers were seen") +
                 " in " + std::to_string(s.object_grabs) + " of " + std::to_string(s.grabs) +
                 " grabs (need " + std::to_string(options.min_grabs) +
                 "); bring it fully into both images"});
      }
    } else if (static_cast<int>(s.marker_from_object.size()) < options.min_markers_per_view) {
      p.reasons.push_back(
          {"too_few_markers", static_cast<double>(s.marker_from_object.size()),
           static_cast<double>(options.min_markers_per_view), "markers", std::nullopt,
           std::to_string(s.marker_from_object.size()) + " markers seen in enough grabs (need " +
               std::to_string(options.min_markers_per_view) +
               "); turn the camera so more markers are in both images"});
    } else {
      candidates.insert(j);
    }
  }

  // A view inconsistent with the others: its object pose against the pose the other views'
  // relations (Eq. 52 without it) predict from its markers. The worst beyond the limit goes
  // first, then the rest are compared again (two bad views must not hide each other).
  const auto score = [&](double mm, double deg) {
    return std::max(mm / options.max_view_error_mm, deg / options.max_view_error_deg);
  };
  while (candidates.size() >= 3) {
    double worst_score = 0.0;
    std::size_t worst = records.size();
    for (const std::size_t j : candidates) {
      ViewRecord& record = records[j];
      const Prediction prediction =
          Predict(record.summary, LeaveOneOut(records, candidates, j, options));
      if (!prediction.object) continue;
      const PoseDifference d =
          Difference(record.summary.camera_from_object->mean, *prediction.object);
      record.proposal.predicted_camera_from_object = *prediction.object;
      record.proposal.error_mm = MmFromM(d.translation_m);
      record.proposal.error_deg = DegFromRad(d.rotation_rad);
      const double s = score(record.proposal.error_mm, record.proposal.error_deg);
      if (s > worst_score) {
        worst_score = s;
        worst = j;
      }
    }
    if (worst_score <= 1.0 || worst == records.size()) break;
    ViewProposal& p = records[worst].proposal;
    const bool by_angle =
        p.error_deg / options.max_view_error_deg > p.error_mm / options.max_view_error_mm;
    p.reasons.push_back(
        {"inconsistent_view", by_angle ? p.error_deg : p.error_mm,
         by_angle ? options.max_view_error_deg : options.max_view_error_mm, by_angle ? "deg" : "mm",
         std::nullopt,
         "the object pose of this view is " + Fixed(p.error_mm, 2) + " mm / " +
             Fixed(p.error_deg, 2) + "° from the pose the other views' relations give (limit " +
             Fixed(options.max_view_error_mm, 2) + " mm / " + Fixed(options.max_view_error_deg, 2) +
             "°); check the projected contours: the object detection is probably wrong"});
    candidates.erase(worst);
  }

  // A marker relation that moved: one marker's prediction off while the view as a whole agrees.
  if (candidates.size() >= 3) {
    for (const std::size_t j : candidates) {
      ViewRecord& record = records[j];
      const Prediction prediction =
          Predict(record.summary, LeaveOneOut(records, candidates, j, options));
      for (const auto& [key, through] : prediction.through_marker) {
        const PoseDifference d = Difference(record.summary.camera_from_object->mean, through);
        const double mm = MmFromM(d.translation_m);
        const double deg = DegFromRad(d.rotation_rad);
        if (mm <= options.max_relation_change_mm && deg <= options.max_relation_change_deg) {
          continue;
        }
        record.proposal.reasons.push_back(
            {"marker_relation_moved", mm, options.max_relation_change_mm, "mm", key,
             "marker " + key.ToString() + " puts the object " + Fixed(mm, 2) + " mm / " +
                 Fixed(deg, 2) + "° away from where the other views put it (limit " +
                 Fixed(options.max_relation_change_mm, 2) + " mm / " +
                 Fixed(options.max_relation_change_deg, 2) +
                 "°); has it moved? Fix it and capture the views again"});
      }
    }
  }
  for (ViewRecord& record : records) {
    record.proposal.accept = record.proposal.reasons.empty();
  }
  return records;
}

MapBuildResult BuildMap(const MapBuildInput& input, const std::vector<ViewVerdict>& verdicts,
                        const MapBuildOptions& options) {
  ThrowIfProblems("MapBuildOptions", options.Validate());
  std::vector<std::string> problems;
  if (!verdicts.empty() && verdicts.size() != input.views.size()) {
    problems.push_back("verdicts: one per view expected, got " + std::to_string(verdicts.size()) +
                       " for " + std::to_string(input.views.size()) + " views");
  }
  if (input.kind == MapKind::kMarkerToObject &&
      (input.reference_marker || !input.virtual_frame_markers.empty())) {
    problems.push_back("reference_marker/virtual_frame_markers: only for an M2M map");
  }
  if (input.kind == MapKind::kMarkerToMarker && !input.reference_marker &&
      input.virtual_frame_markers.empty()) {
    problems.push_back("M2M map: a reference marker or virtual frame markers are needed");
  }
  if (input.reference_marker && !input.virtual_frame_markers.empty()) {
    problems.push_back("M2M map: either a reference marker or a virtual frame, not both");
  }
  ThrowIfProblems("map build input", problems);

  MapBuildResult result;
  result.views = ProposeViews(input, options);
  std::vector<const ViewSummary*> accepted;
  std::vector<const ViewObservation*> accepted_views;
  for (std::size_t j = 0; j < result.views.size(); ++j) {
    ViewRecord& record = result.views[j];
    if (!verdicts.empty()) record.verdict = verdicts[j];
    switch (record.verdict.decision) {
      case ViewDecision::kFollowProposal:
        record.accepted = record.proposal.accept;
        break;
      case ViewDecision::kAccept:
        record.accepted = record.summary.camera_from_object.has_value();
        break;
      case ViewDecision::kReject:
        record.accepted = false;
        break;
    }
    if (record.accepted) {
      accepted.push_back(&record.summary);
      accepted_views.push_back(&input.views[j]);
    }
  }
  result.map.kind = input.kind;
  result.map.reference_marker = input.reference_marker;
  result.map.virtual_frame_markers = input.virtual_frame_markers;
  if (accepted.size() < 2) {
    result.status = MapBuildStatus::kTooFewViews;
    result.message = std::to_string(accepted.size()) + " of " +
                     std::to_string(result.views.size()) +
                     " views accepted (need 2); capture more views that show the object and "
                     "the markers in both images";
    return result;
  }
  result.view_mean = MeanRelations(accepted, options);
  std::map<MarkerKey, int> seen;
  for (const ViewSummary* v : accepted) {
    for (const auto& [key, relation] : v->marker_from_object) ++seen[key];
  }
  for (const auto& [key, count] : seen) {
    if (count < options.min_views_per_marker) {
      result.unmapped.push_back(key.ToString() + ": seen in " + std::to_string(count) +
                                " accepted view(s), need " +
                                std::to_string(options.min_views_per_marker));
    }
  }
  if (result.view_mean.empty()) {
    result.status = MapBuildStatus::kNoRelations;
    result.message = "no marker was seen in " + std::to_string(options.min_views_per_marker) +
                     " accepted views; capture views that show the markers with the object";
    return result;
  }
  bool joint_used = false;
  if (options.joint) {
    const JointMapResult joint =
        EstimateJointMap(input, accepted_views, accepted, result.view_mean, options);
    result.joint_report = joint.report;
    if (joint.usable) {
      result.joint = joint.relations;
      joint_used = options.map_method == RelationMethod::kJoint;
    }
  } else {
    result.joint_report = "not run (options.joint is off)";
  }
  result.map.method = joint_used ? RelationMethod::kJoint : RelationMethod::kViewMean;
  result.map.relations = joint_used ? result.joint : result.view_mean;
  result.status = MapBuildStatus::kBuilt;
  int rejected = 0;
  for (const ViewRecord& r : result.views) rejected += r.accepted ? 0 : 1;
  result.message = std::to_string(result.map.relations.size()) + " marker relations (" +
                   ToString(result.map.method) + ") from " + std::to_string(accepted.size()) +
                   " accepted views, " + std::to_string(rejected) + " rejected";
  if (options.joint && options.map_method == RelationMethod::kJoint && !joint_used) {
    result.message += "; the joint estimate was not usable (" + result.joint_report +
                      "), the Eq. 52 mean is used";
  }
  return result;
}

}  // namespace waymark::mapping
