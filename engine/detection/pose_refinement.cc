// SPDX-License-Identifier: GPL-3.0-or-later
// The last step of SBM (thesis 4.3.1): "The 3D object is projected into the search image using
// the initial start pose. Then, the 3D pose is refined by using the Levenberg-Marquardt
// algorithm ... The squared distances of the projected CAD model edges and the corresponding
// image edge points are minimized over 6 pose parameters", giving ^cP_o = [X, Y, Z, α, β, γ]
// (Eq. 54). Here: the visible contours are sampled (ContourProjector), each sample looks for the
// nearest subpixel image edge along its image normal (EdgeImage::SearchAlong), and a Ceres
// Levenberg–Marquardt solve minimises the point-to-line distances n · (π(T X) - q) with a
// Huber loss; correspondences are re-searched at the new pose until no sample moves. The stereo
// version (beyond the thesis) stacks the residuals of both cameras for the one pose, the right
// camera seeing right_from_left · T, plus the hole's rim points against the projected rim circle.
#include "engine/detection/pose_refinement.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "engine/core/errors.h"
#include "engine/core/validation.h"

namespace waymark::detection {

std::vector<std::string> RefineOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(
      std::isfinite(search_distance_px) && search_distance_px > 0.0 && search_distance_px <= 200.0,
      "search_distance_px", search_distance_px, "must be in (0, 200]");
  check(std::isfinite(max_angle_deg) && max_angle_deg > 0.0 && max_angle_deg <= 90.0,
        "max_angle_deg", max_angle_deg, "must be in (0, 90]");
  check(std::isfinite(huber_px) && huber_px > 0.0, "huber_px", huber_px, "must be > 0");
  check(max_iterations >= 1 && max_iterations <= 1000, "max_iterations", max_iterations,
        "must be in [1, 1000]");
  check(std::isfinite(sample_step_px) && sample_step_px >= 0.25 && sample_step_px <= 100.0,
        "sample_step_px", sample_step_px, "must be in [0.25, 100]");
  check(std::isfinite(converged_px) && converged_px > 0.0, "converged_px", converged_px,
        "must be > 0");
  check(std::isfinite(min_support) && min_support >= 0.0 && min_support <= 1.0, "min_support",
        min_support, "must be in [0, 1]");
  check(std::isfinite(edge_deviation_mm) && edge_deviation_mm >= 0.0 && edge_deviation_mm <= 10.0,
        "edge_deviation_mm", edge_deviation_mm, "must be in [0, 10]");
  for (const std::string& p : edges.Validate()) problems.push_back("edges." + p);
  return problems;
}

namespace {

constexpr int kMinSupported = 12;    // 6 parameters, twice over
constexpr int kRimSamples = 720;     // projected points of the hole's rim circle
constexpr double kGateSigmas = 3.0;  // outlier gate in robust standard deviations

// One camera of the refinement: its model, its edges, where it sits relative to the left camera.
struct View {
  const CameraModel* camera = nullptr;
  const EdgeImage* edges = nullptr;
  Eigen::Isometry3d camera_from_left = Eigen::Isometry3d::Identity();
  const std::vector<Eigen::Vector2d>* rim_px = nullptr;  // hole rim points in this image
  std::vector<double> parameters;                        // CameraModel::Parameters()
};

// A model point that should lie on the image line through `target` with normal `normal`.
struct Correspondence {
  Eigen::Vector3d point_object_m;
  Eigen::Vector2d normal;
  Eigen::Vector2d target;
  int view = 0;
  bool rim = false;
  int group = -1;                                       // deviation group (ContourSample)
  Eigen::Vector3d deviation = Eigen::Vector3d::Zero();  // its unit direction, OCS
};

// The estimated deviation (m, into the material) of each edge group from the CAD model.
using Deviations = std::map<int, double>;

// The model point of a correspondence with its group's deviation applied (OCS).
Eigen::Vector3d ModelPoint(const Correspondence& c, const Deviations& deviations) {
  if (c.group < 0) return c.point_object_m;
  const auto it = deviations.find(c.group);  // c.group: the edge's line
  return it == deviations.end() ? c.point_object_m : c.point_object_m + it->second * c.deviation;
}

// Residual n · (π(A (R(δr) X0 + δt)) - q): X0 = the point in the left camera at the current
// pose, A = camera_from_left, δ = [rx ry rz tx ty tz] left-multiplied onto the pose.
struct EdgeDistanceCost {
  EdgeDistanceCost(const double* camera_parameters, const Eigen::Isometry3d& camera_from_left,
                   const Eigen::Vector3d& x0, const Eigen::Vector2d& normal,
                   const Eigen::Vector2d& target)
      : params(camera_parameters),
        rotation(camera_from_left.linear()),
        translation(camera_from_left.translation()),
        x0(x0),
        normal(normal),
        target(target) {}

  template <typename T>
  bool operator()(const T* delta, T* residual) const {
    return Evaluate(delta, static_cast<const T*>(nullptr), residual);
  }
  template <typename T>
  bool operator()(const T* delta, const T* deviation, T* residual) const {
    return Evaluate(delta, deviation, residual);
  }
  // With a deviation d (m) of the point along `direction` (left camera frame).
  template <typename T>
  bool Evaluate(const T* delta, const T* deviation, T* residual) const {
    T p0[3] = {T(x0.x()), T(x0.y()), T(x0.z())};
    if (deviation != nullptr) {
      for (int i = 0; i < 3; ++i) p0[i] += deviation[0] * T(direction[i]);
    }
    T p[3];
    ceres::AngleAxisRotatePoint(delta, p0, p);
    for (int i = 0; i < 3; ++i) p[i] += delta[3 + i];
    T q[3];
    for (int r = 0; r < 3; ++r) {
      q[r] = T(translation[r]);
      for (int c = 0; c < 3; ++c) q[r] += T(rotation(r, c)) * p[c];
    }
    T intrinsics[CameraModel::kParameterCount];
    for (int i = 0; i < CameraModel::kParameterCount; ++i) intrinsics[i] = T(params[i]);
    T pixel[2];
    if (!CameraModel::ProjectWithParameters(intrinsics, q, pixel)) return false;
    residual[0] =
        T(normal.x()) * (pixel[0] - T(target.x())) + T(normal.y()) * (pixel[1] - T(target.y()));
    return true;
  }

  const double* params;
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  Eigen::Vector3d x0;
  Eigen::Vector2d normal;
  Eigen::Vector2d target;
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
};

Eigen::Isometry3d Increment(const double* delta) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d r(delta[0], delta[1], delta[2]);
  const double angle = r.norm();
  if (angle > 0.0) t.linear() = Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
  t.translation() = Eigen::Vector3d(delta[3], delta[4], delta[5]);
  return t;
}

struct ViewCounts {
  int samples = 0;
  int supported = 0;
};

// Samples whose image position another contour of the model shares (within the distance at
// which the smoothed gradients of two edges merge into one, with parallel normals) while the
// two lie far apart on the model: the top and bottom edge of a face seen edge-on, a rim seen
// through a hole. The image shows one blended edge whose position depends on the shading of
// the thin strip between them, so neither sample can be trusted and both are left out.
std::vector<ContourSample> DropAmbiguous(const std::vector<ContourSample>& samples,
                                         const CameraModel& camera,
                                         const Eigen::Isometry3d& camera_from_object,
                                         double merge_px) {
  if (samples.size() < 2) return samples;
  const double cell = std::max(merge_px, 1.0);
  const auto key = [&](const Eigen::Vector2d& p) {
    return std::make_pair(static_cast<int>(std::floor(p.x() / cell)),
                          static_cast<int>(std::floor(p.y() / cell)));
  };
  std::map<std::pair<int, int>, std::vector<int>> grid;
  for (std::size_t i = 0; i < samples.size(); ++i) grid[key(samples[i].pixel)].push_back(int(i));
  const double focal = std::sqrt(camera.intrinsics().fx * camera.intrinsics().fy);
  const double cos_parallel = std::cos(20.0 * M_PI / 180.0);
  std::vector<bool> ambiguous(samples.size(), false);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const ContourSample& a = samples[i];
    const auto [cx, cy] = key(a.pixel);
    const double metres_per_px = (camera_from_object * a.point_object_m).z() / focal;
    for (int dy = -1; dy <= 1 && !ambiguous[i]; ++dy) {
      for (int dx = -1; dx <= 1 && !ambiguous[i]; ++dx) {
        const auto it = grid.find({cx + dx, cy + dy});
        if (it == grid.end()) continue;
        for (int j : it->second) {
          const ContourSample& b = samples[j];
          if (b.edge == a.edge) continue;
          const Eigen::Vector2d d = b.pixel - a.pixel;
          if (std::abs(d.dot(a.normal)) > merge_px) continue;
          if (std::abs(d.x() * a.normal.y() - d.y() * a.normal.x()) > 0.5 * merge_px) continue;
          if (std::abs(a.normal.dot(b.normal)) < cos_parallel) continue;
          // Neighbours along one chain of edges are about as far apart on the model as in the
          // image; far more on the model means two depth layers.
          const double model_m = (b.point_object_m - a.point_object_m).norm();
          if (model_m < 4.0 * (d.norm() + 1.0) * metres_per_px) continue;
          ambiguous[i] = true;
          ambiguous[j] = true;
          break;
        }
      }
    }
  }
  std::vector<ContourSample> kept;
  kept.reserve(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!ambiguous[i]) kept.push_back(samples[i]);
  }
  return kept;
}

// Where the image edge of a sharp convex CAD edge lies when the real edge is rounded with
// radius r, as point = corner + r * direction (OCS): on the rounding (a cylinder of radius r
// tangent to both faces n_a, n_b, n_a . n_b = c, its axis at corner - r (n_a + n_b) / (1 + c)),
// at the arc's middle, m = (n_a + n_b) / |n_a + n_b|. Not the cylinder's silhouette: measured on
// the simulator's real part, the image edge of a rounded outline is the shading edge where the
// arc turns from the light (0.1-0.35 mm inside the sharp edge, depending on the edge's side,
// about the same in both cameras), not the outline seen against the table.
Eigen::Vector3d RoundingDirection(const ContourSample& s) {
  const Eigen::Vector3d sum = s.face_normal_a + s.face_normal_b;
  return sum.normalized() - sum / (1.0 + s.face_normal_a.dot(s.face_normal_b));
}

// Contour correspondences of every view at the pose (left_from_object), plus the hole's rim
// points matched to the nearest point of the projected rim circle.
std::vector<Correspondence> FindCorrespondences(
    const ContourProjector& projector, const std::vector<View>& views,
    const Eigen::Isometry3d& left_from_object, const std::optional<HoleObservation>& hole,
    const Deviations& deviations, const RefineOptions& options, std::vector<ViewCounts>* counts) {
  std::vector<Correspondence> result;
  counts->assign(views.size(), ViewCounts{});
  const double max_angle = options.max_angle_deg * M_PI / 180.0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    const View& view = views[v];
    const Pose camera_from_object(view.camera_from_left * left_from_object);
    const auto samples = DropAmbiguous(
        projector.Samples(*view.camera, camera_from_object, options.sample_step_px), *view.camera,
        camera_from_object.isometry(), 2.0 * options.edges.smoothing_sigma_px + 0.5);
    (*counts)[v].samples = static_cast<int>(samples.size());
    for (const ContourSample& s : samples) {
      const Eigen::Vector3d direction =
          s.deviation_line >= 0 ? RoundingDirection(s) : Eigen::Vector3d::Zero();
      // The search starts where the deviated edge projects.
      Eigen::Vector2d from = s.pixel;
      if (s.deviation_line >= 0) {
        const auto it = deviations.find(s.deviation_line);
        if (it != deviations.end()) {
          const auto moved = view.camera->Project(camera_from_object *
                                                  (s.point_object_m + it->second * direction));
          if (moved) from = *moved;
        }
      }
      const auto edge =
          view.edges->SearchAlong(from, s.normal, options.search_distance_px, max_angle);
      if (!edge) continue;
      ++(*counts)[v].supported;
      result.push_back({s.point_object_m, s.normal, edge->pixel, static_cast<int>(v), false,
                        s.deviation_line, direction});
    }
    if (!hole || view.rim_px == nullptr || view.rim_px->empty()) continue;
    // The rim circle (OCS) projected densely; each rim point is held to the line through its
    // nearest projected circle point, normal to the projected ellipse there.
    const Eigen::Vector3d axis = hole->axis_object.normalized();
    const Eigen::Vector3d u = axis.unitOrthogonal();
    const Eigen::Vector3d w = axis.cross(u);
    std::vector<Eigen::Vector3d> circle(kRimSamples);
    std::vector<std::optional<Eigen::Vector2d>> projected(kRimSamples);
    for (int i = 0; i < kRimSamples; ++i) {
      const double a = 2.0 * M_PI * i / kRimSamples;
      circle[i] = hole->centre_object_m + hole->radius_m * (std::cos(a) * u + std::sin(a) * w);
      projected[i] = view.camera->Project(camera_from_object * circle[i]);
    }
    for (const Eigen::Vector2d& q : *view.rim_px) {
      int best = -1;
      double best_d2 = options.search_distance_px * options.search_distance_px;
      for (int i = 0; i < kRimSamples; ++i) {
        if (!projected[i]) continue;
        const double d2 = (*projected[i] - q).squaredNorm();
        if (d2 < best_d2) {
          best_d2 = d2;
          best = i;
        }
      }
      if (best < 0) continue;
      const auto& prev = projected[(best + kRimSamples - 1) % kRimSamples];
      const auto& next = projected[(best + 1) % kRimSamples];
      if (!prev || !next || ((*next - *prev).norm() < 1e-12)) continue;
      const Eigen::Vector2d tangent = (*next - *prev).normalized();
      result.push_back(
          {circle[best], Eigen::Vector2d(-tangent.y(), tangent.x()), q, static_cast<int>(v), true});
    }
  }
  return result;
}

// Point-to-line residual and its Jacobian w.r.t. δ at δ = 0.
double ResidualAndJacobian(const View& view, const Eigen::Isometry3d& left_from_object,
                           const Correspondence& c, const Deviations& deviations,
                           Eigen::Matrix<double, 1, 6>* jacobian,
                           double* deviation_jacobian = nullptr) {
  const Eigen::Vector3d x0 = left_from_object * ModelPoint(c, deviations);
  const Eigen::Vector3d p = view.camera_from_left * x0;
  const auto pixel = view.camera->Project(p);
  if (!pixel) return std::numeric_limits<double>::quiet_NaN();
  if (jacobian != nullptr) {
    // d p / d δ = A_R [-[x0]x | I] (rotation perturbation on the left: R(δr) x0 ≈ x0 + δr × x0).
    Eigen::Matrix<double, 3, 6> dp;
    Eigen::Matrix3d skew;
    skew << 0.0, -x0.z(), x0.y(), x0.z(), 0.0, -x0.x(), -x0.y(), x0.x(), 0.0;
    dp.leftCols<3>() = -view.camera_from_left.linear() * skew;
    dp.rightCols<3>() = view.camera_from_left.linear();
    const Eigen::Matrix<double, 1, 3> np =
        c.normal.transpose() * view.camera->ProjectionJacobian(p);
    *jacobian = np * dp;
    if (deviation_jacobian != nullptr) {
      *deviation_jacobian =
          np * view.camera_from_left.linear() * left_from_object.linear() * c.deviation;
    }
  }
  return c.normal.dot(*pixel - c.target);
}

// Drops correspondences whose distance is far outside the robust spread of all of them
// (|r| > kGateSigmas * 1.4826 * median |r|, never below the Huber scale): edges the model does
// not explain (shadows, sub-resolution details, clutter) would otherwise pull the weakly
// observed directions of a mono pose (tilt against depth) even through the Huber loss.
std::vector<Correspondence> GateOutliers(const std::vector<View>& views,
                                         const Eigen::Isometry3d& left_from_object,
                                         const Deviations& deviations,
                                         std::vector<Correspondence> correspondences,
                                         const RefineOptions& options) {
  if (correspondences.empty()) return correspondences;
  std::vector<double> r(correspondences.size());
  for (std::size_t i = 0; i < correspondences.size(); ++i) {
    r[i] = std::abs(ResidualAndJacobian(views[correspondences[i].view], left_from_object,
                                        correspondences[i], deviations, nullptr));
    if (!std::isfinite(r[i])) r[i] = 1e9;
  }
  std::vector<double> sorted = r;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double sigma = 1.4826 * sorted[sorted.size() / 2];
  const double gate = std::max(kGateSigmas * sigma, options.huber_px);
  std::vector<Correspondence> kept;
  kept.reserve(correspondences.size());
  for (std::size_t i = 0; i < correspondences.size(); ++i) {
    if (r[i] <= gate) kept.push_back(correspondences[i]);
  }
  return kept;
}

// Levenberg–Marquardt over δ for fixed correspondences; returns the increment.
// The zero-mean prior d / sigma of one edge group's deviation.
struct DeviationPriorCost {
  double sigma;
  template <typename T>
  bool operator()(const T* d, T* residual) const {
    residual[0] = d[0] / T(sigma);
    return true;
  }
};

// With deviations != nullptr (stereo), each group's deviation is estimated too, starting from
// and written back to *deviations, under a zero-mean Gaussian prior of sigma deviation_sigma_m
// (a residual d / sigma in pixel units: one prior sigma weighs as one pixel of edge distance).
Eigen::Isometry3d Solve(const std::vector<View>& views, const Eigen::Isometry3d& left_from_object,
                        const std::vector<Correspondence>& correspondences,
                        const RefineOptions& options, Deviations* deviations,
                        double deviation_sigma_m) {
  double delta[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  ceres::Problem problem;
  ceres::LossFunction* loss = new ceres::HuberLoss(options.huber_px);
  std::map<int, double> estimate;  // group -> deviation (m), the solver's parameter blocks
  for (const Correspondence& c : correspondences) {
    const View& view = views[c.view];
    const bool deviating = deviations != nullptr && c.group >= 0;
    auto* functor = new EdgeDistanceCost(view.parameters.data(), view.camera_from_left,
                                         left_from_object * c.point_object_m, c.normal, c.target);
    if (!deviating) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EdgeDistanceCost, 1, 6>(functor),
                               loss, delta);
      continue;
    }
    functor->direction = left_from_object.linear() * c.deviation;
    auto [it, inserted] = estimate.emplace(c.group, 0.0);
    if (inserted) {
      const auto known = deviations->find(c.group);
      if (known != deviations->end()) it->second = known->second;
    }
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EdgeDistanceCost, 1, 6, 1>(functor),
                             loss, delta, &it->second);
  }
  for (auto& [group, value] : estimate) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DeviationPriorCost, 1, 1>(
                                 new DeviationPriorCost{deviation_sigma_m}),
                             nullptr, &value);
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = 25;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  solver.function_tolerance = 1e-10;
  solver.parameter_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  if (!summary.IsSolutionUsable()) return Eigen::Isometry3d::Identity();
  if (deviations != nullptr) {
    for (const auto& [group, value] : estimate) (*deviations)[group] = value;
  }
  return Increment(delta);
}

RefinedPose Refine(const ContourProjector& projector, const std::vector<View>& views,
                   const Pose& initial, const std::optional<HoleObservation>& hole,
                   const RefineOptions& options) {
  ThrowIfProblems("refine options", options.Validate());
  if (hole) {
    Require(hole->radius_m > 0.0 && hole->axis_object.norm() > 0.0,
            "HoleObservation needs a radius > 0 and a non-zero axis");
  }
  for (const View& v : views) {
    Require(v.edges->width() == v.camera->width() && v.edges->height() == v.camera->height(),
            "RefinePose: the edge image and the camera differ in size");
  }
  Eigen::Isometry3d pose = initial.isometry();
  RefinedPose result;
  std::vector<ViewCounts> counts;
  bool settled = false;
  // The edge groups' deviations from the CAD (stereo: the baseline tells a uniformly shrunken
  // outline from a larger distance, one image cannot).
  const bool estimate_deviations = views.size() > 1 && options.edge_deviation_mm > 0.0;
  const double deviation_sigma_m = 1e-3 * options.edge_deviation_mm;
  Deviations deviations;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    const auto correspondences = GateOutliers(
        views, pose, deviations,
        FindCorrespondences(projector, views, pose, hole, deviations, options, &counts), options);
    if (static_cast<int>(correspondences.size()) < kMinSupported) break;
    const Deviations before_deviations = deviations;
    const Eigen::Isometry3d updated =
        Solve(views, pose, correspondences, options, estimate_deviations ? &deviations : nullptr,
              deviation_sigma_m) *
        pose;
    result.iterations = iteration + 1;
    // How far the model moved in the images: the largest shift of a matched point.
    double largest_move_px = 0.0;
    for (const Correspondence& c : correspondences) {
      const View& view = views[c.view];
      const auto before =
          view.camera->Project(view.camera_from_left * pose * ModelPoint(c, before_deviations));
      const auto after =
          view.camera->Project(view.camera_from_left * updated * ModelPoint(c, deviations));
      if (before && after) largest_move_px = std::max(largest_move_px, (*after - *before).norm());
    }
    pose = updated;
    if (largest_move_px < options.converged_px) {
      settled = true;
      break;
    }
  }

  // Evidence at the final pose: correspondences found afresh and gated as in the iterations
  // (the inliers), their RMS distance, and the
  // covariance sigma^2 (J^T J)^-1 of δ (Gauss–Newton at the optimum, residual variance from the
  // inliers; neighbouring samples share image pixels, so it is a lower bound).
  // With deviations, the pose covariance is the 6 x 6 block of the inverse of the whole
  // information matrix (pose, deviations and their prior): the marginal over the deviations.
  const auto final_correspondences = GateOutliers(
      views, pose, deviations,
      FindCorrespondences(projector, views, pose, hole, deviations, options, &counts), options);
  std::map<int, int> column;  // deviation group -> column after the 6 pose parameters
  if (estimate_deviations) {
    for (const auto& [group, value] : deviations) {
      const int next = 6 + static_cast<int>(column.size());
      column[group] = next;
    }
  }
  const int n = 6 + static_cast<int>(column.size());
  Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(n, n);
  double sum_r2 = 0.0;
  int inliers = 0;
  std::vector<double> view_r2(views.size(), 0.0);
  std::vector<int> view_inliers(views.size(), 0);
  for (const Correspondence& c : final_correspondences) {
    Eigen::Matrix<double, 1, 6> j6;
    double jd = 0.0;
    const double r = ResidualAndJacobian(views[c.view], pose, c, deviations, &j6, &jd);
    if (!std::isfinite(r)) continue;
    Eigen::RowVectorXd j = Eigen::RowVectorXd::Zero(n);
    j.head<6>() = j6;
    if (const auto it = column.find(c.group); it != column.end()) j[it->second] = jd;
    jtj += j.transpose() * j;
    sum_r2 += r * r;
    ++inliers;
    view_r2[c.view] += r * r;
    ++view_inliers[c.view];
  }
  result.camera_from_object = Pose(pose, initial.target(), initial.source());
  for (const ViewCounts& c : counts) {
    result.samples += c.samples;
    result.supported += c.supported;
  }
  result.edge_support =
      result.samples > 0 ? static_cast<double>(result.supported) / result.samples : 0.0;
  result.residual_px = inliers > 0 ? std::sqrt(sum_r2 / inliers) : 0.0;
  if (inliers > 6) {
    const double sigma2 = sum_r2 / (inliers - 6);
    // The prior's information, in the same units as the edge terms (sigma2 per pixel^2).
    for (const auto& [group, col] : column) {
      jtj(col, col) += 1.0 / (deviation_sigma_m * deviation_sigma_m);
    }
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(jtj);
    if (lu.isInvertible()) result.covariance = sigma2 * lu.inverse().topLeftCorner<6, 6>();
  }
  for (const auto& [group, col] : column) {
    result.edge_deviations.push_back({group, deviations.at(group)});
  }
  const auto per_view = [&](int v, double* residual, double* support) {
    *residual = view_inliers[v] > 0 ? std::sqrt(view_r2[v] / view_inliers[v]) : 0.0;
    *support =
        counts[v].samples > 0 ? static_cast<double>(counts[v].supported) / counts[v].samples : 0.0;
  };
  per_view(0, &result.residual_left_px, &result.support_left);
  if (views.size() > 1) per_view(1, &result.residual_right_px, &result.support_right);
  result.converged = settled && result.supported >= kMinSupported &&
                     result.edge_support >= options.min_support && !result.covariance.isZero();
  return result;
}

}  // namespace

PixelRegion RefinementRegion(const ContourProjector& projector, const CameraModel& camera,
                             const Pose& camera_from_object, const RefineOptions& options,
                             double margin_px) {
  const auto samples = projector.Samples(camera, camera_from_object, options.sample_step_px);
  if (samples.empty()) return PixelRegion{};
  Eigen::Vector2d lo = samples.front().pixel;
  Eigen::Vector2d hi = lo;
  for (const ContourSample& s : samples) {
    lo = lo.cwiseMin(s.pixel);
    hi = hi.cwiseMax(s.pixel);
  }
  const double grow = options.search_distance_px + std::max(margin_px, 0.0) + 2.0;
  const int x0 = std::max(0, static_cast<int>(std::floor(lo.x() - grow)));
  const int y0 = std::max(0, static_cast<int>(std::floor(lo.y() - grow)));
  const int x1 = std::min(camera.width(), static_cast<int>(std::ceil(hi.x() + grow)) + 1);
  const int y1 = std::min(camera.height(), static_cast<int>(std::ceil(hi.y() + grow)) + 1);
  return PixelRegion{x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
}

RefinedPose RefinePose(const ContourProjector& projector, const CameraModel& camera,
                       const EdgeImage& edges, const Pose& initial_camera_from_object,
                       const RefineOptions& options) {
  View left;
  left.camera = &camera;
  left.edges = &edges;
  left.parameters = camera.Parameters();
  return Refine(projector, {left}, initial_camera_from_object, std::nullopt, options);
}

RefinedPose RefinePoseStereo(const ContourProjector& projector, const StereoRig& rig,
                             const EdgeImage& left, const EdgeImage& right,
                             const Pose& initial_camera_from_object,
                             const std::optional<HoleObservation>& hole,
                             const RefineOptions& options) {
  std::vector<View> views(2);
  views[0].camera = &rig.left();
  views[0].edges = &left;
  views[0].parameters = rig.left().Parameters();
  views[1].camera = &rig.right();
  views[1].edges = &right;
  views[1].camera_from_left = rig.right_from_left().isometry();
  views[1].parameters = rig.right().Parameters();
  if (hole) {
    views[0].rim_px = &hole->rim_left_px;
    views[1].rim_px = &hole->rim_right_px;
  }
  return Refine(projector, views, initial_camera_from_object, hole, options);
}

}  // namespace waymark::detection
