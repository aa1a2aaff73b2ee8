// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/camera_calibration.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <optional>
#include <sstream>

#include "engine/calibration/calibration_cost.h"
#include "engine/calibration/calibration_impl.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/geometry/pose_stats.h"
#include "engine/geometry/rotation.h"

namespace waymark::calibration {
namespace {

using detail::FromBlock;
using detail::PlatePointCost;
using detail::PoseBlock;
using detail::StereoRightPointCost;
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
                                 const ceres::Solver::Options& base,
                                 const CancellationToken& cancel, ProgressSink& progress,
                                 const std::string& stage) {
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

// Why the inputs of a mono calibration cannot be used (the first problem found); empty if none.
std::string MonoInputProblem(int width, int height,
                             const std::vector<Eigen::Vector3d>& plate_points,
                             const std::vector<PlateObservation>& views,
                             const CalibrationOptions& options) {
  if (const auto problems = options.Validate(); !problems.empty()) {
    return "invalid calibration options: " + Join(problems, "; ");
  }
  if (width <= 0 || height <= 0) {
    return "image size must be positive, got " + std::to_string(width) + "x" +
           std::to_string(height);
  }
  if (plate_points.size() < 4) {
    return "the plate needs at least 4 points, got " + std::to_string(plate_points.size());
  }
  return CheckObservations(views, plate_points.size(), "camera");
}

// The views with enough marks to enter the solve; every view gets its report (and the others
// the reason they were left out).
std::vector<int> SelectViews(const std::vector<PlateObservation>& views,
                             const CalibrationOptions& options, std::vector<ViewReport>& reports) {
  reports.resize(views.size());
  std::vector<int> used;
  for (std::size_t v = 0; v < views.size(); ++v) {
    ViewReport& report = reports[v];
    report.view = static_cast<int>(v);
    report.points = static_cast<int>(views[v].point_ids.size());
    if (report.points < options.min_points_per_view) {
      report.reason = "only " + std::to_string(report.points) + " marks detected (need " +
                      std::to_string(options.min_points_per_view) + ")";
      continue;
    }
    used.push_back(static_cast<int>(v));
  }
  return used;
}

// Fewer usable views than min_views: sets the status and a message that says what to do.
bool TooFewViews(std::size_t used_count, std::size_t view_count, const CalibrationOptions& options,
                 MonoCalibrationResult& result) {
  if (static_cast<int>(used_count) >= options.min_views) return false;
  result.status = CalibrationStatus::kTooFewViews;
  result.message = std::to_string(used_count) + " of " + std::to_string(view_count) +
                   " views show at least " + std::to_string(options.min_points_per_view) +
                   " plate marks (need " + std::to_string(options.min_views) +
                   " views). Capture more views with the whole plate visible, tilted in "
                   "different directions and near the image corners.";
  return true;
}

// The used views' plate points and pixels in the float layout initCameraMatrix2D expects.
struct CvViewPoints {
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
};

CvViewPoints ToCvViewPoints(const std::vector<Eigen::Vector3d>& plate_points,
                            const std::vector<PlateObservation>& views,
                            const std::vector<int>& used) {
  CvViewPoints points;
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
    points.object_points.push_back(std::move(obj));
    points.image_points.push_back(std::move(img));
  }
  return points;
}

using Intrinsics = std::array<double, CameraModel::kParameterCount>;

// The closed-form start of the bundle adjustment.
struct MonoStart {
  Intrinsics intrinsics{};
  std::vector<PoseBlock> poses;          // camera_from_plate per input view (used views only)
  std::vector<Eigen::Vector3d> normals;  // the plate normal in the camera, per used view
};

// Closed-form initialisation: focal length from the plate homographies, then PnP per view.
// nullopt when no valid focal length comes out (the views are all parallel to the image plane).
std::optional<MonoStart> ClosedFormStart(int width, int height,
                                         const std::vector<Eigen::Vector3d>& plate_points,
                                         const std::vector<PlateObservation>& views,
                                         const std::vector<int>& used) {
  const CvViewPoints points = ToCvViewPoints(plate_points, views, used);
  const cv::Mat k0 =
      cv::initCameraMatrix2D(points.object_points, points.image_points, cv::Size(width, height));
  MonoStart start;
  start.intrinsics[0] = k0.at<double>(0, 0);
  start.intrinsics[1] = k0.at<double>(1, 1);
  start.intrinsics[2] = k0.at<double>(0, 2);
  start.intrinsics[3] = k0.at<double>(1, 2);
  if (!(start.intrinsics[0] > 0.0) || !(start.intrinsics[1] > 0.0)) return std::nullopt;
  start.poses.resize(views.size());
  for (std::size_t u = 0; u < used.size(); ++u) {
    cv::Mat rvec;
    cv::Mat tvec;
    std::vector<cv::Point3d> obj(points.object_points[u].begin(), points.object_points[u].end());
    std::vector<cv::Point2d> img(points.image_points[u].begin(), points.image_points[u].end());
    cv::solvePnP(obj, img, k0, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE);
    PoseBlock& b = start.poses[used[u]];
    for (int i = 0; i < 3; ++i) {
      b[i] = rvec.at<double>(i);
      b[3 + i] = tvec.at<double>(i);
    }
    start.normals.push_back(FromBlock(b).rotation().col(2));
  }
  return start;
}

// Largest angle between two plate normals (degrees).
double TiltSpreadDeg(const std::vector<Eigen::Vector3d>& normals) {
  double spread_rad = 0.0;
  for (std::size_t a = 0; a < normals.size(); ++a) {
    for (std::size_t b = a + 1; b < normals.size(); ++b) {
      spread_rad =
          std::max(spread_rad, std::acos(std::clamp(normals[a].dot(normals[b]), -1.0, 1.0)));
    }
  }
  return DegFromRad(spread_rad);
}

// All views at nearly one tilt, so focal length and distortion cannot be separated: sets the
// status and a message that says what to do.
bool SameTilt(double spread_deg, std::size_t used_count, const CalibrationOptions& options,
              MonoCalibrationResult& result) {
  if (!(spread_deg < options.min_tilt_spread_deg)) return false;
  result.status = CalibrationStatus::kDegenerate;
  std::ostringstream message;
  message.precision(2);
  message << "all " << used_count << " views show the plate at nearly the same tilt (normals "
          << "spread " << std::fixed << spread_deg << " deg, need " << options.min_tilt_spread_deg
          << " deg): focal length and distortion cannot be separated. Tilt the plate about "
             "its X and Y axes by 20-40 degrees in some views.";
  result.message = message.str();
  return true;
}

// The bundle adjustment's residuals: every mark of every used view against the intrinsics and
// its plate pose. Returns the number of residuals (2 per mark) and fills the Schur ordering
// (plate poses eliminated first).
int AddMonoResiduals(ceres::Problem& problem, ceres::ParameterBlockOrdering& ordering,
                     MonoStart& start, const std::vector<Eigen::Vector3d>& plate_points,
                     const std::vector<PlateObservation>& views, const std::vector<int>& used,
                     const CalibrationOptions& options) {
  ConfigureIntrinsics(problem, start.intrinsics.data(), options);
  ordering.AddElementToGroup(start.intrinsics.data(), 1);
  int residual_count = 0;
  for (const int v : used) {
    ordering.AddElementToGroup(start.poses[v].data(), 0);
    for (std::size_t i = 0; i < views[v].point_ids.size(); ++i) {
      auto* cost = new ceres::AutoDiffCostFunction<PlatePointCost, 2, 10, 6>(
          new PlatePointCost(plate_points[views[v].point_ids[i]], views[v].pixels[i]));
      problem.AddResidualBlock(cost, MakeLoss(options), start.intrinsics.data(),
                               start.poses[v].data());
      residual_count += 2;
    }
  }
  return residual_count;
}

// Adds one view's residuals to a camera's total.
void Accumulate(const ResidualStats& view, ResidualStats& total) {
  total.sum_sq += view.sum_sq;
  total.sum_norm += view.sum_norm;
  total.count += view.count;
}

double Rms(const ResidualStats& s) { return s.count > 0 ? std::sqrt(s.sum_sq / s.count) : 0.0; }

// Per-view errors after the bundle adjustment (and their outliers); returns the total.
ResidualStats ReportMonoViews(const std::vector<PoseBlock>& poses,
                              const std::vector<Eigen::Vector3d>& plate_points,
                              const std::vector<PlateObservation>& views,
                              const std::vector<int>& used, const CalibrationOptions& options,
                              MonoCalibrationResult& result) {
  ResidualStats total;
  for (const int v : used) {
    ViewReport& report = result.views[v];
    report.used = true;
    report.camera_from_plate = FromBlock(poses[v]).WithFrames(Frame::Camera(), Frame::Plate());
    const ResidualStats s =
        ViewResiduals(result.camera, report.camera_from_plate, plate_points, views[v]);
    report.rms_px = Rms(s);
    Accumulate(s, total);
  }
  FlagOutlierViews(result.views, options.outlier_view_factor);
  return total;
}

// The intrinsics' covariance, scaled from Ceres's unit residual variance by the estimated noise.
void MonoCovariance(ceres::Problem& problem, Intrinsics& intrinsics,
                    MonoCalibrationResult& result) {
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.null_space_rank = -1;  // pseudo-inverse through fixed directions
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> blocks = {
      {intrinsics.data(), intrinsics.data()}};
  if (!covariance.Compute(blocks, &problem)) return;
  Eigen::Matrix<double, 10, 10, Eigen::RowMajor> c;
  covariance.GetCovarianceBlock(intrinsics.data(), intrinsics.data(), c.data());
  const double scale = result.noise_estimate_px * result.noise_estimate_px;
  result.covariance = scale * c;
  result.parameter_std.resize(10);
  for (int i = 0; i < 10; ++i) {
    result.parameter_std[i] = std::sqrt(std::max(0.0, result.covariance(i, i)));
  }
}

// The one-line summary of a mono calibration that succeeded.
std::string MonoSuccessMessage(std::size_t used_count, std::size_t view_count,
                               const MonoCalibrationResult& result) {
  std::ostringstream message;
  message.precision(3);
  message << "calibrated from " << used_count << " of " << view_count << " views: mean error "
          << result.mean_error_px << " px, RMS " << result.rms_px << " px";
  const auto outliers = std::count_if(result.views.begin(), result.views.end(),
                                      [](const ViewReport& v) { return v.outlier; });
  if (outliers > 0) message << "; " << outliers << " views look like outliers";
  return message.str();
}

// Each camera on its own first: the joint solve starts from these. False when either fails (the
// result says which camera and why).
bool CalibrateEachCamera(int width, int height, const std::vector<Eigen::Vector3d>& plate_points,
                         const std::vector<PlateObservation>& left_views,
                         const std::vector<PlateObservation>& right_views,
                         const CalibrationOptions& options, const CancellationToken& cancel,
                         ProgressSink& progress, StereoCalibrationResult& result) {
  SubProgress left_progress(progress, 0.0, 0.3);
  result.left_initial =
      CalibrateMono(width, height, plate_points, left_views, options, cancel, left_progress);
  if (!result.left_initial.IsUsable()) {
    result.status = result.left_initial.status;
    result.message = "left camera: " + result.left_initial.message;
    return false;
  }
  SubProgress right_progress(progress, 0.3, 0.6);
  result.right_initial =
      CalibrateMono(width, height, plate_points, right_views, options, cancel, right_progress);
  if (!result.right_initial.IsUsable()) {
    result.status = result.right_initial.status;
    result.message = "right camera: " + result.right_initial.message;
    return false;
  }
  return true;
}

// Fewer placements usable in both cameras than min_views: sets the status and a message that
// says what to do.
bool TooFewPairs(std::size_t pair_count, const CalibrationOptions& options,
                 StereoCalibrationResult& result) {
  if (static_cast<int>(pair_count) >= options.min_views) return false;
  result.status = CalibrationStatus::kTooFewViews;
  result.message =
      std::to_string(pair_count) + " plate placements are usable in both cameras (need " +
      std::to_string(options.min_views) + "). Keep the whole plate inside both images.";
  return true;
}

// The placements used by both mono calibrations, each with its own right_from_left estimate.
struct StereoPairs {
  std::vector<int> views;
  std::vector<Pose> right_from_left;  // bare: right camera_from_plate * left plate_from_camera
};

StereoPairs PairsUsedByBoth(const MonoCalibrationResult& left, const MonoCalibrationResult& right) {
  StereoPairs pairs;
  for (std::size_t v = 0; v < left.views.size(); ++v) {
    const ViewReport& l = left.views[v];
    const ViewReport& r = right.views[v];
    if (!l.used || !r.used) continue;
    pairs.views.push_back(static_cast<int>(v));
    pairs.right_from_left.push_back((r.camera_from_plate.WithFrames({}, {}) *
                                     l.camera_from_plate.inverse().WithFrames({}, {})));
  }
  return pairs;
}

// The parameter blocks of the joint stereo solve, started from the mono calibrations.
struct StereoBlocks {
  std::vector<double> left_intr;
  std::vector<double> right_intr;
  PoseBlock extrinsic;                 // right_from_left
  std::vector<PoseBlock> plate_poses;  // left camera_from_plate per view (used views only)
};

// The joint solve's residuals: the left marks against the left intrinsics and the plate pose,
// the right marks through right_from_left as well. Returns the Schur ordering (plate poses
// eliminated first).
std::unique_ptr<ceres::ParameterBlockOrdering> AddStereoResiduals(
    ceres::Problem& problem, StereoBlocks& blocks, const StereoCalibrationResult& result,
    const std::vector<Eigen::Vector3d>& plate_points,
    const std::vector<PlateObservation>& left_views,
    const std::vector<PlateObservation>& right_views, const CalibrationOptions& options) {
  ConfigureIntrinsics(problem, blocks.left_intr.data(), options);
  ConfigureIntrinsics(problem, blocks.right_intr.data(), options);
  auto ordering = std::make_unique<ceres::ParameterBlockOrdering>();
  ordering->AddElementToGroup(blocks.left_intr.data(), 1);
  ordering->AddElementToGroup(blocks.right_intr.data(), 1);
  ordering->AddElementToGroup(blocks.extrinsic.data(), 1);
  for (std::size_t v = 0; v < left_views.size(); ++v) {
    if (!result.left_initial.views[v].used) continue;
    PoseBlock& plate_pose = blocks.plate_poses[v];
    plate_pose = ToBlock(result.left_initial.views[v].camera_from_plate);
    ordering->AddElementToGroup(plate_pose.data(), 0);
    const PlateObservation& l = left_views[v];
    for (std::size_t i = 0; i < l.point_ids.size(); ++i) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PlatePointCost, 2, 10, 6>(
                                   new PlatePointCost(plate_points[l.point_ids[i]], l.pixels[i])),
                               MakeLoss(options), blocks.left_intr.data(), plate_pose.data());
    }
    if (!result.right_initial.views[v].used) continue;
    const PlateObservation& r = right_views[v];
    for (std::size_t i = 0; i < r.point_ids.size(); ++i) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<StereoRightPointCost, 2, 10, 6, 6>(
              new StereoRightPointCost(plate_points[r.point_ids[i]], r.pixels[i])),
          MakeLoss(options), blocks.right_intr.data(), blocks.extrinsic.data(), plate_pose.data());
    }
  }
  return ordering;
}

// Per-view errors of both cameras after the joint solve (right_from_left bare), their outliers,
// and the mean and RMS errors; returns the number of marks over both cameras.
int ReportStereoViews(const CameraModel& left_cam, const CameraModel& right_cam,
                      const Pose& right_from_left, const std::vector<PoseBlock>& plate_poses,
                      const std::vector<Eigen::Vector3d>& plate_points,
                      const std::vector<PlateObservation>& left_views,
                      const std::vector<PlateObservation>& right_views,
                      const CalibrationOptions& options, StereoCalibrationResult& result) {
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
    lr.rms_px = Rms(ls);
    Accumulate(ls, left_total);
    ViewReport& rr = result.right_views[v];
    if (!rr.used) continue;
    const Pose right_from_plate = right_from_left * left_from_plate;
    rr.camera_from_plate = right_from_plate.WithFrames(Frame::RightCamera(), Frame::Plate());
    const ResidualStats rs =
        ViewResiduals(right_cam, right_from_plate, plate_points, right_views[v]);
    rr.rms_px = Rms(rs);
    Accumulate(rs, right_total);
  }
  FlagOutlierViews(result.left_views, options.outlier_view_factor);
  FlagOutlierViews(result.right_views, options.outlier_view_factor);
  result.mean_error_left_px = left_total.count ? left_total.sum_norm / left_total.count : 0.0;
  result.mean_error_right_px = right_total.count ? right_total.sum_norm / right_total.count : 0.0;
  const int n = left_total.count + right_total.count;
  result.rms_px = n > 0 ? std::sqrt((left_total.sum_sq + right_total.sum_sq) / n) : 0.0;
  return n;
}

// Eq. 39 for the joint solution; Eq. 40: the best single placement's own extrinsics.
void ReportRectificationErrors(const StereoPairs& pairs,
                               const std::vector<PlateObservation>& left_views,
                               const std::vector<PlateObservation>& right_views,
                               StereoCalibrationResult& result) {
  result.rectification_error_px = RectificationError(*result.rig, left_views, right_views);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < pairs.views.size(); ++k) {
    const StereoRig single(result.left_initial.camera, result.right_initial.camera,
                           pairs.right_from_left[k]);
    const double e = RectificationError(single, left_views, right_views);
    if (e < best) {
      best = e;
      result.best_single_view = pairs.views[k];
    }
  }
  result.best_single_view_rectification_error_px = best;
}

// Standard deviations of right_from_left and both intrinsics, the covariance scaled by the
// observed residual variance; left empty when dof <= 0 or the covariance is rank deficient.
void StereoCovariance(ceres::Problem& problem, StereoBlocks& blocks, int mark_count,
                      double final_cost, const CalibrationOptions& options,
                      StereoCalibrationResult& result) {
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.null_space_rank = -1;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> covariance_blocks = {
      {blocks.extrinsic.data(), blocks.extrinsic.data()},
      {blocks.left_intr.data(), blocks.left_intr.data()},
      {blocks.right_intr.data(), blocks.right_intr.data()}};
  const int free_parameters =
      2 * (CameraModel::kParameterCount - static_cast<int>(FixedIntrinsicIndices(options).size())) +
      6 +
      6 * static_cast<int>(std::count_if(result.left_initial.views.begin(),
                                         result.left_initial.views.end(),
                                         [](const ViewReport& v) { return v.used; }));
  // Only the used placements have a plate pose in the problem (unused views add no dof).
  const int dof = 2 * mark_count - free_parameters;
  if (!(dof > 0 && covariance.Compute(covariance_blocks, &problem))) return;
  Eigen::Matrix<double, 6, 6, Eigen::RowMajor> c;
  covariance.GetCovarianceBlock(blocks.extrinsic.data(), blocks.extrinsic.data(), c.data());
  const double scale = 2.0 * final_cost / dof;
  result.extrinsic_std.resize(6);
  for (int i = 0; i < 6; ++i) result.extrinsic_std[i] = std::sqrt(std::max(0.0, scale * c(i, i)));
  Eigen::Matrix<double, 10, 10, Eigen::RowMajor> ci;
  for (auto [block, out] : {std::pair{blocks.left_intr.data(), &result.left_parameter_std},
                            std::pair{blocks.right_intr.data(), &result.right_parameter_std}}) {
    covariance.GetCovarianceBlock(block, block, ci.data());
    out->resize(10);
    for (int i = 0; i < 10; ++i) (*out)[i] = std::sqrt(std::max(0.0, scale * ci(i, i)));
  }
}

// The one-line summary of a stereo calibration that succeeded.
std::string StereoSuccessMessage(std::size_t pair_count, const StereoCalibrationResult& result) {
  std::ostringstream message;
  message.precision(3);
  message << "stereo calibrated from " << pair_count << " placements: mean error left "
          << result.mean_error_left_px << " px, right " << result.mean_error_right_px
          << " px, rectification error " << result.rectification_error_px << " px";
  return message.str();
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
  result.message = MonoInputProblem(width, height, plate_points, views, options);
  if (!result.message.empty()) return result;
  const std::vector<int> used = SelectViews(views, options, result.views);
  if (TooFewViews(used.size(), views.size(), options, result)) return result;

  std::optional<MonoStart> start = ClosedFormStart(width, height, plate_points, views, used);
  if (!start) {
    result.status = CalibrationStatus::kDegenerate;
    result.message =
        "the closed-form initialisation found no valid focal length; the views are "
        "probably all parallel to the image plane. Tilt the plate by 20-40 degrees.";
    return result;
  }
  if (SameTilt(TiltSpreadDeg(start->normals), used.size(), options, result)) return result;

  // Bundle adjustment of the intrinsics and all plate poses.
  ceres::Problem problem;
  auto ordering = std::make_unique<ceres::ParameterBlockOrdering>();
  const int residual_count =
      AddMonoResiduals(problem, *ordering, *start, plate_points, views, used, options);
  const ceres::Solver::Summary summary = RunSolver(
      problem, ordering.release(), SolverOptions(options), cancel, progress, "bundle adjustment");
  result.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) {
    result.status = CalibrationStatus::kNoConvergence;
    result.message = "the bundle adjustment failed: " + summary.message;
    return result;
  }
  result.camera = CameraModel::FromParameters(
      width, height, std::vector<double>(start->intrinsics.begin(), start->intrinsics.end()));

  const ResidualStats total =
      ReportMonoViews(start->poses, plate_points, views, used, options, result);
  result.rms_px = Rms(total);
  result.mean_error_px = total.count > 0 ? total.sum_norm / total.count : 0.0;
  const int free_parameters = CameraModel::kParameterCount -
                              static_cast<int>(FixedIntrinsicIndices(options).size()) +
                              6 * static_cast<int>(used.size());
  const int dof = residual_count - free_parameters;
  result.noise_estimate_px = dof > 0 ? std::sqrt(2.0 * summary.final_cost / dof) : 0.0;
  if (options.compute_covariance && dof > 0) MonoCovariance(problem, start->intrinsics, result);

  result.status = CalibrationStatus::kOk;
  result.message = MonoSuccessMessage(used.size(), views.size(), result);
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
                                        const CancellationToken& cancel, ProgressSink& progress) {
  StereoCalibrationResult result;
  if (left_views.size() != right_views.size()) {
    result.message = "left and right view lists differ in length (" +
                     std::to_string(left_views.size()) + " vs " +
                     std::to_string(right_views.size()) +
                     "): each plate placement needs one "
                     "observation per camera (an empty one when not seen)";
    return result;
  }
  if (!CalibrateEachCamera(width, height, plate_points, left_views, right_views, options, cancel,
                           progress, result)) {
    return result;
  }
  const StereoPairs pairs = PairsUsedByBoth(result.left_initial, result.right_initial);
  if (TooFewPairs(pairs.views.size(), options, result)) return result;

  // Joint solve of both intrinsics, right_from_left and every plate pose.
  StereoBlocks blocks{
      result.left_initial.camera.Parameters(), result.right_initial.camera.Parameters(),
      ToBlock(MeanPose(pairs.right_from_left).mean), std::vector<PoseBlock>(left_views.size())};
  ceres::Problem problem;
  std::unique_ptr<ceres::ParameterBlockOrdering> ordering =
      AddStereoResiduals(problem, blocks, result, plate_points, left_views, right_views, options);
  SubProgress joint_progress(progress, 0.6, 0.95);
  const ceres::Solver::Summary summary =
      RunSolver(problem, ordering.release(), SolverOptions(options), cancel, joint_progress,
                "joint stereo solve");
  result.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) {
    result.status = CalibrationStatus::kNoConvergence;
    result.message = "the joint stereo solve failed: " + summary.message;
    return result;
  }
  const CameraModel left_cam = CameraModel::FromParameters(width, height, blocks.left_intr);
  const CameraModel right_cam = CameraModel::FromParameters(width, height, blocks.right_intr);
  const Pose right_from_left = FromBlock(blocks.extrinsic);
  result.rig.emplace(left_cam, right_cam, right_from_left);

  const int mark_count = ReportStereoViews(left_cam, right_cam, right_from_left, blocks.plate_poses,
                                           plate_points, left_views, right_views, options, result);
  ReportRectificationErrors(pairs, left_views, right_views, result);
  if (options.compute_covariance) {
    StereoCovariance(problem, blocks, mark_count, summary.final_cost, options, result);
  }

  result.status = CalibrationStatus::kOk;
  result.message = StereoSuccessMessage(pairs.views.size(), result);
  progress.Report(1.0, "done");
  return result;
}

}  // namespace waymark::calibration
