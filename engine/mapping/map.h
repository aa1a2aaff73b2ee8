// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/mapping: marker-to-object maps (thesis 4.2, 5.6). Markers fixed around a static object;
// their relations marker_i_from_object are learned once from several views (map_build.h), then
// the object is found from any subset of the markers seen (map_use.h). This header holds the map
// itself: what every other part (the map session, the servo loop, the GUI, the store wiring) reads.
//
// Kinds: M2O (marker to object: the object seen by the object detection while the map is built)
// and M2M (markers only: one marker, or a virtual frame made of the markers, stands for the
// object; thesis 5.6, Tables 28–30).
//
// Frames and units: marker_from_object maps OCS to MCS_i (Figure 117), metres and radians.
// Covariances in this module are 6x6 over [rx ry rz tx ty tz] (rad, m) of a RIGHT perturbation,
// i.e. in the pose's source frame: T_true = T * (Exp([rx ry rz]), [tx ty tz]) (pose_uncertainty.h).
// The object detection reports a left-multiplied covariance (camera frame); the module converts.

#include <Eigen/Core>
#include <compare>
#include <optional>
#include <string>
#include <vector>

#include "engine/geometry/pose.h"
#include "engine/markers/marker.h"

namespace waymark::mapping {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// A marker is known by its type and id (two marker types may use the same id).
struct MarkerKey {
  markers::MarkerType type = markers::MarkerType::kFpm;
  int id = 0;

  auto operator<=>(const MarkerKey&) const = default;
  std::string ToString() const;  // "fpm 7"
};

enum class MapKind {
  kMarkerToObject,  // M2O: the object detected by its CAD model (engine/detection)
  kMarkerToMarker,  // M2M: a reference marker or a virtual frame stands for the object
};
const char* ToString(MapKind kind);  // "m2o", "m2m"

// How the relations were estimated.
enum class RelationMethod {
  kViewMean,  // Eq. 51 per view, Eq. 52 as a proper SE(3) mean over the views
  kJoint,     // one Ceres estimate from every view's image points and object detection
};
const char* ToString(RelationMethod method);  // "view-mean", "joint"

// marker_i_from_object with its uncertainty and the evidence behind it.
struct MarkerRelation {
  MarkerKey marker;
  Pose marker_from_object;                 // MCS_i from OCS (frames tagged)
  Matrix6d covariance = Matrix6d::Zero();  // of marker_from_object, right perturbation (OCS)
  int views = 0;                           // views that contributed
  // Spread of the per-view relations (Eq. 51) about this one: RMS and largest distance.
  double spread_translation_m = 0.0;
  double spread_rotation_rad = 0.0;
  double max_translation_m = 0.0;
  double max_rotation_rad = 0.0;
};

struct MarkerMap {
  MapKind kind = MapKind::kMarkerToObject;
  // M2M: the marker that stands for the object (it has no relation of its own: it IS the
  // object); nullopt with kMarkerToMarker means the virtual frame of `virtual_frame_markers`.
  std::optional<MarkerKey> reference_marker;
  // M2M virtual frame: the markers that define the object frame in every view (origin at the
  // centroid of their origins, axes of the first of them).
  std::vector<MarkerKey> virtual_frame_markers;
  RelationMethod method = RelationMethod::kViewMean;
  std::vector<MarkerRelation> relations;  // sorted by marker key, one per marker

  // The relation of `marker`, or nullptr when the map does not hold it.
  const MarkerRelation* Find(const MarkerKey& marker) const;
  std::vector<MarkerKey> Markers() const;  // in key order
};

}  // namespace waymark::mapping
