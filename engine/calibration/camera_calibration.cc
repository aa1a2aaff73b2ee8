// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/camera_calibration.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include "engine/calibration/calibration_cost.h"
#include "engine/calibration/calibration_impl.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/geometry/pose_stats.h"
#include "engine/geometry/rotation.h"

namespace waymark::calibration {
namespace {

using detail::PlatePointCost;
using detail::StereoRightPointCost;
using detail::FromBlock;
using detail::PoseBlock;
using detail::ToBlock;

// Stops the solver when the token is cancelled and reports progress per iteration.
class SolverMonitor final : public ceres::IterationCallback {
 public:
  SolverMonitor(const CancellationToken& cancel, ProgressSink& progress, int max_iterations,
                std::string stage)
      : cancel_(cancel), progress_(progress), max_(max_iterations), stage_(std::move(stage)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (cancel_.IsCancelled()) return ceres::SOLVER_ABORT;
    progress_.Report(std::min(1.0, static_cast<double>(summary.iteration) / max_), stage_);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const CancellationToken& cancel_;
  ProgressSink& progress_;
  int max_;
  std::string stage_;
};

// Runs the solver with the block ordering, cancellation and progress; throws Cancelled.
ceres::Solver::Summary RunSolver(ceres::Problem& problem, ceres::ParameterBlockOrdering* ordering,
                                 const ceres::Solver::Options& base, const CancellationToken& cancel,
                                 ProgressSink& progress, const std::string& stage) {
  ceres::Solver::Options options = base;
  options.linear_solver_ordering.reset(ordering);
  SolverMonitor monitor(cancel, progress, options.max_num_iterations, stage);
  options.callbacks.push_back(&monitor);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  cancel.ThrowIfCancelled();
  return summary;
}

std::vector<int> FixedIntrinsicIndices(const CalibrationOptions& o) {
  std::vector<int> fixed;
  if (o.fix_skew) fixed.push_back(4);
  if (o.fix_k3) fixed.push_back(7);
  if (o.fix_tangential) {
    fixed.push_back(8);
    fixed.push_back(9);
  }
  return fixed;
}

void ConfigureIntrinsics(ceres::Problem& problem, double* block, const CalibrationOptions& o) {
  problem.AddParameterBlock(block, CameraModel::kParameterCount);
  const std::vector<int> fixed = FixedIntrinsicIndices(o);
  if (!fixed.empty()) {
    problem.SetManifold(block, new ceres::SubsetManifold(CameraModel::kParameterCount, fixed));
  }
}

ceres::LossFunction* MakeLoss(const CalibrationOptions& o) {
  return o.huber_loss_px > 0.0 ? new ceres::HuberLoss(o.huber_loss_px) : nullptr;
}

ceres::Solver::Options SolverOptions(const CalibrationOptions& o) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  options.max_num_iterations = o.max_iterations;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-12;
  options.num_threads = 2;
  options.logging_type = ceres::SILENT;
  return options;
}

// Checks ids and sizes; returns an error message or empty.
std::string CheckObservations(const std::vector<PlateObservation>& views, std::size_t n_points,
                              const char* which) {
  for (std::size_t v = 0; v < views.size(); ++v) {
    const PlateObservation& obs = views[v];
    if (obs.point_ids.size() != obs.pixels.size()) {
      return std::string(which) + " view " + std::to_string(v) + ": " +
             std::to_string(obs.point_ids.size()) + " ids but " +
             std::to_string(obs.pixels.size()) + " pixels";
    }
    for (std::size_t i = 0; i < obs.point_ids.size(); ++i) {
      const int id = obs.point_ids[i];
      if (id < 0 || static_cast<std::size_t>(id) >= n_points) {
        return std::string(which) + " view " + std::to_string(v) + ": point id " +
               std::to_string(id) + " is not on the plate (" + std::to_string(n_points) +
               " points)";
      }
      if (!obs.pixels[i].allFinite()) {
        return std::string(which) + " view " + std::to_string(v) + ": non-finite pixel";
      }
    }
  }
  return {};
}

struct ResidualStats {
  double sum_sq = 0.0;
  double sum_norm = 0.0;
  int count = 0;
};

// Reprojection residual norms of one view through a given camera and pose.
ResidualStats ViewResiduals(const CameraModel& cam, const Pose& camera_from_plate,
                            const std::vector<Eigen::Vector3d>& plate_points,
                            const PlateObservation& obs) {
  ResidualStats s;
  for (std::size_t i = 0; i < obs.point_ids.size(); ++i) {
    const auto projected = cam.Project(camera_from_plate * plate_points[obs.point_ids[i]]);
    if (!projected) continue;
    const double r = (obs.pixels[i] - *projected).norm();
    s.sum_sq += r * r;
    s.sum_norm += r;
    ++s.count;
  }
  return s;
}

void FlagOutlierViews(std::vector<ViewReport>& views, double factor) {
  std::vector<double> rms;
  for (const ViewReport& v : views) {
    if (v.used) rms.push_back(v.rms_px);
  }
  if (rms.size() < 3) return;
  std::nth_element(rms.begin(), rms.begin() + rms.size() / 2, rms.end());
  const double median = rms[rms.size() / 2];
  for (ViewReport& v : views) {
    if (v.used && v.rms_px > factor * median && v.rms_px > 0.05) {
      v.outlier = true;
      std::ostringstream reason;
      reason.precision(3);
      reason << "reprojection RMS " << v.rms_px << " px is more than " << factor
             << " times the median " << median
             << " px: the plate may be blurred, partly occluded or badly detected in this view";
      v.reason = reason.str();
    }
  }
}

std::string JoinLines(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& line : lines) text += (text.empty() ? "" : "; ") + line;
  return text;
}

}  // namespace

std::vector<std::string> CalibrationOptions::Validate() const {
  std::vector<std::string> problems;
  if (!(huber_loss_px >= 0.0) || !std::isfinite(huber_loss_px)) {
    problems.push_back("huber_loss_px = " + std::to_string(huber_loss_px) +
                       ": must be finite and >= 0 (0 disables the robust loss)");
  }
  if (max_iterations < 1) {
    problems.push_back("max_iterations = " + std::to_string(max_iterations) + ": must be >= 1");
  }
  if (min_views < 3) {
    problems.push_back("min_views = " + std::to_string(min_views) +
                       ": must be >= 3 (focal length, principal point and distortion need "
                       "several plate orientations)");
  }
  if (min_points_per_view < 6) {
    problems.push_back("min_points_per_view = " + std::to_string(min_points_per_view) +
                       ": must be >= 6");
  }
  if (!(outlier_view_factor > 1.0)) {
    problems.push_back("outlier_view_factor = " + std::to_string(outlier_view_factor) +
                       ": must be > 1");
  }
  if (!(min_tilt_spread_deg >= 0.0)) {
    problems.push_back("min_tilt_spread_deg = " + std::to_string(min_tilt_spread_deg) +
                       ": must be >= 0");
  }
  return problems;
}

std::string ToString(CalibrationStatus status) {
  switch (status) {
    case CalibrationStatus::kOk:
      return "ok";
    case CalibrationStatus::kTooFewViews:
      return "too few views";
    case CalibrationStatus::kDegenerate:
      return "degenerate views";
    case CalibrationStatus::kNoConvergence:
      return "no convergence";
    case CalibrationStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

MonoCalibrationResult CalibrateMono(int width, int height,
                                    const std::vector<Eigen::Vector3d>& plate_points,
                                    const std::vector<PlateObservation>& views,
                                    const CalibrationOptions& options,
                                    const CancellationToken& cancel, ProgressSink& progress) {
  MonoCalibrationResult result;
  if (const auto problems = options.Validate(); !problems.empty()) {
    result.message = "invalid calibration options: " + JoinLines(problems);
    return result;
  }
  if (width <= 0 || height <= 0) {
    result.message = "image size must be positive, got " + std::to_string(width) + "x" +
                     std::to_string(height);
    return result;
  }
  if (plate_points.size() < 4) {
    result.message = "the plate needs at least 4 points, got " +
                     std::to_string(plate_points.size());
    return result;
  }
  if (const std::string error = CheckObservations(views, plate_points.size(), "camera");
      !error.empty()) {
    result.message = error;
    return result;
  }

  // Views with enough points enter the solve.
  result.views.resize(views.size());
  std::vector<int> used;
  for (std::size_t v = 0; v < views.size(); ++v) {
    ViewReport& report = result.views[v];
    report.view = static_cast<int>(v);
    report.points = static_cast<int>(views[v].point_ids.size());
    if (report.points < options.min_points_per_view) {
      report.reason = "only " + std::to_string(report.points) + " marks detected (need " +
                      std::to_string(options.min_points_per_view) + ")";
      continue;
    }
    used.push_back(static_cast<int>(v));
  }
  if (static_cast<int>(used.size()) < options.min_views) {
    result.status = CalibrationStatus::kTooFewViews;
    result.message = std::to_string(used.size()) + " of " + std::to_string(views.size()) +
                     " views show at least " + std::to_string(options.min_points_per_view) +
                     " plate marks (need " + std::to_string(options.min_views) +
                     " views). Capture more views with the whole plate visible, tilted in "
                     "different directions and near the image corners.";
    return result;
  }

  // Closed-form initialisation: focal length from the plate homographies, then PnP per view.
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  for (const int v : used) {
    std::vector<cv::Point3f> obj;
    std::vector<cv::Point2f> img;
    for (std::size_t i = 0; i < views[v].point_ids.size(); ++i) {
      const Eigen::Vector3d& p = plate_points[views[v].point_ids[i]];
      obj.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                       static_cast<float>(p.z()));
      img.emplace_back(static_cast<float>(views[v].pixels[i].x()),
                       static_cast<float>(views[v].pixels[i].y()));
    }
    object_points.push_back(std::move(obj));
    image_points.push_back(std::move(img));
  }
  const cv::Mat k0 = cv::initCameraMatrix2D(object_points, image_points, cv::Size(width, height));
  std::array<double, CameraModel::kParameterCount> intrinsics{};
  intrinsics[0] = k0.at<double>(0, 0);
  intrinsics[1] = k0.at<double>(1, 1);
  intrinsics[2] = k0.at<double>(0, 2);
  intrinsics[3] = k0.at<double>(1, 2);
  if (!(intrinsics[0] > 0.0) || !(intrinsics[1] > 0.0)) {
    result.status = CalibrationStatus::kDegenerate;
    result.message = "the closed-form initialisation found no valid focal length; the views are "
                     "probably all parallel to the image plane. Tilt the plate by 20-40 degrees.";
    return result;
  }
  std::vector<PoseBlock> poses(views.size());
  std::vector<Eigen::Vector3d> normals;
  for (std::size_t u = 0; u < used.size(); ++u) {
    cv::Mat rvec;
    cv::Mat tvec;
    std::vector<cv::Point3d> obj(object_points[u].begin(), object_points[u].end());
    std::vector<cv::Point2d> img(image_points[u].begin(), image_points[u].end());
    cv::solvePnP(obj, img, k0, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE);
    PoseBlock& b = poses[used[u]];
    for (int i = 0; i < 3; ++i) {
      b[i] = rvec.at<double>(i);
      b[3 + i] = tvec.at<double>(i);
    }
    normals.push_back(FromBlock(b).rotation().col(2));
  }
  double spread_rad = 0.0;
  for (std::size_t a = 0; a < normals.size(); ++a) {
    for (std::size_t b = a + 1; b < normals.size(); ++b) {
      spread_rad = std::max(spread_rad, std::acos(std::clamp(normals[a].dot(normals[b]), -1.0, 1.0)));
    }
  }
  if (DegFromRad(spread_rad) < options.min_tilt_spread_deg) {
    result.status = CalibrationStatus::kDegenerate;
    std::ostringstream message;
    message.precision(2);
    message << "all " << used.size() << " views show the plate at nearly the same tilt (normals "
            << "spread " << std::fixed << DegFromRad(spread_rad) << " deg, need "
            << options.min_tilt_spread_deg
            << " deg): focal length and distortion cannot be separated. Tilt the plate about "
               "its X and Y axes by 20-40 degrees in some views.";
    result.message = message.str();
    return result;
  }

  // Bundle adjustment of the intrinsics and all plate poses.
  ceres::Problem problem;
  ConfigureIntrinsics(problem, intrinsics.data(), options);
  ceres::ParameterBlockOrdering* ordering = new ceres::ParameterBlockOrdering;
  ordering->AddElementToGroup(intrinsics.data(), 1);
  int residual_count = 0;
  for (const int v : used) {
    ordering->AddElementToGroup(poses[v].data(), 0);
    for (std::size_t i = 0; i < views[v].point_ids.size(); ++i) {
      auto* cost = new ceres::AutoDiffCostFunction<PlatePointCost, 2, 10, 6>(
          new PlatePointCost(plate_points[views[v].point_ids[i]], views[v].pixels[i]));
      problem.AddResidualBlock(cost, MakeLoss(options), intrinsics.data(), poses[v].data());
      residual_count += 2;
    }
  }
  const ceres::Solver::Summary summary =
      RunSolver(problem, ordering, SolverOptions(options), cancel, progress, "bundle adjustment");
  result.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) {
    result.status = CalibrationStatus::kNoConvergence;
    result.message = "the bundle adjustment failed: " + summary.message;
    return result;
  }
  result.camera = CameraModel::FromParameters(
      width, height, std::vector<double>(intrinsics.begin(), intrinsics.end()));

  // Per-view and overall errors.
  ResidualStats total;
  for (const int v : used) {
    ViewReport& report = result.views[v];
    report.used = true;
    report.camera_from_plate =
        FromBlock(poses[v]).WithFrames(Frame::Camera(), Frame::Plate());
    const ResidualStats s = ViewResiduals(result.camera, report.camera_from_plate, plate_points,
                                          views[v]);
    report.rms_px = s.count > 0 ? std::sqrt(s.sum_sq / s.count) : 0.0;
    total.sum_sq += s.sum_sq;
    total.sum_norm += s.sum_norm;
    total.count += s.count;
  }
  FlagOutlierViews(result.views, options.outlier_view_factor);
  result.rms_px = total.count > 0 ? std::sqrt(total.sum_sq / total.count) : 0.0;
  result.mean_error_px = total.count > 0 ? total.sum_norm / total.count : 0.0;

  const int free_parameters = CameraModel::kParameterCount -
                              static_cast<int>(FixedIntrinsicIndices(options).size()) +
                              6 * static_cast<int>(used.size());
  const int dof = residual_count - free_parameters;
  result.noise_estimate_px = dof > 0 ? std::sqrt(2.0 * summary.final_cost / dof) : 0.0;

  if (options.compute_covariance && dof > 0) {
    ceres::Covariance::Options covariance_options;
    covariance_options.algorithm_type = ceres::DENSE_SVD;
    covariance_options.null_space_rank = -1;  // pseudo-inverse through fixed directions
    ceres::Covariance covariance(covariance_options);
    std::vector<std::pair<const double*, const double*>> blocks = {
        {intrinsics.data(), intrinsics.data()}};
    if (covariance.Compute(blocks, &problem)) {
      Eigen::Matrix<double, 10, 10, Eigen::RowMajor> c;
      covariance.GetCovarianceBlock(intrinsics.data(), intrinsics.data(), c.data());
      // Ceres assumes unit residual variance; scale by the estimated noise.
      const double scale = result.noise_estimate_px * result.noise_estimate_px;
      result.covariance = scale * c;
      result.parameter_std.resize(10);
      for (int i = 0; i < 10; ++i) {
        result.parameter_std[i] = std::sqrt(std::max(0.0, result.covariance(i, i)));
      }
    }
  }

  result.status = CalibrationStatus::kOk;
  std::ostringstream message;
  message.precision(3);
  message << "calibrated from " << used.size() << " of " << views.size()
          << " views: mean error " << result.mean_error_px << " px, RMS " << result.rms_px
          << " px";
  const auto outliers = std::count_if(result.views.begin(), result.views.end(),
                                      [](const ViewReport& v) { return v.outlier; });
  if (outliers > 0) message << "; " << outliers << " views look like outliers";
  result.message = message.str();
  progress.Report(1.0, "done");
  return result;
}

double RectificationError(const StereoRig& rig, const std::vector<PlateObservation>& left_views,
                          const std::vector<PlateObservation>& right_views) {
  Require(left_views.size() == right_views.size(),
          "rectification error: left and right view lists differ in length");
  double sum_over_views = 0.0;
  int views_used = 0;
  for (std::size_t v = 0; v < left_views.size(); ++v) {
    const PlateObservation& l = left_views[v];
    const PlateObservation& r = right_views[v];
    double sum = 0.0;
    int count = 0;
    for (std::size_t i = 0; i < l.point_ids.size(); ++i) {
      const auto it = std::find(r.point_ids.begin(), r.point_ids.end(), l.point_ids[i]);
      if (it == r.point_ids.end()) continue;
      const auto j = static_cast<std::size_t>(it - r.point_ids.begin());
      if (!rig.left().UndistortPixel(l.pixels[i]) || !rig.right().UndistortPixel(r.pixels[j])) {
        continue;
      }
      sum += rig.EpipolarDistancePx(l.pixels[i], r.pixels[j]);
      ++count;
    }
    if (count == 0) continue;
    sum_over_views += sum / count;  // Eq. 39: mean within a view, then over views
    ++views_used;
  }
  return views_used > 0 ? sum_over_views / views_used : 0.0;
}

StereoCalibrationResult CalibrateStereo(int width, int height,
                                        const std::vector<Eigen::Vector3d>& plate_points,
                                        const std::vector<PlateObservation>& left_views,
                                        const std::vector<PlateObservation>& right_views,
                                        const CalibrationOptions& options,
                                        const CancellationToken& cancel,
                                        ProgressSink& progress) {
  StereoCalibrationResult result;
  if (left_views.size() != right_views.size()) {
    result.message = "left and right view lists differ in length (" +
                     std::to_string(left_views.size()) + " vs " +
                     std::to_string(right_views.size()) + "): each plate placement needs one "
                     "observation per camera (an empty one when not seen)";
    return result;
  }
  SubProgress left_progress(progress, 0.0, 0.3);
  result.left_initial =
      CalibrateMono(width, height, plate_points, left_views, options, cancel, left_progress);
  if (!result.left_initial.IsUsable()) {
    result.status = result.left_initial.status;
    result.message = "left camera: " + result.left_initial.message;
    return result;
  }
  SubProgress right_progress(progress, 0.3, 0.6);
  result.right_initial =
      CalibrateMono(width, height, plate_points, right_views, options, cancel, right_progress);
  if (!result.right_initial.IsUsable()) {
    result.status = result.right_initial.status;
    result.message = "right camera: " + result.right_initial.message;
    return result;
  }

  // Placements seen (and used) by both cameras give right_from_left estimates.
  std::vector<int> pairs;
  std::vector<Pose> right_from_left_samples;
  for (std::size_t v = 0; v < left_views.size(); ++v) {
    const ViewReport& l = result.left_initial.views[v];
    const ViewReport& r = result.right_initial.views[v];
    if (!l.used || !r.used) continue;
    pairs.push_back(static_cast<int>(v));
    right_from_left_samples.push_back(
        (r.camera_from_plate.WithFrames({}, {}) * l.camera_from_plate.inverse().WithFrames({}, {})));
  }
  if (static_cast<int>(pairs.size()) < options.min_views) {
    result.status = CalibrationStatus::kTooFewViews;
    result.message = std::to_string(pairs.size()) + " plate placements are usable in both "
                     "cameras (need " + std::to_string(options.min_views) +
                     "). Keep the whole plate inside both images.";
    return result;
  }
  const Pose right_from_left_initial = MeanPose(right_from_left_samples).mean;

  std::vector<double> left_intr = result.left_initial.camera.Parameters();
  std::vector<double> right_intr = result.right_initial.camera.Parameters();
  PoseBlock extrinsic = ToBlock(right_from_left_initial);
  std::vector<PoseBlock> plate_poses(left_views.size());
  ceres::Problem problem;
  ConfigureIntrinsics(problem, left_intr.data(), options);
  ConfigureIntrinsics(problem, right_intr.data(), options);
  ceres::ParameterBlockOrdering* ordering = new ceres::ParameterBlockOrdering;
  ordering->AddElementToGroup(left_intr.data(), 1);
  ordering->AddElementToGroup(right_intr.data(), 1);
  ordering->AddElementToGroup(extrinsic.data(), 1);
  for (std::size_t v = 0; v < left_views.size(); ++v) {
    if (!result.left_initial.views[v].used) continue;
    plate_poses[v] = ToBlock(result.left_initial.views[v].camera_from_plate);
    ordering->AddElementToGroup(plate_poses[v].data(), 0);
    const PlateObservation& l = left_views[v];
    for (std::size_t i = 0; i < l.point_ids.size(); ++i) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PlatePointCost, 2, 10, 6>(
                                   new PlatePointCost(plate_points[l.point_ids[i]], l.pixels[i])),
                               MakeLoss(options), left_intr.data(), plate_poses[v].data());
    }
    if (!result.right_initial.views[v].used) continue;
    const PlateObservation& r = right_views[v];
    for (std::size_t i = 0; i < r.point_ids.size(); ++i) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<StereoRightPointCost, 2, 10, 6, 6>(
              new StereoRightPointCost(plate_points[r.point_ids[i]], r.pixels[i])),
          MakeLoss(options), right_intr.data(), extrinsic.data(), plate_poses[v].data());
    }
  }
  SubProgress joint_progress(progress, 0.6, 0.95);
  const ceres::Solver::Summary summary = RunSolver(problem, ordering, SolverOptions(options), cancel,
                                                   joint_progress, "joint stereo solve");
  result.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) {
    result.status = CalibrationStatus::kNoConvergence;
    result.message = "the joint stereo solve failed: " + summary.message;
    return result;
  }
  const CameraModel left_cam = CameraModel::FromParameters(width, height, left_intr);
  const CameraModel right_cam = CameraModel::FromParameters(width, height, right_intr);
  const Pose right_from_left = FromBlock(extrinsic);
  result.rig.emplace(left_cam, right_cam, right_from_left);

  ResidualStats left_total;
  ResidualStats right_total;
  result.left_views = result.left_initial.views;
  result.right_views = result.right_initial.views;
  for (std::size_t v = 0; v < left_views.size(); ++v) {
    if (!result.left_views[v].used) continue;
    const Pose left_from_plate = FromBlock(plate_poses[v]);
    ViewReport& lr = result.left_views[v];
    lr.camera_from_plate = left_from_plate.WithFrames(Frame::Camera(), Frame::Plate());
    const ResidualStats ls = ViewResiduals(left_cam, left_from_plate, plate_points, left_views[v]);
    lr.rms_px = ls.count > 0 ? std::sqrt(ls.sum_sq / ls.count) : 0.0;
    left_total.sum_sq += ls.sum_sq;
    left_total.sum_norm += ls.sum_norm;
    left_total.count += ls.count;
    ViewReport& rr = result.right_views[v];
    if (!rr.used) continue;
    const Pose right_from_plate = right_from_left * left_from_plate;
    rr.camera_from_plate = right_from_plate.WithFrames(Frame::RightCamera(), Frame::Plate());
    const ResidualStats rs =
        ViewResiduals(right_cam, right_from_plate, plate_points, right_views[v]);
    rr.rms_px = rs.count > 0 ? std::sqrt(rs.sum_sq / rs.count) : 0.0;
    right_total.sum_sq += rs.sum_sq;
    right_total.sum_norm += rs.sum_norm;
    right_total.count += rs.count;
  }
  FlagOutlierViews(result.left_views, options.outlier_view_factor);
  FlagOutlierViews(result.right_views, options.outlier_view_factor);
  result.mean_error_left_px = left_total.count ? left_total.sum_norm / left_total.count : 0.0;
  result.mean_error_right_px = right_total.count ? right_total.sum_norm / right_total.count : 0.0;
  const int n = left_total.count + right_total.count;
  result.rms_px = n > 0 ? std::sqrt((left_total.sum_sq + right_total.sum_sq) / n) : 0.0;

  // Eq. 39 for the joint solution; Eq. 40: the best single placement's own extrinsics.
  result.rectification_error_px = RectificationError(*result.rig, left_views, right_views);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const StereoRig single(result.left_initial.camera, result.right_initial.camera,
                           right_from_left_samples[k]);
    const double e = RectificationError(single, left_views, right_views);
    if (e < best) {
      best = e;
      result.best_single_view = pairs[k];
    }
  }
  result.best_single_view_rectification_error_px = best;

  if (options.compute_covariance) {
    ceres::Covariance::Options covariance_options;
    covariance_options.algorithm_type = ceres::DENSE_SVD;
    covariance_options.null_space_rank = -1;
    ceres::Covariance covariance(covariance_options);
    std::vector<std::pair<const double*, const double*>> blocks = {
        {extrinsic.data(), extrinsic.data()},
        {left_intr.data(), left_intr.data()},
        {right_intr.data(), right_intr.data()}};
    const int free_parameters =
        2 * (CameraModel::kParameterCount - static_cast<int>(FixedIntrinsicIndices(options).size())) +
        6 + 6 * static_cast<int>(std::count_if(result.left_initial.views.begin(),
                                               result.left_initial.views.end(),
                                               [](const ViewReport& v) { return v.used; }));
    // Only the used placements have a plate pose in the problem (unused views add no dof).
    const int dof = 2 * n - free_parameters;
    if (dof > 0 && covariance.Compute(blocks, &problem)) {
      Eigen::Matrix<double, 6, 6, Eigen::RowMajor> c;
      covariance.GetCovarianceBlock(extrinsic.data(), extrinsic.data(), c.data());
      const double scale = 2.0 * summary.final_cost / dof;
      result.extrinsic_std.resize(6);
      for (int i = 0; i < 6; ++i) result.extrinsic_std[i] = std::sqrt(std::max(0.0, scale * c(i, i)));
      Eigen::Matrix<double, 10, 10, Eigen::RowMajor> ci;
      for (auto [block, out] : {std::pair{left_intr.data(), &result.left_parameter_std},
                                std::pair{right_intr.data(), &result.right_parameter_std}}) {
        covariance.GetCovarianceBlock(block, block, ci.data());
        out->resize(10);
        for (int i = 0; i < 10; ++i) (*out)[i] = std::sqrt(std::max(0.0, scale * ci(i, i)));
      }
    }
  }

  result.status = CalibrationStatus::kOk;
  std::ostringstream message;
  message.precision(3);
  message << "stereo calibrated from " << pairs.size() << " placements: mean error left "
          << result.mean_error_left_px << " px, right " << result.mean_error_right_px
          << " px, rectification error " << result.rectification_error_px << " px";
  result.message = message.str();
  progress.Report(1.0, "done");
  return result;
}

}  // namespace waymark::calibration
