// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Using a marker map: the object pose from any subset of the map's markers seen now (Eq. 53 as
// an information-weighted SE(3) mean: each marker's pose uncertainty from its image noise and
// detection quality, moved to the object through its relation, plus the relation's own
// covariance), with its uncertainty; markers that disagree with the others beyond their expected
// spread are dropped and named; too few consistent markers is a status, not a guess. And the map
// check: every marker re-observed, does the map still hold, which markers moved by how much.
//
// Frames and units: camera_from_object maps OCS to the left camera frame CCS of this sighting;
// covariances as in map.h (right perturbation, OCS); options carry their units.

#include <optional>
#include <string>
#include <vector>

#include "engine/camera/stereo_rig.h"
#include "engine/mapping/map.h"
#include "engine/markers/stereo_pose.h"

namespace waymark::mapping {

struct LocateOptions {
  double marker_sigma_px = 0.03;     // pixel noise of the marker points (FPM at 450 mm: 0.026)
  int min_markers = 2;               // fewest consistent markers for a pose (1: no cross-check)
  double max_mahalanobis = 5.0;      // a marker beyond this many sigmas of the others is dropped..
  double min_drop_mm = 0.1;          // ..and only when it also moves the object by this much..
  double min_drop_deg = 0.05;        // ..or turns it by this much (below: within the target)
  bool use_reference_marker = true;  // M2M: a seen reference marker is the object pose itself

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

enum class LocateStatus {
  kLocated,           // a pose from at least min_markers consistent markers
  kTooFewMarkers,     // fewer map markers seen than min_markers
  kTooFewConsistent,  // markers dropped as inconsistent left fewer than min_markers
};
const char* ToString(LocateStatus status);

// What became of one seen marker.
struct MarkerUse {
  MarkerKey marker;
  bool in_map = false;
  bool used = false;
  Pose camera_from_object;                 // through this marker alone (Eq. 53's term)
  Matrix6d covariance = Matrix6d::Zero();  // of that term (right perturbation, OCS)
  double sigma_px = 0.0;                   // pixel noise assumed for its detection
  // Against the other used markers' pose: Mahalanobis distance, object pose difference, and
  // how far the marker itself is from where the others put it ("moved").
  double mahalanobis = 0.0;
  double object_error_mm = 0.0, object_error_deg = 0.0;
  double moved_mm = 0.0, moved_deg = 0.0;
  std::string message;  // why dropped ("marker fpm 7 has moved 2.1 mm since the map was built")
};

struct LocateResult {
  LocateStatus status = LocateStatus::kTooFewMarkers;
  std::string message;                     // plain words
  std::optional<Pose> camera_from_object;  // only when kLocated
  Matrix6d covariance = Matrix6d::Zero();  // of camera_from_object (right perturbation, OCS)
  std::vector<MarkerUse> markers;          // every seen marker, in key order
  std::vector<MarkerKey> dropped;          // in the order they were dropped
  bool located() const { return status == LocateStatus::kLocated; }
};

// The object pose from the marker poses seen in one grab (markers::DetectStereo().markers).
// Throws BadInput on invalid options.
LocateResult LocateObject(const MarkerMap& map, const StereoRig& rig,
                          const std::vector<markers::MarkerPose3d>& seen,
                          const LocateOptions& options = {});

enum class MapCheckStatus {
  kHolds,           // every map marker seen, none moved
  kMarkersMoved,    // some markers disagree with the others (named, with how far)
  kMarkersMissing,  // some map markers were not seen: the check is incomplete
  kNotLocated,      // too few consistent markers to judge
};
const char* ToString(MapCheckStatus status);

struct MarkerCheck {
  MarkerKey marker;
  bool seen = false;
  bool moved = false;
  double moved_mm = 0.0, moved_deg = 0.0;
  double mahalanobis = 0.0;
  std::string message;
};

struct MapCheckResult {
  MapCheckStatus status = MapCheckStatus::kNotLocated;
  std::string message;
  LocateResult located;              // the object pose the check found
  std::vector<MarkerCheck> markers;  // one per map marker, in key order
  bool holds() const { return status == MapCheckStatus::kHolds; }
};

// Re-observes every map marker over K grabs of one static view (each marker's SE(3) mean over
// the grabs it was seen in, its image noise divided accordingly) and says whether the map holds.
MapCheckResult CheckMap(const MarkerMap& map, const StereoRig& rig,
                        const std::vector<markers::StereoDetections>& grabs,
                        const LocateOptions& options = {});

}  // namespace waymark::mapping
