// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/map_build_session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include "engine/calibration/capture.h"
#include "engine/core/errors.h"
#include "engine/core/log.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/geometry/pose_stats.h"
#include "engine/geometry/rotation.h"

namespace waymark::workflows {
namespace {

using mapping::MarkerKey;
using Clock = std::chrono::steady_clock;

// The verdict's rules (JudgeMap). Their sources are named in each reason.
constexpr int kGoodViews = 5;                  // fewer accepted views: usable only
constexpr double kMaxRejectedFraction = 0.3;   // more views rejected: usable only
constexpr double kMaxRelationSpreadMm = 0.25;  // a relation's per-view RMS spread above: usable
constexpr double kJointVsMeanFactor = 1.5;     // joint consistency worse than this x Eq. 52's
constexpr double kJointVsMeanFloorMm = 0.01;   // ... and by more than this
constexpr double kMarkerFacingDeg = 70.0;      // planner: a marker seen more obliquely is not
                                               // counted (FPM sub-markers become thin ellipses)
constexpr std::size_t kMaxListedRejections = 20;

void Prefixed(std::vector<std::string>& problems, const std::string& prefix,
              const std::vector<std::string>& more) {
  for (const std::string& p : more) problems.push_back(prefix + p);
}

Pose Bare(const Pose& p) { return p.WithFrames(Frame::Unspecified(), Frame::Unspecified()); }

MarkerKey KeyOf(const markers::MarkerPose3d& m) { return {m.type, m.id}; }

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

bool InsideWithMargin(const CameraModel& camera, const std::optional<Eigen::Vector2d>& px,
                      double margin) {
  return px && px->x() >= margin && px->y() >= margin && px->x() <= camera.width() - 1 - margin &&
         px->y() <= camera.height() - 1 - margin;
}

// A 3D point (left camera frame) inside both images with the margin.
bool InBothImages(const StereoRig& rig, const Eigen::Vector3d& p_in_left, double margin) {
  if (p_in_left.z() <= 0.0) return false;
  const Eigen::Vector3d p_in_right = Bare(rig.right_from_left()) * p_in_left;
  if (p_in_right.z() <= 0.0) return false;
  return InsideWithMargin(rig.left(), rig.left().Project(p_in_left), margin) &&
         InsideWithMargin(rig.right(), rig.right().Project(p_in_right), margin);
}

std::string Deg(double rad, int digits = 1) { return Fixed(DegFromRad(rad), digits); }

// The M2M object frame of one grab's markers: the reference marker, or the virtual frame
// (origin at the centroid of the markers' origins, axes of the first: map.h).
std::optional<Pose> MarkerObjectFrame(const MapTarget& target,
                                      const std::vector<markers::MarkerPose3d>& seen) {
  const auto find = [&](const MarkerKey& key) -> const markers::MarkerPose3d* {
    for (const markers::MarkerPose3d& m : seen) {
      if (KeyOf(m) == key) return &m;
    }
    return nullptr;
  };
  if (target.reference_marker) {
    const markers::MarkerPose3d* m = find(*target.reference_marker);
    if (m == nullptr) return std::nullopt;
    return Bare(m->camera_from_marker);
  }
  if (target.virtual_frame_markers.empty()) return std::nullopt;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const MarkerKey& key : target.virtual_frame_markers) {
    const markers::MarkerPose3d* m = find(key);
    if (m == nullptr) return std::nullopt;
    centroid += m->camera_from_marker.translation();
  }
  centroid /= static_cast<double>(target.virtual_frame_markers.size());
  return Pose(find(target.virtual_frame_markers.front())->camera_from_marker.rotation(), centroid);
}

// The map markers of `target` among the observations (every marker when the target lists none).
bool IsMapMarker(const MapTarget& target, const MarkerKey& key) {
  return target.markers.empty() ||
         std::find(target.markers.begin(), target.markers.end(), key) != target.markers.end() ||
         (target.reference_marker && *target.reference_marker == key) ||
         std::find(target.virtual_frame_markers.begin(), target.virtual_frame_markers.end(), key) !=
             target.virtual_frame_markers.end();
}

// Drops the markers that are not the map's from one grab's stereo detections.
void KeepMapMarkers(const MapTarget& target, markers::StereoDetections& d) {
  if (target.markers.empty()) return;
  const auto keep_pose = [&](const markers::MarkerPose3d& m) {
    return IsMapMarker(target, KeyOf(m));
  };
  const auto keep_2d = [&](const markers::Detection2d& m) {
    return IsMapMarker(target, MarkerKey{m.type, m.id});
  };
  std::erase_if(d.markers, [&](const auto& m) { return !keep_pose(m); });
  std::erase_if(d.left.markers, [&](const auto& m) { return !keep_2d(m); });
  std::erase_if(d.right.markers, [&](const auto& m) { return !keep_2d(m); });
}

// Object pose through each relation against the view's own object pose: RMS over the accepted
// views and markers (mm, rad). How well a set of relations explains the views.
struct Consistency {
  double rms_mm = 0.0;
  double rms_rad = 0.0;
  int pairs = 0;
};
Consistency ConsistencyOf(const mapping::MapBuildResult& build,
                          const std::vector<mapping::MarkerRelation>& relations) {
  Consistency c;
  double sum_t = 0.0, sum_r = 0.0;
  for (const mapping::ViewRecord& v : build.views) {
    if (!v.accepted || !v.summary.camera_from_object) continue;
    const Pose object = Bare(v.summary.camera_from_object->mean);
    for (const mapping::MarkerRelation& r : relations) {
      const auto it = v.summary.camera_from_marker.find(r.marker);
      if (it == v.summary.camera_from_marker.end()) continue;
      const Pose through = Bare(it->second.mean) * Bare(r.marker_from_object);
      const PoseDifference d = Difference(object, through);
      sum_t += std::pow(MmFromM(d.translation_m), 2);
      sum_r += d.rotation_rad * d.rotation_rad;
      ++c.pairs;
    }
  }
  if (c.pairs > 0) {
    c.rms_mm = std::sqrt(sum_t / c.pairs);
    c.rms_rad = std::sqrt(sum_r / c.pairs);
  }
  return c;
}

std::string ViewName(std::size_t j) { return "view " + std::to_string(j + 1); }

}  // namespace

// ---------------------------------------------------------------------------------------------
// Options.

std::vector<std::string> MapViewPlanOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(views >= 2 && views <= 100, "views", views, "must be in [2, 100]");
  check(distance_mm >= 50.0 && distance_mm <= 3000.0, "distance_mm", distance_mm,
        "must be in [50, 3000] mm");
  check(max_tilt_deg >= 0.0 && max_tilt_deg <= 80.0, "max_tilt_deg", max_tilt_deg,
        "must be in [0, 80]");
  check(max_roll_deg >= 0.0 && max_roll_deg <= 180.0, "max_roll_deg", max_roll_deg,
        "must be in [0, 180]");
  check(min_separation_deg >= 0.0 && min_separation_deg < 90.0, "min_separation_deg",
        min_separation_deg, "must be in [0, 90)");
  check(min_depth_mm > 0.0 && min_depth_mm < max_depth_mm, "min_depth_mm", min_depth_mm,
        "must be > 0 and below max_depth_mm");
  check(distance_mm >= min_depth_mm && distance_mm <= max_depth_mm, "distance_mm", distance_mm,
        "must be inside [min_depth_mm, max_depth_mm] (the depth of field)");
  check(min_markers_in_view >= 1, "min_markers_in_view", min_markers_in_view, "must be >= 1");
  check(image_margin_px >= 0.0, "image_margin_px", image_margin_px, "must be >= 0");
  check(candidates >= views, "candidates", candidates, "must be >= views");
  return problems;
}

std::vector<std::string> MapBuildSessionOptions::Validate() const {
  std::vector<std::string> problems;
  Prefixed(problems, "plan.", plan.Validate());
  Prefixed(problems, "build.", build.Validate());
  Prefixed(problems, "detection.", detection.Validate());
  Prefixed(problems, "marker_pose.", marker_pose.Validate());
  const ProblemCollector check{problems};
  check(grabs_per_view >= 1 && grabs_per_view <= 1000, "grabs_per_view", grabs_per_view,
        "must be in [1, 1000]");
  check(grabs_per_view >= build.min_grabs, "grabs_per_view", grabs_per_view,
        "must be >= build.min_grabs (" + std::to_string(build.min_grabs) + ")");
  check(settle_s >= 0.0 && settle_s <= 60.0, "settle_s", settle_s, "must be within [0, 60] s");
  check(prior_view_range_mm > 0.0, "prior_view_range_mm", prior_view_range_mm, "must be > 0");
  check(prior_view_range_deg > 0.0 && prior_view_range_deg <= 180.0, "prior_view_range_deg",
        prior_view_range_deg, "must be in (0, 180]");
  check(prior_grab_range_mm > 0.0, "prior_grab_range_mm", prior_grab_range_mm, "must be > 0");
  check(prior_grab_range_deg > 0.0 && prior_grab_range_deg <= 180.0, "prior_grab_range_deg",
        prior_grab_range_deg, "must be in (0, 180]");
  return problems;
}

std::string ToString(MapBuildSessionStatus status) {
  switch (status) {
    case MapBuildSessionStatus::kOk:
      return "ok";
    case MapBuildSessionStatus::kNothingAtStart:
      return "object or markers not seen at the start pose";
    case MapBuildSessionStatus::kPlanFailed:
      return "no map views";
    case MapBuildSessionStatus::kBuildFailed:
      return "map not built";
    case MapBuildSessionStatus::kCancelled:
      return "cancelled";
    case MapBuildSessionStatus::kRobotFailed:
      return "robot failure";
    case MapBuildSessionStatus::kCameraFailed:
      return "camera failure";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------
// Planning.

MapViewPlan PlanMapViews(const MapPlanInput& input, const MapViewPlanOptions& options) {
  MapViewPlan plan;
  if (const auto problems = options.Validate(); !problems.empty()) {
    plan.message = "invalid map view plan options: " + Join(problems, "; ");
    return plan;
  }
  const Pose x = Bare(input.flange_from_camera);
  const Pose x_inv = x.inverse();
  const Pose base_from_camera0 = Bare(input.base_from_flange_start) * x;
  const Pose base_from_object = base_from_camera0 * Bare(input.camera_from_object_start);
  const Eigen::Vector3d origin = base_from_object.translation();
  const Eigen::Vector3d to_camera0 = (base_from_camera0.translation() - origin).normalized();
  // The object keeps its place in the image (its direction in the camera frame), at the
  // planned distance: where the start view (aimed by the technician) has it.
  const Eigen::Vector3d object_direction =
      input.camera_from_object_start.translation().normalized();
  Eigen::Vector3d e1 = to_camera0.unitOrthogonal();
  const Eigen::Vector3d e2 = to_camera0.cross(e1);
  const bool start_wrist_positive = std::sin(input.joints_start[4]) >= 0.0;

  struct MapMarker {
    MarkerKey key;
    Pose base_from_marker;
    std::vector<Eigen::Vector3d> points;  // centre and layout points, marker frame
  };
  std::vector<MapMarker> map_markers;
  for (const markers::MarkerPose3d& m : input.markers_start) {
    MapMarker mm{KeyOf(m), base_from_camera0 * Bare(m.camera_from_marker), {}};
    mm.points.push_back(Eigen::Vector3d::Zero());
    for (const markers::MarkerLayout& layout : input.layouts) {
      if (layout.type != m.type || layout.id != m.id) continue;
      for (const markers::LayoutPoint& p : layout.points) {
        mm.points.emplace_back(p.position_m.x(), p.position_m.y(), 0.0);
      }
    }
    map_markers.push_back(std::move(mm));
  }
  std::vector<Eigen::Vector3d> object_points = input.object_points_m;
  object_points.push_back(Eigen::Vector3d::Zero());

  struct Candidate {
    PlannedMapView view;
    Eigen::Vector3d direction;  // object to camera, base frame
  };
  std::vector<Candidate> feasible;
  std::map<std::string, int> rejected_by;
  const auto reject = [&](int index, const std::string& kind, const std::string& why) {
    ++rejected_by[kind];
    if (plan.rejected_candidates.size() < kMaxListedRejections) {
      plan.rejected_candidates.push_back("candidate " + std::to_string(index) + ": " + why);
    }
  };
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double max_tilt = RadFromDeg(options.max_tilt_deg);
  const double max_roll = RadFromDeg(options.max_roll_deg);
  const double distance = MFromMm(options.distance_mm);
  const double margin = options.image_margin_px;
  const double facing_cos = std::cos(RadFromDeg(kMarkerFacingDeg));
  for (int index = 0; index <= options.candidates; ++index) {
    // Candidate 0 is the start direction; the others are spread evenly over the cap of
    // directions within max_tilt (area-uniform), turned about the line of sight.
    double tilt = 0.0, azimuth = 0.0, roll = 0.0;
    if (index > 0) {
      tilt = std::acos(1.0 - unit(rng) * (1.0 - std::cos(max_tilt)));
      azimuth = (2.0 * unit(rng) - 1.0) * kPi;
      roll = (2.0 * unit(rng) - 1.0) * max_roll;
    }
    const Eigen::Vector3d axis = std::cos(azimuth) * e1 + std::sin(azimuth) * e2;
    const Eigen::Matrix3d tilt_r = Eigen::AngleAxisd(tilt, axis).toRotationMatrix();
    const Eigen::Vector3d direction = tilt_r * to_camera0;
    const Eigen::Matrix3d r_camera = Eigen::AngleAxisd(roll, direction).toRotationMatrix() *
                                     tilt_r * base_from_camera0.rotation();
    const Eigen::Vector3d camera_centre = origin - r_camera * (distance * object_direction);
    const Pose base_from_camera(r_camera, camera_centre);
    const Pose camera_from_base = base_from_camera.inverse();
    const Pose camera_from_object = camera_from_base * base_from_object;
    const std::string where = "tilt " + Deg(tilt) + " deg, azimuth " + Deg(azimuth, 0) +
                              " deg, roll " + Deg(roll) + " deg";

    // Depth of field and the object inside both images.
    bool ok = true;
    for (const Eigen::Vector3d& p : object_points) {
      const Eigen::Vector3d q = camera_from_object * p;
      if (MmFromM(q.z()) < options.min_depth_mm || MmFromM(q.z()) > options.max_depth_mm) {
        reject(index, "depth",
               where + ": an object point " + Fixed(MmFromM(q.z()), 0) +
                   " mm from the camera, outside the depth of field " +
                   Fixed(options.min_depth_mm, 0) + "-" + Fixed(options.max_depth_mm, 0) + " mm");
        ok = false;
        break;
      }
      if (!InBothImages(input.rig, q, margin)) {
        reject(index, "object", where + ": the object leaves an image");
        ok = false;
        break;
      }
    }
    if (!ok) continue;
    // Markers inside both images, facing the camera.
    int markers_in_view = 0;
    for (const MapMarker& m : map_markers) {
      const Pose camera_from_marker = camera_from_base * m.base_from_marker;
      const Eigen::Vector3d centre = camera_from_marker.translation();
      const Eigen::Vector3d normal = camera_from_marker.rotation().col(2);
      if (normal.dot(-centre.normalized()) < facing_cos) continue;
      bool inside = true;
      for (const Eigen::Vector3d& p : m.points) {
        if (!InBothImages(input.rig, camera_from_marker * p, margin)) {
          inside = false;
          break;
        }
      }
      markers_in_view += inside ? 1 : 0;
    }
    if (markers_in_view < options.min_markers_in_view) {
      reject(index, "markers",
             where + ": " + std::to_string(markers_in_view) + " markers inside both images (need " +
                 std::to_string(options.min_markers_in_view) + ")");
      continue;
    }
    // Reachable, nearest the start joints, without a wrist flip.
    const Pose base_from_flange =
        (base_from_camera * x_inv).WithFrames(Frame::Base(), Frame::Flange());
    const robot::NearestIkResult ik =
        input.kinematics.NearestSolution(base_from_flange, input.joints_start);
    if (ik.status != robot::IkStatus::kSolved) {
      reject(index, "unreachable", where + ": not reachable (" + ik.message + ")");
      continue;
    }
    if ((std::sin(ik.solution.joints[4]) >= 0.0) != start_wrist_positive ||
        ik.solution.wrist_singular) {
      reject(index, "wrist", where + ": only reachable with the wrist flipped or singular");
      continue;
    }
    Candidate c;
    c.view.base_from_flange = base_from_flange;
    c.view.camera_from_object = camera_from_object.WithFrames(Frame::Camera(), Frame::Object());
    c.view.markers_expected = markers_in_view;
    c.view.tilt_deg = DegFromRad(tilt);
    c.direction = direction;
    feasible.push_back(std::move(c));
  }

  // Farthest-point selection over the viewing directions, from the one nearest the start's.
  std::vector<std::size_t> chosen;
  const auto angle = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::atan2(a.cross(b).norm(), a.dot(b));
  };
  if (!feasible.empty()) {
    std::size_t first = 0;
    for (std::size_t i = 1; i < feasible.size(); ++i) {
      if (feasible[i].view.tilt_deg < feasible[first].view.tilt_deg) first = i;
    }
    std::vector<double> nearest(feasible.size(), std::numeric_limits<double>::infinity());
    std::size_t next = first;
    const double min_separation = RadFromDeg(options.min_separation_deg);
    while (static_cast<int>(chosen.size()) < options.views) {
      chosen.push_back(next);
      double farthest = -1.0;
      for (std::size_t i = 0; i < feasible.size(); ++i) {
        nearest[i] = std::min(nearest[i], angle(feasible[i].direction, feasible[next].direction));
      }
      std::size_t best = next;
      for (std::size_t i = 0; i < feasible.size(); ++i) {
        if (nearest[i] > farthest) {
          farthest = nearest[i];
          best = i;
        }
      }
      if (farthest < min_separation || farthest <= 0.0) break;
      next = best;
    }
  }
  std::ostringstream counts;
  bool first_count = true;
  for (const auto& [kind, count] : rejected_by) {
    counts << (first_count ? "" : ", ") << count << " " << kind;
    first_count = false;
  }
  const std::string rejected_text =
      rejected_by.empty() ? "" : " (candidates rejected: " + counts.str() + ")";
  if (static_cast<int>(chosen.size()) < options.views) {
    plan.message = "only " + std::to_string(chosen.size()) + " of " +
                   std::to_string(options.views) + " views found with directions at least " +
                   Fixed(options.min_separation_deg, 1) + " deg apart among " +
                   std::to_string(feasible.size()) + " usable candidates" + rejected_text +
                   ". Bring the cameras closer to the middle of the markers, place the markers "
                   "nearer the object, or allow a larger tilt.";
    return plan;
  }
  // Driving order: nearest viewing direction next, from the start's.
  std::vector<bool> used(chosen.size(), false);
  Eigen::Vector3d current = to_camera0;
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    std::size_t best = 0;
    double best_angle = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < chosen.size(); ++j) {
      if (used[j]) continue;
      const double a = angle(current, feasible[chosen[j]].direction);
      if (a < best_angle) {
        best_angle = a;
        best = j;
      }
    }
    used[best] = true;
    current = feasible[chosen[best]].direction;
    plan.views.push_back(feasible[chosen[best]].view);
  }
  double smallest = std::numeric_limits<double>::infinity(), largest_tilt = 0.0;
  for (std::size_t a = 0; a < chosen.size(); ++a) {
    largest_tilt = std::max(largest_tilt, feasible[chosen[a]].view.tilt_deg);
    for (std::size_t b = a + 1; b < chosen.size(); ++b) {
      smallest =
          std::min(smallest, angle(feasible[chosen[a]].direction, feasible[chosen[b]].direction));
    }
  }
  plan.ok = true;
  plan.message = "planned " + std::to_string(plan.views.size()) + " views at " +
                 Fixed(options.distance_mm, 0) + " mm, tilted up to " + Fixed(largest_tilt, 1) +
                 " deg, directions at least " + Deg(smallest) + " deg apart, from " +
                 std::to_string(feasible.size()) + " usable of " +
                 std::to_string(options.candidates + 1) + " candidates" + rejected_text;
  return plan;
}

// ---------------------------------------------------------------------------------------------
// The session.

MapBuildSession::MapBuildSession(StereoRig rig,
                                 std::shared_ptr<const markers::MarkerDetector> marker_detector,
                                 std::shared_ptr<const detection::ObjectDetector> object,
                                 MapTarget target, MapBuildSessionOptions options)
    : rig_(std::move(rig)),
      marker_detector_(std::move(marker_detector)),
      object_(std::move(object)),
      target_(std::move(target)),
      options_(std::move(options)) {
  std::vector<std::string> problems = options_.Validate();
  if (!marker_detector_) problems.push_back("marker detector: missing");
  if (target_.kind == mapping::MapKind::kMarkerToObject) {
    if (!object_) problems.push_back("object detector: an M2O map needs the object's detector");
    if (target_.reference_marker || !target_.virtual_frame_markers.empty()) {
      problems.push_back("target: a reference marker or virtual frame is only for an M2M map");
    }
  } else {
    if (!target_.reference_marker && target_.virtual_frame_markers.empty()) {
      problems.push_back(
          "target: an M2M map needs a reference marker or the markers of a virtual frame");
    }
    if (target_.reference_marker && !target_.virtual_frame_markers.empty()) {
      problems.push_back("target: either a reference marker or a virtual frame, not both");
    }
  }
  if (marker_detector_) {
    const auto check_type = [&](const MarkerKey& key) {
      if (key.type != marker_detector_->type()) {
        problems.push_back("target: marker " + key.ToString() + " is not of the detector's type " +
                           std::string(markers::MarkerTypeName(marker_detector_->type())));
      }
    };
    for (const MarkerKey& key : target_.markers) check_type(key);
    for (const MarkerKey& key : target_.virtual_frame_markers) check_type(key);
    if (target_.reference_marker) check_type(*target_.reference_marker);
  }
  ThrowIfProblems("map build session", problems);
}

namespace {

// One grab with an optional prior for the object search.
mapping::GrabObservation ObserveGrab(const FramePair& frames, const StereoRig& rig,
                                     const markers::MarkerDetector& markers_detector,
                                     const detection::ObjectDetector* object,
                                     const MapTarget& target, const MapBuildSessionOptions& options,
                                     const std::optional<detection::PosePrior>& prior) {
  mapping::GrabObservation grab;
  if (target.kind == mapping::MapKind::kMarkerToObject && object != nullptr) {
    detection::StereoDetectionOptions detect = options.detection;
    if (prior) detect.prior = prior;
    grab.object = object->Detect(frames, detect);
    // A prior that was too tight (the robot moved more than predicted): the whole image.
    if (!grab.object && prior && !options.detection.prior) {
      grab.object = object->Detect(frames, options.detection);
    }
  }
  grab.markers = markers::DetectStereo(markers_detector, frames, rig, options.marker_pose);
  KeepMapMarkers(target, grab.markers);
  return grab;
}

}  // namespace

mapping::GrabObservation MapBuildSession::Observe(const FramePair& frames) const {
  return ObserveGrab(frames, rig_, *marker_detector_, object_.get(), target_, options_,
                     std::nullopt);
}

namespace {

// The evidence of a view from its first grab: contours at the detected pose, marker centres,
// scores.
void FillEvidence(const StereoRig& rig, const detection::ObjectDetector* object,
                  const mapping::ViewObservation& view, ViewEvidence& evidence) {
  evidence.left = {};
  evidence.right = {};
  evidence.score_left.reset();
  evidence.score_right.reset();
  evidence.markers_seen = 0;
  if (view.grabs.empty()) return;
  const mapping::GrabObservation& grab = view.grabs.front();
  const Pose right_from_left = Bare(rig.right_from_left());
  if (grab.object) {
    const Pose left_from_object = Bare(grab.object->camera_from_object);
    if (object != nullptr) {
      for (const detection::ContourPolyline& c :
           object->projector().Project(rig.left(), left_from_object)) {
        evidence.left.contours_px.push_back(c.points_px);
      }
      for (const detection::ContourPolyline& c :
           object->projector().Project(rig.right(), right_from_left * left_from_object)) {
        evidence.right.contours_px.push_back(c.points_px);
      }
    }
    if (grab.object->left) evidence.score_left = grab.object->left->score;
    if (grab.object->right) evidence.score_right = grab.object->right->score;
  }
  for (const markers::MarkerPose3d& m : grab.markers.markers) {
    ++evidence.markers_seen;
    const Eigen::Vector3d centre = m.camera_from_marker.translation();
    if (const auto l = rig.left().Project(centre)) {
      evidence.left.marker_centres_px.emplace_back(KeyOf(m), *l);
    }
    if (const auto r = rig.right().Project(right_from_left * centre)) {
      evidence.right.marker_centres_px.emplace_back(KeyOf(m), *r);
    }
  }
}

std::string PlanStartMessage(const MapTarget& target, bool object_seen, int markers_seen,
                             int markers_needed) {
  std::ostringstream m;
  if (target.kind == mapping::MapKind::kMarkerToObject && !object_seen) {
    m << "the object was not found from the start pose";
  } else if (target.kind == mapping::MapKind::kMarkerToMarker && !object_seen) {
    m << "the marker(s) standing for the object were not seen in both images from the start pose";
  } else {
    m << "only " << markers_seen << " map markers were seen in both images from the start pose";
  }
  m << " (need the object and at least " << markers_needed
    << " markers). Move the robot so that both cameras see the object and the markers around it, "
       "then start again.";
  return m.str();
}

}  // namespace

MapBuildSessionResult MapBuildSession::RunLive(robot::Robot& robot, CameraPair& cameras,
                                               const MapRobotSetup& setup,
                                               const CancellationToken& cancel,
                                               ProgressSink& progress) {
  Require(static_cast<bool>(setup.wait), "map build session needs a wait function");
  if (cameras.Width() != rig_.left().width() || cameras.Height() != rig_.left().height()) {
    ThrowBadInput("the cameras deliver " + std::to_string(cameras.Width()) + " x " +
                  std::to_string(cameras.Height()) + " images, but the stereo calibration is for " +
                  std::to_string(rig_.left().width()) + " x " +
                  std::to_string(rig_.left().height()) +
                  "; calibrate the stereo pair at this resolution first");
  }
  const Clock::time_point started = Clock::now();
  MapBuildSessionResult result;
  result.target = target_;
  int views_done = 0;
  const auto finish = [&](MapBuildSessionStatus status, const std::string& message) {
    result.status = status;
    result.message = message;
    result.seconds = Seconds(started);
    LogInfo("workflows", "map build session: " + ToString(status) + ": " + message);
    return result;
  };
  const auto stopped = [&](MapBuildSessionStatus status, const std::string& message) {
    robot.Stop();
    result.input = {};
    result.build = {};
    result.evidence.clear();
    result.verdict = Verdict();
    return finish(status, message);
  };
  const auto cancelled = [&]() {
    return stopped(MapBuildSessionStatus::kCancelled,
                   "cancelled after " + std::to_string(views_done) +
                       " views; the robot was stopped and no map was built");
  };
  const Pose x = Bare(setup.flange_from_camera);
  try {
    if (cancel.IsCancelled()) return cancelled();
    // 1. What the cameras see from the start pose.
    progress.Report(0.0, "looking at the object and the markers from the start pose");
    const FramePair start_frames = cameras.Grab();
    const mapping::GrabObservation start = ObserveGrab(
        start_frames, rig_, *marker_detector_, object_.get(), target_, options_, std::nullopt);
    if (cancel.IsCancelled()) return cancelled();
    std::optional<Pose> camera_from_object_start;
    if (target_.kind == mapping::MapKind::kMarkerToObject) {
      if (start.object) camera_from_object_start = Bare(start.object->camera_from_object);
    } else {
      camera_from_object_start = MarkerObjectFrame(target_, start.markers.markers);
    }
    const int markers_start = static_cast<int>(start.markers.markers.size());
    if (!camera_from_object_start || markers_start < options_.plan.min_markers_in_view) {
      return finish(MapBuildSessionStatus::kNothingAtStart,
                    PlanStartMessage(target_, camera_from_object_start.has_value(), markers_start,
                                     options_.plan.min_markers_in_view));
    }
    // 2. Plan.
    progress.Report(0.02, "planning the views");
    MapPlanInput plan_input;
    plan_input.base_from_flange_start = robot.BaseFromFlange();
    plan_input.joints_start = robot.Joints();
    plan_input.flange_from_camera = setup.flange_from_camera;
    plan_input.camera_from_object_start = *camera_from_object_start;
    plan_input.markers_start = start.markers.markers;
    for (const markers::MarkerPose3d& m : start.markers.markers) {
      plan_input.layouts.push_back(marker_detector_->Layout(m.id));
    }
    plan_input.rig = rig_;
    plan_input.kinematics = setup.kinematics;
    if (target_.kind == mapping::MapKind::kMarkerToObject && object_) {
      const Eigen::Vector3d lo = object_->model().mesh.BoundsMin();
      const Eigen::Vector3d hi = object_->model().mesh.BoundsMax();
      for (int corner = 0; corner < 8; ++corner) {
        plan_input.object_points_m.emplace_back(corner & 1 ? hi.x() : lo.x(),
                                                corner & 2 ? hi.y() : lo.y(),
                                                corner & 4 ? hi.z() : lo.z());
      }
    }
    result.plan = PlanMapViews(plan_input, options_.plan);
    if (!result.plan.ok) return finish(MapBuildSessionStatus::kPlanFailed, result.plan.message);

    // 3. Drive, settle, grab K pairs, observe.
    Pose base_from_object = Bare(plan_input.base_from_flange_start) * x * *camera_from_object_start;
    std::vector<mapping::ViewObservation> views;
    std::vector<ViewEvidence> evidence;
    std::vector<std::string> skipped;
    const int n = static_cast<int>(result.plan.views.size());
    const int k_grabs = options_.grabs_per_view;
    for (int j = 0; j < n; ++j) {
      if (cancel.IsCancelled()) return cancelled();
      const std::string name = ViewName(static_cast<std::size_t>(j));
      progress.Report(0.05 + 0.85 * j / n, "moving to " + name + " of " + std::to_string(n));
      const robot::MoveResult move = robot.MoveL(result.plan.views[j].base_from_flange);
      if (move.status == robot::MoveStatus::kRefusedUnsafe ||
          move.status == robot::MoveStatus::kRefusedNotReady) {
        return stopped(MapBuildSessionStatus::kRobotFailed,
                       "the robot refused the move to " + name + ": " + move.message +
                           "; the robot was stopped and no map was built");
      }
      if (!move.Moved() && move.status != robot::MoveStatus::kIgnoredTooSmall) {
        skipped.push_back(name + ": " + move.message);
        continue;
      }
      setup.wait(options_.settle_s);
      if (cancel.IsCancelled()) return cancelled();
      const Pose base_from_flange = robot.BaseFromFlange();
      const Pose camera_from_base = (Bare(base_from_flange) * x).inverse();
      std::optional<detection::PosePrior> prior;
      if (options_.use_prior && !options_.detection.prior) {
        prior = detection::PosePrior{camera_from_base * base_from_object,
                                     MFromMm(options_.prior_view_range_mm),
                                     options_.prior_view_range_deg};
      }
      mapping::ViewObservation view;
      ViewEvidence ev;
      ev.base_from_flange = base_from_flange;
      for (int g = 0; g < k_grabs; ++g) {
        if (cancel.IsCancelled()) return cancelled();
        progress.Report(
            0.05 + 0.85 * (j + static_cast<double>(g) / k_grabs) / n,
            name + ": grab " + std::to_string(g + 1) + " of " + std::to_string(k_grabs));
        FramePair frames = cameras.Grab();
        mapping::GrabObservation grab =
            ObserveGrab(frames, rig_, *marker_detector_, object_.get(), target_, options_, prior);
        if (grab.object && options_.use_prior && !options_.detection.prior) {
          prior = detection::PosePrior{Bare(grab.object->camera_from_object),
                                       MFromMm(options_.prior_grab_range_mm),
                                       options_.prior_grab_range_deg};
        }
        if (g == 0 && options_.keep_images) ev.images = std::move(frames);
        view.grabs.push_back(std::move(grab));
      }
      // The object's place for the next view's prediction: this view's first detection.
      for (const mapping::GrabObservation& grab : view.grabs) {
        std::optional<Pose> seen;
        if (grab.object) {
          seen = Bare(grab.object->camera_from_object);
        } else if (target_.kind == mapping::MapKind::kMarkerToMarker) {
          seen = MarkerObjectFrame(target_, grab.markers.markers);
        }
        if (seen) {
          base_from_object = camera_from_base.inverse() * *seen;
          break;
        }
      }
      views.push_back(std::move(view));
      evidence.push_back(std::move(ev));
      ++views_done;
    }
    if (cancel.IsCancelled()) return cancelled();
    // 4. Build.
    SubProgress build_progress(progress, 0.9, 1.0);
    MapBuildSessionResult built =
        Solve(std::move(views), std::move(evidence), cancel, build_progress);
    if (built.status == MapBuildSessionStatus::kCancelled) return cancelled();
    built.plan = std::move(result.plan);
    result = std::move(built);
    std::string message = std::to_string(views_done) + " of " + std::to_string(n) +
                          " planned views visited, " + std::to_string(k_grabs) + " grabs each; " +
                          result.message;
    if (!skipped.empty()) message += "; skipped: " + Join(skipped, "; ");
    return finish(result.status, message);
  } catch (const Cancelled&) {
    return cancelled();
  } catch (const EnvironmentError& e) {
    if (e.kind() == EnvironmentKind::kCamera) {
      return stopped(MapBuildSessionStatus::kCameraFailed,
                     std::string("the cameras failed: ") + e.what() +
                         "; the robot was stopped and no map was built. Check the camera "
                         "connection and start again.");
    }
    if (e.kind() == EnvironmentKind::kRobot) {
      return stopped(MapBuildSessionStatus::kRobotFailed,
                     std::string("the robot failed: ") + e.what() +
                         "; the robot was stopped and no map was built");
    }
    robot.Stop();
    throw;
  }
}

MapBuildSessionResult MapBuildSession::RunCapture(const std::filesystem::path& directory,
                                                  const CancellationToken& cancel,
                                                  ProgressSink& progress) {
  const Clock::time_point started = Clock::now();
  const calibration::CaptureManifest manifest = calibration::LoadCaptureManifest(directory);
  const std::string manifest_file = (directory / calibration::kCaptureManifestName).string();
  if (manifest.kind != calibration::CaptureKind::kMap) {
    ThrowBadInput(manifest_file + ": kind: expected \"map\" (views of K pairs each), got \"" +
                  calibration::ToString(manifest.kind) + "\"");
  }
  const ImageFileSize size =
      calibration::CheckCaptureImageSizes(directory, manifest, calibration::CaptureCameras::kBoth);
  if (size.width != rig_.left().width() || size.height != rig_.left().height()) {
    ThrowBadInput((directory / manifest.views[0].left).string() + ": image is " +
                  std::to_string(size.width) + " x " + std::to_string(size.height) +
                  ", but the stereo calibration is for " + std::to_string(rig_.left().width()) +
                  " x " + std::to_string(rig_.left().height()) +
                  " images; use the stereo calibration of the cameras that took this capture");
  }
  MapBuildSessionResult cancelled_result;
  cancelled_result.target = target_;
  cancelled_result.status = MapBuildSessionStatus::kCancelled;
  cancelled_result.message = "cancelled; no map was built";
  std::vector<mapping::ViewObservation> views;
  std::vector<ViewEvidence> evidence;
  int total = 0;
  for (const calibration::CaptureView& v : manifest.views) {
    total += static_cast<int>(std::max<std::size_t>(1, v.pairs.size()));
  }
  int done = 0;
  for (std::size_t j = 0; j < manifest.views.size(); ++j) {
    const calibration::CaptureView& v = manifest.views[j];
    std::vector<calibration::CapturePair> pairs = v.pairs;
    if (pairs.empty()) pairs.push_back({v.left, v.right});
    mapping::ViewObservation view;
    ViewEvidence ev;
    ev.base_from_flange = v.base_from_flange;
    ev.left_file = directory / pairs.front().left;
    ev.right_file = directory / pairs.front().right;
    // The view's first pair is searched in the whole image (the capture has no hand-eye to
    // predict the object through the robot poses), the others near the first detection.
    std::optional<detection::PosePrior> prior;
    for (std::size_t g = 0; g < pairs.size(); ++g) {
      if (cancel.IsCancelled()) {
        cancelled_result.seconds = Seconds(started);
        return cancelled_result;
      }
      progress.Report(
          0.9 * done / std::max(1, total),
          ViewName(j) + ": pair " + std::to_string(g + 1) + " of " + std::to_string(pairs.size()));
      FramePair frames;
      frames.left = LoadGreyImage(directory / pairs[g].left);
      frames.right = LoadGreyImage(directory / pairs[g].right);
      mapping::GrabObservation grab =
          ObserveGrab(frames, rig_, *marker_detector_, object_.get(), target_, options_, prior);
      if (grab.object && options_.use_prior && !options_.detection.prior) {
        prior = detection::PosePrior{Bare(grab.object->camera_from_object),
                                     MFromMm(options_.prior_grab_range_mm),
                                     options_.prior_grab_range_deg};
      }
      if (g == 0 && options_.keep_images) ev.images = std::move(frames);
      view.grabs.push_back(std::move(grab));
      ++done;
    }
    views.push_back(std::move(view));
    evidence.push_back(std::move(ev));
  }
  SubProgress build_progress(progress, 0.9, 1.0);
  MapBuildSessionResult result =
      Solve(std::move(views), std::move(evidence), cancel, build_progress);
  result.message = std::to_string(manifest.views.size()) + " views of " + directory.string() +
                   "; " + result.message;
  result.seconds = Seconds(started);
  return result;
}

MapBuildSessionResult MapBuildSession::Solve(std::vector<mapping::ViewObservation> views,
                                             std::vector<ViewEvidence> evidence,
                                             const CancellationToken& cancel,
                                             ProgressSink& progress) {
  const Clock::time_point started = Clock::now();
  MapBuildSessionResult result;
  result.target = target_;
  if (!evidence.empty() && evidence.size() != views.size()) {
    ThrowBadInput("map build: evidence for " + std::to_string(evidence.size()) +
                  " views handed in with " + std::to_string(views.size()) +
                  " views; give one per view or none");
  }
  if (cancel.IsCancelled()) {
    result.status = MapBuildSessionStatus::kCancelled;
    result.message = "cancelled; no map was built";
    return result;
  }
  progress.Report(0.0, "building the map");
  mapping::MapBuildInput& input = result.input;
  input.kind = target_.kind;
  input.reference_marker = target_.reference_marker;
  input.virtual_frame_markers = target_.virtual_frame_markers;
  input.rig = rig_;
  std::set<MarkerKey> seen;
  for (mapping::ViewObservation& view : views) {
    for (mapping::GrabObservation& grab : view.grabs) {
      KeepMapMarkers(target_, grab.markers);
      if (target_.kind == mapping::MapKind::kMarkerToMarker) grab.object.reset();
      for (const markers::MarkerPose3d& m : grab.markers.markers) seen.insert(KeyOf(m));
    }
  }
  for (const MarkerKey& key : seen) {
    if (key.type == marker_detector_->type())
      input.layouts.push_back(marker_detector_->Layout(key.id));
  }
  input.views = std::move(views);
  evidence.resize(input.views.size());
  for (std::size_t j = 0; j < input.views.size(); ++j) {
    FillEvidence(rig_, object_.get(), input.views[j], evidence[j]);
  }
  result.evidence = std::move(evidence);
  result.build = mapping::BuildMap(input, {}, options_.build);
  progress.Report(1.0, "map built");
  result.status =
      result.build.IsUsable() ? MapBuildSessionStatus::kOk : MapBuildSessionStatus::kBuildFailed;
  result.message = result.build.message;
  result.verdict = JudgeMap(result);
  result.seconds = Seconds(started);
  return result;
}

MapBuildSessionResult MapBuildSession::Rebuild(
    const MapBuildSessionResult& result, const std::vector<mapping::ViewVerdict>& verdicts) const {
  if (verdicts.size() != result.input.views.size()) {
    ThrowBadInput("map rebuild: " + std::to_string(verdicts.size()) + " decisions for " +
                  std::to_string(result.input.views.size()) +
                  " views; give one decision per view (follow the proposal, accept or reject)");
  }
  const Clock::time_point started = Clock::now();
  MapBuildSessionResult out = result;
  out.build = mapping::BuildMap(out.input, verdicts, options_.build);
  out.status =
      out.build.IsUsable() ? MapBuildSessionStatus::kOk : MapBuildSessionStatus::kBuildFailed;
  int overridden = 0;
  for (const mapping::ViewVerdict& v : verdicts) {
    overridden += v.decision == mapping::ViewDecision::kFollowProposal ? 0 : 1;
  }
  out.message =
      out.build.message + "; " + std::to_string(overridden) + " views decided by the technician";
  out.verdict = JudgeMap(out);
  out.seconds = result.seconds + Seconds(started);
  return out;
}

// ---------------------------------------------------------------------------------------------
// The verdict and the report.

Verdict JudgeMap(const MapBuildSessionResult& r) {
  Verdict verdict;
  const mapping::MapBuildResult& b = r.build;
  if (r.status != MapBuildSessionStatus::kOk || !b.IsUsable()) {
    verdict.Add({VerdictLevel::kNotGoodEnough, "map.build", "engine/mapping/map_build.h", 0.0, 0.0,
                 "",
                 "No map was built (" + ToString(r.status) +
                     "): " + (r.message.empty() ? b.message : r.message)});
    return verdict;
  }
  int accepted = 0;
  std::vector<std::string> rejected;
  for (std::size_t j = 0; j < b.views.size(); ++j) {
    const mapping::ViewRecord& v = b.views[j];
    if (v.accepted) {
      ++accepted;
      continue;
    }
    std::string why = v.verdict.decision == mapping::ViewDecision::kReject
                          ? "rejected by the technician" +
                                (v.verdict.note.empty() ? "" : " (" + v.verdict.note + ")")
                          : "";
    if (why.empty()) {
      std::vector<std::string> rules;
      for (const mapping::ViewReason& reason : v.proposal.reasons) rules.push_back(reason.rule);
      why = rules.empty() ? "rejected" : Join(rules, ", ");
    }
    rejected.push_back(ViewName(j) + ": " + why);
  }
  const int total = static_cast<int>(b.views.size());
  const std::string views_source =
      "thesis 5.6 (10 views); MapBuildSession good views " + std::to_string(kGoodViews);
  if (accepted < kGoodViews) {
    verdict.Add({VerdictLevel::kUsable, "map.accepted_views", views_source, double(accepted),
                 double(kGoodViews), "views",
                 std::to_string(accepted) + " of " + std::to_string(total) + " views accepted; " +
                     std::to_string(kGoodViews) + " or more give reliable relations. Add views."});
  } else {
    verdict.Add(
        {VerdictLevel::kGood, "map.accepted_views", views_source, double(accepted),
         double(kGoodViews), "views",
         std::to_string(accepted) + " of " + std::to_string(total) + " views accepted: enough."});
  }
  if (!rejected.empty()) {
    const double fraction = total > 0 ? double(rejected.size()) / total : 0.0;
    const bool many = fraction > kMaxRejectedFraction;
    verdict.Add({many ? VerdictLevel::kUsable : VerdictLevel::kGood, "map.rejected_views",
                 "issue 14 (at most one good view in 10 rejected)", double(rejected.size()),
                 std::floor(kMaxRejectedFraction * total), "views",
                 std::to_string(rejected.size()) + " views rejected (" + Join(rejected, "; ") +
                     ")" +
                     (many ? ": more than " + Fixed(100.0 * kMaxRejectedFraction, 0) +
                                 " % of the views. Check the illumination and the object "
                                 "detection, and whether a marker was moved."
                           : ".")});
  }
  // The largest per-view spread of the map's relations (Eq. 51 about Eq. 52 / joint).
  double spread_mm = 0.0, spread_deg = 0.0;
  std::string spread_marker;
  for (const mapping::MarkerRelation& rel : b.map.relations) {
    if (MmFromM(rel.spread_translation_m) >= spread_mm) {
      spread_mm = MmFromM(rel.spread_translation_m);
      spread_marker = rel.marker.ToString();
    }
    spread_deg = std::max(spread_deg, DegFromRad(rel.spread_rotation_rad));
  }
  const std::string spread_source =
      "thesis Eq. 51-52 (per-view relations about the map's); limit " +
      Fixed(kMaxRelationSpreadMm, 2) + " mm";
  if (spread_mm > kMaxRelationSpreadMm) {
    verdict.Add({VerdictLevel::kUsable, "map.relation_spread_mm", spread_source, spread_mm,
                 kMaxRelationSpreadMm, "mm",
                 "The views disagree on marker " + spread_marker + "'s relation by " +
                     Fixed(spread_mm, 3) + " mm RMS (expected at most " +
                     Fixed(kMaxRelationSpreadMm, 2) +
                     " mm): check that the markers and the object did not move while the map "
                     "was built, and the object detection's evidence per view."});
  } else {
    verdict.Add({VerdictLevel::kGood, "map.relation_spread_mm", spread_source, spread_mm,
                 kMaxRelationSpreadMm, "mm",
                 "The views agree on every relation within " + Fixed(spread_mm, 3) + " mm / " +
                     Fixed(spread_deg, 3) + " deg RMS: good."});
  }
  if (!b.joint.empty()) {
    const Consistency mean = ConsistencyOf(b, b.view_mean);
    const Consistency joint = ConsistencyOf(b, b.joint);
    const double limit =
        std::max(kJointVsMeanFactor * mean.rms_mm, mean.rms_mm + kJointVsMeanFloorMm);
    const std::string source =
        "issue 14 (the joint estimate no worse than the Eq. 52 mean): object pose through "
        "each relation vs each accepted view's, RMS; limit " +
        Fixed(kJointVsMeanFactor, 1) + " x the Eq. 52 mean's (which minimises it)";
    const std::string found = "Object through the relations vs each view's: joint " +
                              Fixed(joint.rms_mm, 3) + " mm / " + Deg(joint.rms_rad, 3) +
                              " deg RMS, Eq. 52 mean " + Fixed(mean.rms_mm, 3) + " mm / " +
                              Deg(mean.rms_rad, 3) + " deg";
    if (joint.rms_mm > limit) {
      const bool in_map = b.map.method == mapping::RelationMethod::kJoint;
      verdict.Add({in_map ? VerdictLevel::kUsable : VerdictLevel::kGood, "map.joint_vs_mean",
                   source, joint.rms_mm, limit, "mm",
                   found + ": the joint estimate explains the views worse than the Eq. 52 mean." +
                       (in_map ? " Build the map with the Eq. 52 relations (map_method "
                                 "view-mean) or check the views' evidence."
                               : "")});
    } else {
      verdict.Add({VerdictLevel::kGood, "map.joint_vs_mean", source, joint.rms_mm, limit, "mm",
                   found + ": the joint estimate is no worse."});
    }
  } else {
    verdict.Add({VerdictLevel::kGood, "map.joint_vs_mean", "issue 14", 0.0, 0.0, "",
                 "No joint estimate (" + b.joint_report + "); the map holds the Eq. 52 mean."});
  }
  if (!b.unmapped.empty()) {
    verdict.Add({VerdictLevel::kUsable, "map.unmapped_markers",
                 "MapBuildOptions::min_views_per_marker", double(b.unmapped.size()), 0.0, "markers",
                 "Markers without a relation: " + Join(b.unmapped, "; ") +
                     ". Add views that show them with the object."});
  }
  return verdict;
}

std::string MapBuildSessionResult::Report() const {
  std::ostringstream out;
  int grabs = 0;
  for (const mapping::ViewObservation& v : input.views) grabs += static_cast<int>(v.grabs.size());
  out << "Marker map (" << mapping::ToString(target.kind);
  if (target.reference_marker) out << ", object = marker " << target.reference_marker->ToString();
  if (!target.virtual_frame_markers.empty()) {
    std::vector<std::string> keys;
    for (const MarkerKey& k : target.virtual_frame_markers) keys.push_back(k.ToString());
    out << ", object = virtual frame of " << Join(keys, ", ");
  }
  out << "): " << input.views.size() << " views, " << grabs << " grabs; " << ToString(status)
      << "\n";
  if (!message.empty()) out << message << "\n";
  for (std::size_t j = 0; j < build.views.size(); ++j) {
    const mapping::ViewRecord& v = build.views[j];
    out << ViewName(j);
    if (j < evidence.size() && !evidence[j].left_file.empty()) {
      out << " (" << evidence[j].left_file.filename().string() << ")";
    }
    out << ": " << (v.accepted ? "accepted" : "REJECTED");
    if (v.proposal.predicted_camera_from_object) {
      out << ", object " << Fixed(v.proposal.error_mm, 3) << " mm / "
          << Fixed(v.proposal.error_deg, 3) << " deg from the other views' prediction";
    }
    if (j < evidence.size()) {
      out << ", " << evidence[j].markers_seen << " markers";
      if (evidence[j].score_left && evidence[j].score_right) {
        out << ", SBM scores " << Fixed(*evidence[j].score_left, 2) << " / "
            << Fixed(*evidence[j].score_right, 2);
      }
    }
    if (v.verdict.decision != mapping::ViewDecision::kFollowProposal) {
      out << " (technician: "
          << (v.verdict.decision == mapping::ViewDecision::kAccept ? "accept" : "reject");
      if (!v.verdict.note.empty()) out << ", " << v.verdict.note;
      out << ")";
    }
    out << "\n";
    for (const mapping::ViewReason& reason : v.proposal.reasons) {
      out << "    " << reason.rule << ": " << reason.message << "\n";
    }
  }
  const auto table = [&](const char* title, const std::vector<mapping::MarkerRelation>& rels) {
    if (rels.empty()) return;
    out << "\n"
        << title << "\n"
        << "| marker | x [mm] | y [mm] | z [mm] | a [deg] | b [deg] | g [deg] | views | spread "
           "[mm] | spread [deg] | sigma [mm] |\n"
        << "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const mapping::MarkerRelation& rel : rels) {
      const Vector6d p = rel.marker_from_object.ToXyzMmEulerDeg();
      const double sigma_mm =
          MmFromM(std::sqrt(std::max(0.0, rel.covariance.bottomRightCorner<3, 3>().trace())));
      out << "| " << rel.marker.ToString() << " | " << Fixed(p[0], 3) << " | " << Fixed(p[1], 3)
          << " | " << Fixed(p[2], 3) << " | " << Fixed(p[3], 3) << " | " << Fixed(p[4], 3) << " | "
          << Fixed(p[5], 3) << " | " << rel.views << " | "
          << Fixed(MmFromM(rel.spread_translation_m), 3) << " | "
          << Fixed(DegFromRad(rel.spread_rotation_rad), 3) << " | " << Fixed(sigma_mm, 4) << " |\n";
    }
  };
  table("marker_from_object, Eq. 52 mean over the views:", build.view_mean);
  table("marker_from_object, joint estimate:", build.joint);
  if (!build.joint_report.empty()) out << "joint estimate: " << build.joint_report << "\n";
  if (!build.unmapped.empty()) out << "not mapped: " << Join(build.unmapped, "; ") << "\n";
  if (build.IsUsable()) {
    out << "the map holds the " << mapping::ToString(build.map.method) << " relations\n";
  }
  out << "\n" << verdict.Report();
  return out.str();
}

}  // namespace waymark::workflows
