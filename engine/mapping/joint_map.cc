// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/mapping/joint_map.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <deque>
#include <map>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/mapping/joint_map_cost.h"
#include "engine/mapping/pose_uncertainty.h"

namespace waymark::mapping {
namespace {

using internal::BasePose;
using internal::MarkerPointCost;
using internal::ObjectPriorCost;

BasePose ToBase(const Pose& pose) {
  BasePose b;
  const Eigen::Matrix3d r = pose.rotation();
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) b.r[i * 3 + k] = r(i, k);
    b.t[i] = pose.translation()[i];
  }
  return b;
}

Pose FromBase(const BasePose& b, Frame target, Frame source) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) r(i, k) = b.r[i * 3 + k];
  }
  return Pose(r, Eigen::Vector3d(b.t[0], b.t[1], b.t[2]), target, source);
}

Vector6d FromArray(const std::array<double, 6>& a) {
  Vector6d v;
  for (int i = 0; i < 6; ++i) v[i] = a[i];
  return v;
}

// Sqrt information S (S^T S = covariance^-1) of a covariance, nullopt when not positive definite.
std::optional<Matrix6d> SqrtInformation(const Matrix6d& covariance) {
  const Eigen::LLT<Matrix6d> llt(covariance);
  if (llt.info() != Eigen::Success || covariance.trace() <= 0.0) return std::nullopt;
  // covariance = L L^T -> information = L^-T L^-1 -> S = L^-1.
  return Matrix6d(llt.matrixL().solve(Matrix6d::Identity()));
}

}  // namespace

JointMapResult EstimateJointMap(const MapBuildInput& input,
                                const std::vector<const ViewObservation*>& views,
                                const std::vector<const ViewSummary*>& summaries,
                                const std::vector<MarkerRelation>& initial,
                                const MapBuildOptions& options) {
  Require(views.size() == summaries.size(), "EstimateJointMap: one summary per view");
  JointMapResult out;
  if (input.kind == MapKind::kMarkerToMarker && !input.reference_marker) {
    out.report = "not estimated: an M2M map with a virtual frame has no fixed object frame";
    return out;
  }
  std::map<MarkerKey, const markers::MarkerLayout*> layouts;
  for (const markers::MarkerLayout& layout : input.layouts) {
    layouts[{layout.type, layout.id}] = &layout;
  }
  for (const MarkerRelation& r : initial) {
    if (!layouts.count(r.marker)) {
      out.report = "not estimated: no layout for marker " + r.marker.ToString();
      return out;
    }
  }
  if (input.reference_marker && !layouts.count(*input.reference_marker)) {
    out.report =
        "not estimated: no layout for the reference marker " + input.reference_marker->ToString();
    return out;
  }

  const std::vector<double> left_params = input.rig.left().Parameters();
  const std::vector<double> right_params = input.rig.right().Parameters();
  const BasePose right_from_left = ToBase(input.rig.right_from_left());

  // Bases and deltas (std::deque keeps addresses stable).
  std::deque<BasePose> view_base, marker_base;
  std::deque<std::array<double, 6>> view_delta, marker_delta;
  std::map<MarkerKey, std::size_t> marker_index;
  for (const MarkerRelation& r : initial) {
    marker_index[r.marker] = marker_base.size();
    marker_base.push_back(ToBase(r.marker_from_object));
    marker_delta.push_back({});
  }
  if (input.reference_marker) {
    marker_index[*input.reference_marker] = marker_base.size();
    marker_base.push_back(ToBase(Pose::Identity()));
    marker_delta.push_back({});
  }

  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> marker_blocks;
  std::vector<ceres::ResidualBlockId> prior_blocks;
  const double sigma = options.marker_sigma_px;
  for (std::size_t j = 0; j < views.size(); ++j) {
    Require(summaries[j]->camera_from_object.has_value(), "joint map: view without object pose");
    view_base.push_back(ToBase(summaries[j]->camera_from_object->mean));
    view_delta.push_back({});
    double* co = view_delta.back().data();
    problem.AddParameterBlock(co, 6);
    if (input.kind == MapKind::kMarkerToObject) {
      const auto s = SqrtInformation(summaries[j]->object_covariance);
      if (!s) {
        out.report = "not estimated: view " + std::to_string(j) +
                     " has no positive definite object covariance";
        return out;
      }
      prior_blocks.push_back(problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<ObjectPriorCost, 6, 6>(new ObjectPriorCost(*s)), nullptr,
          co));
    }
    for (const GrabObservation& grab : views[j]->grabs) {
      for (int side = 0; side < 2; ++side) {
        const markers::ImageDetections& image = side == 0 ? grab.markers.left : grab.markers.right;
        for (const markers::Detection2d& d : image.markers) {
          const auto mi = marker_index.find({d.type, d.id});
          if (mi == marker_index.end()) continue;
          const markers::MarkerLayout& layout = *layouts.at(mi->first);
          for (std::size_t p = 0; p < d.points_px.size() && p < layout.points.size(); ++p) {
            if (!d.points_px[p]) continue;
            const Eigen::Vector3d point(layout.points[p].position_m.x(),
                                        layout.points[p].position_m.y(), 0.0);
            auto* cost = new MarkerPointCost(point, *d.points_px[p],
                                             side == 0 ? left_params.data() : right_params.data(),
                                             side == 0 ? nullptr : &right_from_left, &view_base[j],
                                             &marker_base[mi->second], sigma);
            marker_blocks.push_back(problem.AddResidualBlock(
                new ceres::AutoDiffCostFunction<MarkerPointCost, 2, 6, 6>(cost),
                new ceres::HuberLoss(3.0), co, marker_delta[mi->second].data()));
          }
        }
      }
    }
  }
  if (input.reference_marker) {
    double* ref = marker_delta[marker_index.at(*input.reference_marker)].data();
    if (problem.HasParameterBlock(ref)) problem.SetParameterBlockConstant(ref);
  }
  for (const MarkerRelation& r : initial) {
    if (!problem.HasParameterBlock(marker_delta[marker_index.at(r.marker)].data())) {
      out.report = "not estimated: marker " + r.marker.ToString() + " has no image points";
      return out;
    }
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.max_num_iterations = options.max_joint_iterations;
  solver_options.function_tolerance = 1e-12;
  solver_options.gradient_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-12;
  solver_options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  out.report = summary.BriefReport();
  if (!summary.IsSolutionUsable() || summary.termination_type == ceres::NO_CONVERGENCE) {
    out.report = "did not converge: " + out.report;
    return out;
  }

  // Marker residual RMS (pixels) and the priors' reduced chi-square.
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.residual_blocks = marker_blocks;
  evaluate.apply_loss_function = false;
  std::vector<double> residuals;
  problem.Evaluate(evaluate, nullptr, &residuals, nullptr, nullptr);
  double sum2 = 0.0;
  for (const double r : residuals) sum2 += r * r;
  out.marker_rms_px = residuals.empty() ? 0.0 : sigma * std::sqrt(sum2 / residuals.size());
  double variance_factor = 1.0;
  if (!prior_blocks.empty()) {
    evaluate.residual_blocks = prior_blocks;
    problem.Evaluate(evaluate, nullptr, &residuals, nullptr, nullptr);
    double chi2 = 0.0;
    for (const double r : residuals) chi2 += r * r;
    const double dof = 6.0 * std::max<double>(1.0, static_cast<double>(views.size()) - 1.0);
    out.prior_chi2_per_dof = chi2 / dof;
    variance_factor = std::max(1.0, out.prior_chi2_per_dof);
  }

  // Re-centre the relation bases on the solution, so the covariance of the (zero) deltas is the
  // right-perturbation covariance of the solved relations.
  for (std::size_t i = 0; i < marker_base.size(); ++i) {
    const Pose solved =
        Perturb(FromBase(marker_base[i], Frame::Unspecified(), Frame::Unspecified()),
                FromArray(marker_delta[i]));
    marker_base[i] = ToBase(solved);
    marker_delta[i] = {};
  }
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.num_threads = 1;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> blocks;
  for (const MarkerRelation& r : initial) {
    const double* d = marker_delta[marker_index.at(r.marker)].data();
    blocks.emplace_back(d, d);
  }
  if (!covariance.Compute(blocks, &problem)) {
    out.report += "; covariance failed (rank deficient)";
    return out;
  }

  for (std::size_t j = 0; j < views.size(); ++j) {
    out.camera_from_object.push_back(Perturb(
        FromBase(view_base[j], Frame::Camera(), Frame::Object()), FromArray(view_delta[j])));
  }
  for (const MarkerRelation& init : initial) {
    const std::size_t i = marker_index.at(init.marker);
    MarkerRelation r;
    r.marker = init.marker;
    r.marker_from_object = FromBase(marker_base[i], Frame::Marker(init.marker.id), Frame::Object());
    double c[36];
    covariance.GetCovarianceBlock(marker_delta[i].data(), marker_delta[i].data(), c);
    r.covariance =
        Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(c) * variance_factor;
    // Evidence: the per-view relations (Eq. 51) about the joint one.
    double st2 = 0.0, sr2 = 0.0;
    for (const ViewSummary* s : summaries) {
      const auto it = s->marker_from_object.find(init.marker);
      if (it == s->marker_from_object.end()) continue;
      const PoseDifference d = Difference(r.marker_from_object, it->second);
      st2 += d.translation_m * d.translation_m;
      sr2 += d.rotation_rad * d.rotation_rad;
      r.max_translation_m = std::max(r.max_translation_m, d.translation_m);
      r.max_rotation_rad = std::max(r.max_rotation_rad, d.rotation_rad);
      ++r.views;
    }
    if (r.views > 0) {
      r.spread_translation_m = std::sqrt(st2 / r.views);
      r.spread_rotation_rad = std::sqrt(sr2 / r.views);
    }
    out.relations.push_back(r);
  }
  out.usable = true;
  out.report += "; marker RMS " + Fixed(out.marker_rms_px, 4) + " px, prior chi2/dof " +
                Fixed(out.prior_chi2_per_dof, 2);
  return out;
}

}  // namespace waymark::mapping
