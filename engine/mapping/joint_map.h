// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The joint estimate of every marker relation from all accepted views at once (beyond the
// thesis, issue 14). Unknowns: camera_from_object per view and marker_from_object per marker.
// Residuals: every marker layout point, posed by camera_from_object * marker_from_object^-1,
// reprojected into both raw images against its detected pixel in every grab (sigma
// marker_sigma_px, Huber at 3 sigma); and the view's object pose as a prior weighted by its
// covariance (M2O), or the reference marker's own image points (M2M, its relation fixed to the
// identity). Grabs of one static view share their systematic object detection error, so the
// prior is one per view with the grabs' mean covariance, not K independent ones.
// Covariance per relation: ceres::Covariance of the relation's right perturbation, scaled by the
// priors' reduced chi-square when it exceeds 1 (detections noisier than they claim).

#include <string>
#include <vector>

#include "engine/mapping/map_build.h"

namespace waymark::mapping {

struct JointMapResult {
  bool usable = false;                    // converged and the covariance was computed
  std::string report;                     // Ceres brief report, or why it failed
  std::vector<MarkerRelation> relations;  // sorted by key
  std::vector<Pose> camera_from_object;   // per view given, refined
  double marker_rms_px = 0.0;             // RMS of the marker reprojection residuals
  double prior_chi2_per_dof = 0.0;        // the priors' reduced chi-square
};

// `views` are the accepted views (observation and summary side by side), `initial` the Eq. 52
// relations the solve starts from (markers without one are left out). M2M with a virtual frame
// is not estimated jointly (usable = false, report says so).
JointMapResult EstimateJointMap(const MapBuildInput& input,
                                const std::vector<const ViewObservation*>& views,
                                const std::vector<const ViewSummary*>& summaries,
                                const std::vector<MarkerRelation>& initial,
                                const MapBuildOptions& options = {});

}  // namespace waymark::mapping
