// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/mapping/map_use.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <map>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/geometry/pose_stats.h"
#include "engine/mapping/pose_uncertainty.h"

namespace waymark::mapping {
namespace {

// One usable term of Eq. 53.
struct Term {
  std::size_t use = 0;  // index into LocateResult::markers
  Pose camera_from_marker;
  Pose relation;  // marker_from_object (identity for the reference marker)
  Pose camera_from_object;
  Matrix6d detection = Matrix6d::Zero();  // detection part, moved to OCS
  Matrix6d relation_cov = Matrix6d::Zero();
  Matrix6d total = Matrix6d::Zero();
  Matrix6d information = Matrix6d::Zero();
};

Matrix6d Inverse(const Matrix6d& m) { return m.ldlt().solve(Matrix6d::Identity()); }

Matrix6d Regularised(const Matrix6d& m) {
  // A floor far below any measurable spread keeps a zero relation covariance invertible.
  return m + Matrix6d::Identity() * 1e-18;
}

FusedPose Fuse(const std::vector<Term>& terms, const std::vector<std::size_t>& which) {
  std::vector<Pose> poses;
  std::vector<Matrix6d> information;
  for (const std::size_t k : which) {
    poses.push_back(terms[k].camera_from_object);
    information.push_back(terms[k].information);
  }
  return FusePoses(poses, information);
}

struct Comparison {
  double mahalanobis = 0.0;
  PoseDifference object;
  PoseDifference marker;
};

// Term `i` against the fused pose of the terms in `others`.
Comparison Compare(const std::vector<Term>& terms, std::size_t i,
                   const std::vector<std::size_t>& others) {
  const FusedPose fused = Fuse(terms, others);
  const Matrix6d expected = terms[i].total + Inverse(fused.information);
  const Vector6d xi = Local(fused.mean, terms[i].camera_from_object);
  Comparison c;
  c.mahalanobis = std::sqrt(std::max(0.0, xi.dot(expected.ldlt().solve(xi))));
  c.object = Difference(fused.mean, terms[i].camera_from_object);
  // Where the others put the marker: camera_from_object * relation^-1.
  c.marker = Difference(fused.mean * terms[i].relation.inverse(), terms[i].camera_from_marker);
  return c;
}

bool Beyond(const Comparison& c, const LocateOptions& options) {
  return c.mahalanobis > options.max_mahalanobis &&
         (MmFromM(c.object.translation_m) > options.min_drop_mm ||
          DegFromRad(c.object.rotation_rad) > options.min_drop_deg);
}

void Record(MarkerUse& use, const Comparison& c) {
  use.mahalanobis = c.mahalanobis;
  use.object_error_mm = MmFromM(c.object.translation_m);
  use.object_error_deg = DegFromRad(c.object.rotation_rad);
  use.moved_mm = MmFromM(c.marker.translation_m);
  use.moved_deg = DegFromRad(c.marker.rotation_rad);
}

std::string MovedMessage(const MarkerUse& use) {
  return "marker " + use.marker.ToString() + " has moved " + Fixed(use.moved_mm, 1) + " mm / " +
         Fixed(use.moved_deg, 2) + "° since the map was built (" + Fixed(use.mahalanobis, 1) +
         " sigma from the other markers): left out; fix it back or rebuild the map";
}

// `scales` multiply each seen marker's detection covariance (1/K for a mean over K grabs).
LocateResult Locate(const MarkerMap& map, const StereoRig& rig,
                    const std::vector<markers::MarkerPose3d>& seen,
                    const std::vector<double>& scales, const LocateOptions& options) {
  ThrowIfProblems("LocateOptions", options.Validate());
  LocateResult result;
  std::vector<std::size_t> order(seen.size());
  for (std::size_t k = 0; k < seen.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return MarkerKey{seen[a].type, seen[a].id} < MarkerKey{seen[b].type, seen[b].id};
  });
  std::vector<Term> terms;
  for (const std::size_t k : order) {
    const markers::MarkerPose3d& m = seen[k];
    MarkerUse use;
    use.marker = {m.type, m.id};
    const bool is_reference =
        options.use_reference_marker && map.reference_marker && *map.reference_marker == use.marker;
    const MarkerRelation* relation = map.Find(use.marker);
    use.in_map = relation != nullptr || is_reference;
    use.sigma_px = EffectiveSigmaPx(m, options.marker_sigma_px);
    result.markers.push_back(use);
    if (!use.in_map) continue;
    const auto detection = MarkerPoseCovariance(rig, m, use.sigma_px);
    if (!detection) {
      result.markers.back().message =
          "marker " + use.marker.ToString() + ": fewer than three triangulated points; not used";
      continue;
    }
    Term term;
    term.use = result.markers.size() - 1;
    term.camera_from_marker = m.camera_from_marker.WithFrames(Frame::Camera(), Frame::Marker(m.id));
    term.relation = is_reference ? Pose::Identity(Frame::Marker(m.id), Frame::Object())
                                 : relation->marker_from_object.WithFrames(Frame::Marker(m.id),
                                                                           Frame::Object());
    // Eq. 53's term: camera_from_object = camera_from_marker_i * marker_i_from_object.
    term.camera_from_object = term.camera_from_marker * term.relation;
    term.detection = ThroughRight(term.relation, *detection * scales[k]);
    if (!is_reference) term.relation_cov = relation->covariance;
    term.total = Regularised(term.detection + term.relation_cov);
    term.information = Inverse(term.total);
    terms.push_back(term);
  }

  std::vector<std::size_t> used(terms.size());
  for (std::size_t k = 0; k < terms.size(); ++k) used[k] = k;
  const auto name_count = [](std::size_t n) { return std::to_string(n); };
  if (static_cast<int>(used.size()) < options.min_markers) {
    result.status = LocateStatus::kTooFewMarkers;
    result.message = name_count(used.size()) + " map marker(s) seen (need " +
                     std::to_string(options.min_markers) +
                     "); turn the camera so more of the map's markers are in both images";
    return result;
  }

  // Drop the worst disagreeing marker, then compare the rest again.
  while (used.size() >= 3) {
    double worst_m = -1.0;
    std::size_t worst = 0;
    Comparison worst_c;
    for (std::size_t a = 0; a < used.size(); ++a) {
      std::vector<std::size_t> others;
      for (std::size_t b = 0; b < used.size(); ++b) {
        if (b != a) others.push_back(used[b]);
      }
      const Comparison c = Compare(terms, used[a], others);
      Record(result.markers[terms[used[a]].use], c);
      if (Beyond(c, options) && c.mahalanobis > worst_m) {
        worst_m = c.mahalanobis;
        worst = a;
        worst_c = c;
      }
    }
    if (worst_m < 0.0) break;
    MarkerUse& use = result.markers[terms[used[worst]].use];
    Record(use, worst_c);
    use.message = MovedMessage(use);
    result.dropped.push_back(use.marker);
    used.erase(used.begin() + static_cast<std::ptrdiff_t>(worst));
  }
  if (used.size() == 2) {
    const Comparison c = Compare(terms, used[0], {used[1]});
    if (Beyond(c, options)) {
      // Two markers that disagree: nothing says which one moved.
      for (const std::size_t k : used) {
        MarkerUse& use = result.markers[terms[k].use];
        Record(use, c);
        use.message = "markers " + result.markers[terms[used[0]].use].marker.ToString() + " and " +
                      result.markers[terms[used[1]].use].marker.ToString() + " disagree by " +
                      Fixed(use.object_error_mm, 2) + " mm / " + Fixed(use.object_error_deg, 2) +
                      "° (" + Fixed(c.mahalanobis, 1) + " sigma); one of them has moved";
        result.dropped.push_back(use.marker);
      }
      used.clear();
    } else {
      Record(result.markers[terms[used[0]].use], c);
      Record(result.markers[terms[used[1]].use], Compare(terms, used[1], {used[0]}));
    }
  }
  if (static_cast<int>(used.size()) < options.min_markers || used.empty()) {
    result.status = LocateStatus::kTooFewConsistent;
    std::vector<std::string> names;
    for (const MarkerKey& k : result.dropped) names.push_back(k.ToString());
    result.message = name_count(used.size()) + " consistent map marker(s) (need " +
                     std::to_string(options.min_markers) +
                     "); left out as inconsistent: " + Join(names) +
                     "; no pose. Check whether markers were moved";
    return result;
  }

  // Eq. 53 as the information-weighted SE(3) mean of the consistent terms.
  const FusedPose fused = Fuse(terms, used);
  result.camera_from_object = fused.mean.WithFrames(Frame::Camera(), Frame::Object());
  // Uncertainty: detection errors independent per marker; relation errors come from the same
  // object detections of the map's views, so they are taken as fully correlated.
  Matrix6d detection_part = Matrix6d::Zero();
  Matrix6d correlated = Matrix6d::Zero();
  for (std::size_t a = 0; a < used.size(); ++a) {
    const Term& t = terms[used[a]];
    const Matrix6d& gain = fused.gains[a];
    detection_part += gain * t.detection * gain.transpose();
    const Eigen::LLT<Matrix6d> llt(Regularised(t.relation_cov));
    correlated += gain * Matrix6d(llt.matrixL());
    result.markers[t.use].used = true;
    result.markers[t.use].camera_from_object = t.camera_from_object;
    result.markers[t.use].covariance = t.total;
  }
  result.covariance = detection_part + correlated * correlated.transpose();
  result.status = LocateStatus::kLocated;
  result.message = "object located from " + std::to_string(used.size()) + " marker(s)";
  if (!result.dropped.empty()) {
    std::vector<std::string> messages;
    for (const MarkerKey& k : result.dropped) {
      for (const MarkerUse& u : result.markers) {
        if (u.marker == k) messages.push_back(u.message);
      }
    }
    result.message += "; " + Join(messages, "; ");
  }
  return result;
}

}  // namespace

std::vector<std::string> LocateOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(marker_sigma_px > 0.0 && std::isfinite(marker_sigma_px), "marker_sigma_px", marker_sigma_px,
        "must be > 0");
  check(min_markers >= 1, "min_markers", min_markers, "must be >= 1");
  check(max_mahalanobis > 0.0, "max_mahalanobis", max_mahalanobis, "must be > 0");
  check(min_drop_mm >= 0.0, "min_drop_mm", min_drop_mm, "must be >= 0");
  check(min_drop_deg >= 0.0, "min_drop_deg", min_drop_deg, "must be >= 0");
  return problems;
}

const char* ToString(LocateStatus status) {
  switch (status) {
    case LocateStatus::kLocated:
      return "located";
    case LocateStatus::kTooFewMarkers:
      return "too_few_markers";
    case LocateStatus::kTooFewConsistent:
      return "too_few_consistent";
  }
  return "?";
}

const char* ToString(MapCheckStatus status) {
  switch (status) {
    case MapCheckStatus::kHolds:
      return "holds";
    case MapCheckStatus::kMarkersMoved:
      return "markers_moved";
    case MapCheckStatus::kMarkersMissing:
      return "markers_missing";
    case MapCheckStatus::kNotLocated:
      return "not_located";
  }
  return "?";
}

LocateResult LocateObject(const MarkerMap& map, const StereoRig& rig,
                          const std::vector<markers::MarkerPose3d>& seen,
                          const LocateOptions& options) {
  return Locate(map, rig, seen, std::vector<double>(seen.size(), 1.0), options);
}

MapCheckResult CheckMap(const MarkerMap& map, const StereoRig& rig,
                        const std::vector<markers::StereoDetections>& grabs,
                        const LocateOptions& options) {
  ThrowIfProblems("LocateOptions", options.Validate());
  // Each marker's mean over the grabs it was seen in.
  std::map<MarkerKey, std::vector<const markers::MarkerPose3d*>> per_marker;
  for (const markers::StereoDetections& grab : grabs) {
    for (const markers::MarkerPose3d& m : grab.markers) per_marker[{m.type, m.id}].push_back(&m);
  }
  std::vector<markers::MarkerPose3d> means;
  std::vector<double> scales;
  for (const auto& [key, poses] : per_marker) {
    markers::MarkerPose3d mean = *poses.front();
    std::vector<Pose> frames;
    for (const auto* p : poses) frames.push_back(p->camera_from_marker);
    mean.camera_from_marker = MeanPose(frames).mean;
    for (std::size_t i = 0; i < mean.points_camera_m.size(); ++i) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      double rms2 = 0.0;
      int n = 0;
      for (const auto* p : poses) {
        if (i >= p->points_camera_m.size() || !p->points_camera_m[i]) continue;
        sum += *p->points_camera_m[i];
        if (i < p->triangulation_rms_px.size() && std::isfinite(p->triangulation_rms_px[i])) {
          rms2 += p->triangulation_rms_px[i] * p->triangulation_rms_px[i];
        }
        ++n;
      }
      if (n == 0) continue;
      mean.points_camera_m[i] = sum / n;
      if (i < mean.triangulation_rms_px.size()) mean.triangulation_rms_px[i] = std::sqrt(rms2 / n);
    }
    means.push_back(mean);
    scales.push_back(1.0 / static_cast<double>(poses.size()));
  }
  MapCheckResult result;
  result.located = Locate(map, rig, means, scales, options);
  std::vector<std::string> moved, missing;
  std::vector<MarkerKey> expected = map.Markers();
  if (map.reference_marker) expected.push_back(*map.reference_marker);
  std::sort(expected.begin(), expected.end());
  for (const MarkerKey& key : expected) {
    MarkerCheck check;
    check.marker = key;
    for (const MarkerUse& use : result.located.markers) {
      if (use.marker != key) continue;
      check.seen = true;
      check.moved_mm = use.moved_mm;
      check.moved_deg = use.moved_deg;
      check.mahalanobis = use.mahalanobis;
      check.moved = std::find(result.located.dropped.begin(), result.located.dropped.end(), key) !=
                    result.located.dropped.end();
      check.message = use.message;
    }
    if (!check.seen) {
      check.message = "marker " + key.ToString() + " was not seen";
      missing.push_back(key.ToString());
    } else if (check.moved) {
      moved.push_back(check.message);
    }
    result.markers.push_back(check);
  }
  if (!result.located.located()) {
    result.status = MapCheckStatus::kNotLocated;
    result.message = "the map cannot be checked: " + result.located.message;
  } else if (!moved.empty()) {
    result.status = MapCheckStatus::kMarkersMoved;
    result.message = "the map no longer holds: " + Join(moved, "; ");
  } else if (!missing.empty()) {
    result.status = MapCheckStatus::kMarkersMissing;
    result.message = "the markers seen agree with the map, but " + Join(missing) +
                     " not seen; move the camera so every marker is in both images and check "
                     "again";
  } else {
    result.status = MapCheckStatus::kHolds;
    result.message =
        "the map holds: all " + std::to_string(expected.size()) + " markers agree with it";
  }
  return result;
}

}  // namespace waymark::mapping
