// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/hand_eye.h"

#include <ceres/ceres.h>

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <optional>
#include <sstream>

#include "engine/calibration/calibration_cost.h"
#include "engine/calibration/calibration_impl.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/geometry/pose_stats.h"
#include "engine/geometry/rigid_fit.h"
#include "engine/geometry/rotation.h"

namespace waymark::calibration {
namespace {

using detail::FromBlock;
using detail::HandEyePointCost;
using detail::PoseBlock;
using detail::ToBlock;

// Plain isometries: the hand-eye algebra mixes frames in ways Pose's checks would reject.
Pose Bare(const Pose& p) { return p.WithFrames({}, {}); }

bool IsPlausibleRotation(const cv::Mat& r) {
  if (r.empty() || r.rows != 3 || r.cols != 3) return false;
  Eigen::Matrix3d m;
  cv::cv2eigen(r, m);
  return m.allFinite() && (m.transpose() * m - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
         m.determinant() > 0.0;
}

std::optional<Pose> PoseFromCv(const cv::Mat& r, const cv::Mat& t) {
  if (!IsPlausibleRotation(r) || t.empty() || t.total() != 3) return std::nullopt;
  Eigen::Matrix3d rm;
  cv::cv2eigen(r, rm);
  Eigen::Vector3d tv(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  if (!tv.allFinite()) return std::nullopt;
  return Pose(NearestRotation(rm), tv);
}

struct ChainSummary {
  std::vector<ChainError> errors;
  double mean_t_mm = 0.0, max_t_mm = 0.0, mean_r_deg = 0.0, max_r_deg = 0.0;
};

// Eq. 87: Z^-1 * base_from_flange_i * X * camera_from_plate_i should be the identity.
ChainSummary ChainErrors(const Pose& x, const Pose& z, const std::vector<int>& pose_index,
                         const std::vector<Pose>& base_from_flange,
                         const std::vector<Pose>& camera_from_plate, double outlier_factor) {
  ChainSummary s;
  for (std::size_t k = 0; k < base_from_flange.size(); ++k) {
    const Pose loop =
        Bare(z).inverse() * Bare(base_from_flange[k]) * Bare(x) * Bare(camera_from_plate[k]);
    ChainError e;
    e.pose = pose_index[k];
    const Eigen::Vector3d t = loop.translation() * kMmPerM;
    e.translation_mm = t.norm();
    e.x_mm = t.x();
    e.y_mm = t.y();
    e.z_mm = t.z();
    e.rotation_deg = DegFromRad(RotationAngle(loop.rotation()));
    const Vector6d xyz_abg = loop.ToXyzMmEulerDeg();
    e.alpha_deg = xyz_abg[3];
    e.beta_deg = xyz_abg[4];
    e.gamma_deg = xyz_abg[5];
    s.errors.push_back(e);
    s.mean_t_mm += e.translation_mm;
    s.mean_r_deg += e.rotation_deg;
    s.max_t_mm = std::max(s.max_t_mm, e.translation_mm);
    s.max_r_deg = std::max(s.max_r_deg, e.rotation_deg);
  }
  if (!s.errors.empty()) {
    s.mean_t_mm /= s.errors.size();
    s.mean_r_deg /= s.errors.size();
  }
  if (s.errors.size() >= 4) {
    std::vector<double> t;
    std::vector<double> r;
    for (const ChainError& e : s.errors) {
      t.push_back(e.translation_mm);
      r.push_back(e.rotation_deg);
    }
    std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    const double median_t = t[t.size() / 2];
    const double median_r = r[r.size() / 2];
    for (ChainError& e : s.errors) {
      e.outlier = (e.translation_mm > outlier_factor * median_t && e.translation_mm > 1.0) ||
                  (e.rotation_deg > outlier_factor * median_r && e.rotation_deg > 0.2);
    }
  }
  return s;
}

// Eq. 85 in pose space: the flange-frame robot error E = base_from_flange^-1 * Z *
// camera_from_plate^-1 * X^-1 that would close the loop, rotation (angle-axis) over
// sigma_rad and translation over sigma_m. Blocks: X, Z as [rotation vector, translation].
struct LoopCost {
  LoopCost(const Pose& flange_from_base, const Pose& plate_from_camera, double joint6_rad,
           double sigma_rad, double sigma_m)
      : fb_r(flange_from_base.rotation()),
        fb_t(flange_from_base.translation()),
        pc_r(plate_from_camera.rotation()),
        pc_t(plate_from_camera.translation()),
        rz6(Eigen::AngleAxisd(joint6_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix()),
        inv_sigma_rad(1.0 / sigma_rad),
        inv_sigma_m(1.0 / sigma_m) {}

  // tilt: wrist-3 axis tilt (link-5 x, y; radians), held at zero unless estimated.
  template <typename T>
  bool operator()(const T* x, const T* z, const T* tilt, T* residual) const {
    using M3 = Eigen::Matrix<T, 3, 3>;
    using V3 = Eigen::Matrix<T, 3, 1>;
    M3 xr, zr, tr;
    ceres::AngleAxisToRotationMatrix(x, xr.data());
    ceres::AngleAxisToRotationMatrix(z, zr.data());
    const T tilt3[3] = {tilt[0], tilt[1], T(0)};
    ceres::AngleAxisToRotationMatrix(tilt3, tr.data());
    const V3 xt(x[3], x[4], x[5]);
    const V3 zt(z[3], z[4], z[5]);
    // A = flange_from_base * Z * plate_from_camera
    const M3 ar = fb_r.cast<T>() * zr * pc_r.cast<T>();
    const V3 at = fb_r.cast<T>() * (zr * pc_t.cast<T>() + zt) + fb_t.cast<T>();
    // E = A * X^-1: the flange-frame error the loop asks of the robot.
    const M3 er = ar * xr.transpose();
    const V3 et = at - er * xt;
    // Minus the modelled part, a rotation about the flange origin: Rz(-q6) R(tilt) Rz(q6).
    const M3 pr = rz6.transpose().cast<T>() * tr * rz6.cast<T>();
    const M3 rr = pr.transpose() * er;
    const V3 rt = pr.transpose() * et;
    T aa[3];
    ceres::RotationMatrixToAngleAxis(rr.data(), aa);
    for (int k = 0; k < 3; ++k) {
      residual[k] = aa[k] * T(inv_sigma_rad);
      residual[3 + k] = rt[k] * T(inv_sigma_m);
    }
    return true;
  }

  Eigen::Matrix3d fb_r;
  Eigen::Vector3d fb_t;
  Eigen::Matrix3d pc_r;
  Eigen::Vector3d pc_t;
  Eigen::Matrix3d rz6;
  double inv_sigma_rad;
  double inv_sigma_m;
};

// Reprojection RMS (px) of the plate marks in both cameras for X and Z.
double ReprojectionRmsPx(const StereoRig& rig, const std::vector<Eigen::Vector3d>& plate_points,
                         const std::vector<HandEyePose>& poses, const std::vector<int>& index,
                         const std::vector<Pose>& base_from_flange, const Pose& x, const Pose& z) {
  double sum2 = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < index.size(); ++k) {
    const Pose camera_from_plate = (base_from_flange[k] * x).inverse() * z;
    for (const bool right : {false, true}) {
      const PlateObservation& obs = right ? poses[index[k]].right : poses[index[k]].left;
      const Pose c = right ? Bare(rig.right_from_left()) * camera_from_plate : camera_from_plate;
      const CameraModel& camera = right ? rig.right() : rig.left();
      for (std::size_t i = 0; i < obs.point_ids.size(); ++i) {
        const auto pixel = camera.Project(c * plate_points.at(obs.point_ids[i]));
        if (!pixel) continue;
        sum2 += (*pixel - obs.pixels[i]).squaredNorm();
        ++count;
      }
    }
  }
  return count > 0 ? std::sqrt(sum2 / count) : 0.0;
}

// Runs one refinement problem quietly to the given tolerance; the summary says whether it is
// usable.
ceres::Solver::Summary SolveRefinement(ceres::Problem& problem, int max_iterations,
                                       double tolerance) {
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = max_iterations;
  solver.function_tolerance = tolerance;
  solver.parameter_tolerance = tolerance;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  return summary;
}

// Standard deviations of the X and Z blocks, the covariance scaled by the observed residual
// variance 2 * final_cost / dof; left empty when dof <= 0 or the covariance is rank deficient.
void XzStandardDeviations(ceres::Problem& problem, const PoseBlock& xb, const PoseBlock& zb,
                          double final_cost, int dof, HandEyeResult& result) {
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.null_space_rank = -1;
  ceres::Covariance covariance(covariance_options);
  const std::vector<std::pair<const double*, const double*>> blocks = {{xb.data(), xb.data()},
                                                                       {zb.data(), zb.data()}};
  if (dof <= 0 || !covariance.Compute(blocks, &problem)) return;
  const double scale = 2.0 * final_cost / dof;
  Eigen::Matrix<double, 6, 6, Eigen::RowMajor> c;
  covariance.GetCovarianceBlock(xb.data(), xb.data(), c.data());
  for (int i = 0; i < 6; ++i)
    result.flange_from_camera_std.push_back(std::sqrt(std::max(0.0, scale * c(i, i))));
  covariance.GetCovarianceBlock(zb.data(), zb.data(), c.data());
  for (int i = 0; i < 6; ++i)
    result.base_from_plate_std.push_back(std::sqrt(std::max(0.0, scale * c(i, i))));
}

// The poses whose plate pose could be measured, in input order: the rows every later step uses.
struct UsablePoses {
  std::vector<int> index;               // into the input poses
  std::vector<Pose> base_from_flange;   // bare isometries
  std::vector<Pose> camera_from_plate;  // from the stereo observation
};

// The inputs every step reads, and the usable poses found by the first step.
struct HandEyeProblem {
  const StereoRig& rig;
  const std::vector<Eigen::Vector3d>& plate_points;
  const std::vector<HandEyePose>& poses;
  const HandEyeOptions& options;
  UsablePoses usable;
};

// Step 1: camera_from_plate per robot pose; the poses without one are listed as unusable.
UsablePoses MeasurePlatePoses(const StereoRig& rig,
                              const std::vector<Eigen::Vector3d>& plate_points,
                              const std::vector<HandEyePose>& poses,
                              std::vector<int>& unusable_poses) {
  UsablePoses usable;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto plate = PlatePoseFromStereo(rig, plate_points, poses[i].left, poses[i].right);
    if (!plate) {
      unusable_poses.push_back(static_cast<int>(i));
      continue;
    }
    usable.index.push_back(static_cast<int>(i));
    usable.base_from_flange.push_back(Bare(poses[i].base_from_flange));
    usable.camera_from_plate.push_back(*plate);
  }
  return usable;
}

// Fewer usable poses than min_poses: sets the status and a message that says what to do.
bool TooFewPoses(const HandEyeProblem& p, HandEyeResult& result) {
  const std::size_t n = p.usable.index.size();
  if (static_cast<int>(n) >= p.options.min_poses) return false;
  result.status = HandEyeStatus::kTooFewPoses;
  result.message = std::to_string(n) + " of " + std::to_string(p.poses.size()) +
                   " robot poses show the plate well enough (need " +
                   std::to_string(p.options.min_poses) + ", better " +
                   std::to_string(p.options.recommended_poses) +
                   "). Move the robot so that the whole plate is visible in both cameras.";
  return true;
}

// The flange turned about (nearly) one axis only, so Eq. 81 does not determine X: sets the
// status and a message that says what to do.
bool DegenerateMotion(double spread_deg, const HandEyeOptions& options, HandEyeResult& result) {
  if (!(spread_deg < options.min_axis_spread_deg)) return false;
  result.status = HandEyeStatus::kDegenerateMotion;
  std::ostringstream m;
  m.precision(3);
  m << "the flange rotated about (nearly) one axis only (axes spread " << spread_deg
    << " deg, need " << options.min_axis_spread_deg
    << " deg): the hand-eye transform is not determined. Add poses that tilt the camera about "
       "a second, different axis.";
  result.message = m.str();
  return true;
}

// The motions in the argument layout of OpenCV's hand-eye solvers (g = gripper = flange,
// b = base, t = target = plate, c = camera).
struct CvMotions {
  std::vector<cv::Mat> r_g2b, t_g2b, r_t2c, t_t2c, r_b2g, t_b2g;
};

CvMotions ToCvMotions(const UsablePoses& usable) {
  CvMotions m;
  for (std::size_t k = 0; k < usable.index.size(); ++k) {
    cv::Mat r, t;
    cv::eigen2cv(Eigen::Matrix3d(usable.base_from_flange[k].rotation()), r);
    cv::eigen2cv(Eigen::Vector3d(usable.base_from_flange[k].translation()), t);
    m.r_g2b.push_back(r.clone());
    m.t_g2b.push_back(t.clone());
    const Pose flange_from_base = usable.base_from_flange[k].inverse();
    cv::eigen2cv(Eigen::Matrix3d(flange_from_base.rotation()), r);
    cv::eigen2cv(Eigen::Vector3d(flange_from_base.translation()), t);
    m.r_b2g.push_back(r.clone());
    m.t_b2g.push_back(t.clone());
    cv::eigen2cv(Eigen::Matrix3d(usable.camera_from_plate[k].rotation()), r);
    cv::eigen2cv(Eigen::Vector3d(usable.camera_from_plate[k].translation()), t);
    m.r_t2c.push_back(r.clone());
    m.t_t2c.push_back(t.clone());
  }
  return m;
}

struct ClosedForm {
  Pose x, z;
  double score;
};

// Step 2's judge: validates and scores each closed-form candidate by its chain error, records
// it in result.candidates and keeps the best (OpenCV can return NaN or nonsense: issues 17986,
// 20974).
class CandidateRanking {
 public:
  CandidateRanking(const UsablePoses& usable, double outlier_factor, HandEyeResult& result)
      : usable_(usable), outlier_factor_(outlier_factor), result_(result) {}

  void Consider(const std::string& method, std::optional<Pose> x, std::optional<Pose> z) {
    HandEyeCandidate c;
    c.method = method;
    if (!x) {
      c.rejection = "returned no valid rotation (NaN or not orthonormal)";
    } else {
      if (!z) {
        // Eq. 84: Z = base_from_flange_i * X * camera_from_plate_i, averaged on SE(3).
        std::vector<Pose> samples;
        for (std::size_t k = 0; k < usable_.index.size(); ++k) {
          samples.push_back(usable_.base_from_flange[k] * *x * usable_.camera_from_plate[k]);
        }
        z = MeanPose(samples).mean;
      }
      const ChainSummary s = ChainErrors(*x, *z, usable_.index, usable_.base_from_flange,
                                         usable_.camera_from_plate, outlier_factor_);
      c.mean_chain_translation_mm = s.mean_t_mm;
      c.mean_chain_rotation_deg = s.mean_r_deg;
      if (!std::isfinite(s.mean_t_mm) || !std::isfinite(s.mean_r_deg)) {
        c.rejection = "chain error is not finite";
      } else if (s.mean_t_mm > 100.0 || s.mean_r_deg > 20.0) {
        c.rejection = "implausible: the closed loop misses by " + std::to_string(s.mean_t_mm) +
                      " mm on average";
      } else {
        c.valid = true;
        // 1 mm of loop error weighs like 0.1 degree.
        const double score = s.mean_t_mm + 10.0 * s.mean_r_deg;
        if (!best_ || score < best_->score) {
          best_ = ClosedForm{*x, *z, score};
          result_.initial_method = method;
        }
      }
    }
    result_.candidates.push_back(c);
  }

  // A method that threw: recorded with OpenCV's words.
  void Failed(const std::string& method, const cv::Exception& e) {
    Consider(method, std::nullopt, std::nullopt);
    result_.candidates.back().rejection = std::string("OpenCV error: ") + e.what();
  }

  const std::optional<ClosedForm>& best() const { return best_; }

 private:
  const UsablePoses& usable_;
  double outlier_factor_;
  HandEyeResult& result_;
  std::optional<ClosedForm> best_;
};

// Step 2a: the AX = XB solvers give X; Z follows from Eq. 84.
void TryHandEyeMethods(const CvMotions& m, CandidateRanking& ranking) {
  const std::pair<cv::HandEyeCalibrationMethod, const char*> hand_eye_methods[] = {
      {cv::CALIB_HAND_EYE_TSAI, "Tsai"},
      {cv::CALIB_HAND_EYE_PARK, "Park"},
      {cv::CALIB_HAND_EYE_HORAUD, "Horaud"},
      {cv::CALIB_HAND_EYE_ANDREFF, "Andreff"},
      {cv::CALIB_HAND_EYE_DANIILIDIS, "Daniilidis"}};
  for (const auto& [method, name] : hand_eye_methods) {
    cv::Mat r, t;
    try {
      cv::calibrateHandEye(m.r_g2b, m.t_g2b, m.r_t2c, m.t_t2c, r, t, method);
      ranking.Consider(name, PoseFromCv(r, t), std::nullopt);
    } catch (const cv::Exception& e) {
      ranking.Failed(name, e);
    }
  }
}

// Step 2b: the AX = ZB solvers give X and Z together.
void TryRobotWorldMethods(const CvMotions& m, CandidateRanking& ranking) {
  const std::pair<cv::RobotWorldHandEyeCalibrationMethod, const char*> robot_world_methods[] = {
      {cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH, "Shah"}, {cv::CALIB_ROBOT_WORLD_HAND_EYE_LI, "Li"}};
  for (const auto& [method, name] : robot_world_methods) {
    cv::Mat r_b2w, t_b2w, r_g2c, t_g2c;
    try {
      // world = plate: world2cam = camera_from_plate; base2gripper = flange_from_base;
      // outputs base2world = plate_from_base and gripper2cam = camera_from_flange.
      cv::calibrateRobotWorldHandEye(m.r_t2c, m.t_t2c, m.r_b2g, m.t_b2g, r_b2w, t_b2w, r_g2c, t_g2c,
                                     method);
      const auto plate_from_base = PoseFromCv(r_b2w, t_b2w);
      const auto camera_from_flange = PoseFromCv(r_g2c, t_g2c);
      ranking.Consider(
          name,
          camera_from_flange ? std::optional<Pose>(camera_from_flange->inverse()) : std::nullopt,
          plate_from_base ? std::optional<Pose>(plate_from_base->inverse()) : std::nullopt);
    } catch (const cv::Exception& e) {
      ranking.Failed(name, e);
    }
  }
}

// Step 2: every closed-form candidate recorded in result.candidates; the best one, if any is
// plausible.
std::optional<ClosedForm> BestClosedForm(const HandEyeProblem& p, HandEyeResult& result) {
  const CvMotions motions = ToCvMotions(p.usable);
  CandidateRanking ranking(p.usable, p.options.outlier_factor, result);
  TryHandEyeMethods(motions, ranking);
  TryRobotWorldMethods(motions, ranking);
  return ranking.best();
}

// A refinement whose solver gave no usable solution ends the calibration.
bool FailedRefinement(const ceres::Solver::Summary& summary, HandEyeResult& result) {
  if (summary.IsSolutionUsable()) return false;
  result.status = HandEyeStatus::kNoConvergence;
  result.message = "the hand-eye refinement failed: " + summary.message;
  return true;
}

// Step 3a: X and Z (and optionally the intrinsics) by the reprojection error of every plate mark
// in both cameras. Returns false when the solver fails (result says why).
bool RefineInImageSpace(const HandEyeProblem& p, const CancellationToken& cancel, Pose& x, Pose& z,
                        HandEyeResult& result) {
  const HandEyeOptions& options = p.options;
  std::vector<double> left_intr = p.rig.left().Parameters();
  std::vector<double> right_intr = p.rig.right().Parameters();
  PoseBlock xb = ToBlock(x);
  PoseBlock zb = ToBlock(z);
  ceres::Problem problem;
  problem.AddParameterBlock(left_intr.data(), CameraModel::kParameterCount);
  problem.AddParameterBlock(right_intr.data(), CameraModel::kParameterCount);
  if (!options.refine_intrinsics) {
    problem.SetParameterBlockConstant(left_intr.data());
    problem.SetParameterBlockConstant(right_intr.data());
  } else {
    problem.SetManifold(left_intr.data(), new ceres::SubsetManifold(10, {4}));
    problem.SetManifold(right_intr.data(), new ceres::SubsetManifold(10, {4}));
  }
  const Eigen::Matrix3d rl_r = p.rig.right_from_left().rotation();
  const Eigen::Vector3d rl_t = p.rig.right_from_left().translation();
  int residuals = 0;
  for (std::size_t k = 0; k < p.usable.index.size(); ++k) {
    const Pose flange_from_base = p.usable.base_from_flange[k].inverse();
    const Eigen::Matrix3d fb_r = flange_from_base.rotation();
    const Eigen::Vector3d fb_t = flange_from_base.translation();
    for (const bool right : {false, true}) {
      const HandEyePose& pose = p.poses[p.usable.index[k]];
      const PlateObservation& obs = right ? pose.right : pose.left;
      for (std::size_t i = 0; i < obs.point_ids.size(); ++i) {
        auto* cost =
            new ceres::AutoDiffCostFunction<HandEyePointCost, 2, 10, 6, 6>(new HandEyePointCost(
                p.plate_points.at(obs.point_ids[i]), obs.pixels[i], fb_r, fb_t, right, rl_r, rl_t));
        problem.AddResidualBlock(
            cost,
            options.huber_loss_px > 0.0 ? new ceres::HuberLoss(options.huber_loss_px) : nullptr,
            right ? right_intr.data() : left_intr.data(), xb.data(), zb.data());
        residuals += 2;
      }
    }
  }
  const ceres::Solver::Summary summary = SolveRefinement(problem, options.max_iterations, 1e-12);
  cancel.ThrowIfCancelled();
  if (FailedRefinement(summary, result)) return false;
  x = FromBlock(xb);
  z = FromBlock(zb);
  result.rms_px = residuals > 0 ? std::sqrt(2.0 * summary.final_cost / (residuals / 2)) : 0.0;
  XzStandardDeviations(problem, xb, zb, summary.final_cost, residuals - 12, result);
  return true;
}

// Step 3b: X and Z by the closed loop in pose space, weighted by the robot's error (Eq. 85),
// started from the closed form (the image-space optimum is pulled by the robot's errors).
// Returns false when the solver fails (result says why).
bool RefineInRobotPoseSpace(const HandEyeProblem& p, const ClosedForm& closed_form,
                            const CancellationToken& cancel, Pose& x, Pose& z,
                            HandEyeResult& result) {
  const HandEyeOptions& options = p.options;
  const UsablePoses& usable = p.usable;
  result.refinement_used = HandEyeRefinement::kRobotPose;
  result.flange_from_camera_std.clear();
  result.base_from_plate_std.clear();
  PoseBlock xb = ToBlock(closed_form.x);
  PoseBlock zb = ToBlock(closed_form.z);
  ceres::Problem problem;
  std::array<double, 2> tilt{0.0, 0.0};
  bool with_tilt = options.estimate_wrist_axis_tilt;
  for (const int i : usable.index) with_tilt = with_tilt && p.poses[i].joint6_rad.has_value();
  for (std::size_t k = 0; k < usable.index.size(); ++k) {
    auto* cost = new ceres::AutoDiffCostFunction<LoopCost, 6, 6, 6, 2>(
        new LoopCost(usable.base_from_flange[k].inverse(), usable.camera_from_plate[k].inverse(),
                     p.poses[usable.index[k]].joint6_rad.value_or(0.0),
                     RadFromDeg(options.robot_sigma_deg), MFromMm(options.robot_sigma_mm)));
    // A pose whose loop misses by more than 3 sigma of the robot counts less.
    problem.AddResidualBlock(cost, new ceres::HuberLoss(3.0), xb.data(), zb.data(), tilt.data());
  }
  if (!with_tilt) problem.SetParameterBlockConstant(tilt.data());
  const ceres::Solver::Summary summary = SolveRefinement(problem, options.max_iterations, 1e-14);
  cancel.ThrowIfCancelled();
  if (FailedRefinement(summary, result)) return false;
  x = FromBlock(xb);
  z = FromBlock(zb);
  if (with_tilt) {
    result.wrist_axis_tilt_deg = Eigen::Vector2d(DegFromRad(tilt[0]), DegFromRad(tilt[1]));
  } else if (options.estimate_wrist_axis_tilt) {
    result.verdict.push_back(
        "The wrist-axis tilt was not estimated: not every pose has its "
        "joint-6 angle.");
  }
  const int dof = 6 * static_cast<int>(usable.index.size()) - 12 - (with_tilt ? 2 : 0);
  // Scaled by the observed loop residual: the robot's real error, not the assumed sigma.
  XzStandardDeviations(problem, xb, zb, summary.final_cost, dof, result);
  result.rms_px = ReprojectionRmsPx(p.rig, p.plate_points, p.poses, usable.index,
                                    usable.base_from_flange, x, z);
  return true;
}

// Step 3: the refinement the options ask for (kAuto: image space, then pose space when the
// image residual says the robot's error dominates). Returns false when a solver fails.
bool Refine(const HandEyeProblem& p, const ClosedForm& closed_form, const CancellationToken& cancel,
            Pose& x, Pose& z, HandEyeResult& result) {
  const HandEyeOptions& options = p.options;
  if (options.refine && options.refinement != HandEyeRefinement::kRobotPose) {
    if (!RefineInImageSpace(p, cancel, x, z, result)) return false;
  }
  const bool robot_dominates =
      options.refinement == HandEyeRefinement::kAuto && result.rms_px > options.max_image_rms_px;
  if (options.refine && (options.refinement == HandEyeRefinement::kRobotPose || robot_dominates)) {
    if (!RefineInRobotPoseSpace(p, closed_form, cancel, x, z, result)) return false;
  }
  return true;
}

// Step 4: the chain error of Eq. 87 per pose, as Table 35 reports it.
ChainSummary ReportChainErrors(const HandEyeProblem& p, const Pose& x, const Pose& z,
                               HandEyeResult& result) {
  const ChainSummary chain = ChainErrors(x, z, p.usable.index, p.usable.base_from_flange,
                                         p.usable.camera_from_plate, p.options.outlier_factor);
  result.chain_errors = chain.errors;
  result.mean_chain_translation_mm = chain.mean_t_mm;
  result.max_chain_translation_mm = chain.max_t_mm;
  result.mean_chain_rotation_deg = chain.mean_r_deg;
  result.max_chain_rotation_deg = chain.max_r_deg;
  return chain;
}

// Verdict: enough poses for a reliable result?
void JudgePoseCount(const HandEyeProblem& p, HandEyeResult& result) {
  const std::size_t n = p.usable.index.size();
  if (static_cast<int>(n) < p.options.recommended_poses) {
    result.good_enough = false;
    result.verdict.push_back(std::to_string(n) + " usable poses; " +
                             std::to_string(p.options.recommended_poses) +
                             " or more give a reliable result. Add poses.");
  } else {
    result.verdict.push_back(std::to_string(n) + " usable poses: enough.");
  }
}

// Verdict: do the motions turn about different enough axes?
void JudgeAxisSpread(double spread_deg, HandEyeResult& result) {
  std::ostringstream line;
  line.precision(3);
  line << "Rotation axes of the motions spread " << spread_deg << " degrees";
  if (spread_deg < 30.0) {
    result.good_enough = false;
    line << ": add poses that tilt the camera about a different axis (30 degrees or more apart).";
  } else {
    line << ": good.";
  }
  result.verdict.push_back(line.str());
}

// Verdict: poses whose loop does not fit the others.
void JudgeOutliers(const ChainSummary& chain, HandEyeResult& result) {
  const auto outliers = std::count_if(chain.errors.begin(), chain.errors.end(),
                                      [](const ChainError& e) { return e.outlier; });
  if (outliers == 0) return;
  result.good_enough = false;
  std::string list;
  for (const ChainError& e : chain.errors) {
    if (e.outlier) list += (list.empty() ? "" : ", ") + std::to_string(e.pose);
  }
  result.verdict.push_back(std::to_string(outliers) + " poses (" + list +
                           ") do not fit the others: their robot pose may not belong to the "
                           "image, or the robot moved while grabbing. Repeat or remove them.");
}

// Verdict after the pose-space refinement: the robot's share, the flange-frame error E_i each
// pose would need (Eq. 85 residual), against the robot's expected accuracy.
void JudgeRobotShare(const HandEyeProblem& p, const Pose& x, const Pose& z, HandEyeResult& result) {
  const HandEyeOptions& options = p.options;
  const UsablePoses& usable = p.usable;
  double sum_r2 = 0.0, sum_t2 = 0.0;
  for (std::size_t k = 0; k < usable.index.size(); ++k) {
    Pose e = usable.base_from_flange[k].inverse() * z * usable.camera_from_plate[k].inverse() *
             x.inverse();
    if (result.wrist_axis_tilt_deg) {
      const Eigen::Matrix3d rz6 =
          Eigen::AngleAxisd(p.poses[usable.index[k]].joint6_rad.value_or(0.0),
                            Eigen::Vector3d::UnitZ())
              .toRotationMatrix();
      const Eigen::Vector3d t(RadFromDeg(result.wrist_axis_tilt_deg->x()),
                              RadFromDeg(result.wrist_axis_tilt_deg->y()), 0.0);
      e = Pose(rz6.transpose() * RotationFromRotationVector(t) * rz6, Eigen::Vector3d::Zero())
              .inverse() *
          e;
    }
    sum_r2 += std::pow(DegFromRad(RotationAngle(e.rotation())), 2);
    sum_t2 += std::pow(MmFromM(e.translation().norm()), 2);
  }
  const double rms_deg = std::sqrt(sum_r2 / usable.index.size());
  const double rms_mm = std::sqrt(sum_t2 / usable.index.size());
  std::ostringstream r;
  r.precision(3);
  r << "The robot poses miss the closed loop by " << rms_mm << " mm / " << rms_deg
    << " deg RMS at the flange";
  // sqrt(3) sigma per axis is the expected norm; 3 times that is implausible for the robot.
  if (rms_mm > 3.0 * std::sqrt(3.0) * options.robot_sigma_mm ||
      rms_deg > 3.0 * std::sqrt(3.0) * options.robot_sigma_deg) {
    result.good_enough = false;
    r << ": far more than the robot's expected accuracy (" << options.robot_sigma_mm << " mm / "
      << options.robot_sigma_deg
      << " deg per axis). Check that each robot pose belongs to its image and that the stereo "
         "calibration is valid.";
  } else {
    r << ": consistent with the robot's absolute accuracy; that error, not the cameras, limits "
         "the hand-eye result.";
  }
  result.verdict.push_back(r.str());
}

// Verdict after the image-space refinement: residuals the stereo noise cannot explain.
void JudgeImageResiduals(const HandEyeOptions& options, HandEyeResult& result) {
  if (!(result.rms_px > options.max_image_rms_px)) return;
  result.good_enough = false;
  std::ostringstream r;
  r.precision(3);
  r << "Image residuals " << result.rms_px
    << " px are larger than the stereo noise (~0.1 px): check the stereo calibration and that "
       "the robot had settled before each grab.";
  result.verdict.push_back(r.str());
}

// Step 4, the verdict: plain words on whether the pose set was good enough.
void Judge(const HandEyeProblem& p, double spread_deg, const ChainSummary& chain, const Pose& x,
           const Pose& z, HandEyeResult& result) {
  result.good_enough = true;
  JudgePoseCount(p, result);
  JudgeAxisSpread(spread_deg, result);
  JudgeOutliers(chain, result);
  if (p.options.refine && result.refinement_used == HandEyeRefinement::kRobotPose) {
    JudgeRobotShare(p, x, z, result);
  }
  if (p.options.refine && result.refinement_used == HandEyeRefinement::kImageSpace) {
    JudgeImageResiduals(p.options, result);
  }
  if (!result.unusable_poses.empty()) {
    result.verdict.push_back(std::to_string(result.unusable_poses.size()) +
                             " poses were skipped because the plate was not seen well enough.");
  }
}

// The one-line summary of a calibration that succeeded.
std::string SuccessMessage(std::size_t pose_count, const std::string& initial_method,
                           const ChainSummary& chain) {
  std::ostringstream m;
  m.precision(3);
  m << "hand-eye calibrated from " << pose_count << " poses (start: " << initial_method
    << "): chain error mean " << chain.mean_t_mm << " mm / " << chain.mean_r_deg << " deg, max "
    << chain.max_t_mm << " mm / " << chain.max_r_deg << " deg";
  return m.str();
}

}  // namespace

double MotionAxisSpreadDeg(const std::vector<Pose>& base_from_flange) {
  std::vector<Eigen::Vector3d> axes;
  for (std::size_t i = 0; i + 1 < base_from_flange.size(); ++i) {
    for (std::size_t j = i + 1; j < base_from_flange.size(); ++j) {
      const Eigen::Vector3d rv = RotationVectorFromRotation(
          base_from_flange[i].rotation().transpose() * base_from_flange[j].rotation());
      if (rv.norm() > RadFromDeg(2.0)) axes.push_back(rv.normalized());
    }
  }
  double spread = 0.0;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    for (std::size_t b = a + 1; b < axes.size(); ++b) {
      // Axes are lines: a and -a are the same axis.
      spread =
          std::max(spread, DegFromRad(std::acos(std::min(1.0, std::abs(axes[a].dot(axes[b]))))));
    }
  }
  return spread;
}

std::vector<std::string> HandEyeOptions::Validate() const {
  std::vector<std::string> problems;
  if (min_poses < 3) {
    problems.push_back("min_poses = " + std::to_string(min_poses) +
                       ": must be >= 3 (two relative motions with non-parallel axes)");
  }
  if (recommended_poses < min_poses) {
    problems.push_back("recommended_poses = " + std::to_string(recommended_poses) +
                       ": must be >= min_poses");
  }
  if (!(min_axis_spread_deg >= 0.0 && min_axis_spread_deg <= 90.0)) {
    problems.push_back("min_axis_spread_deg = " + std::to_string(min_axis_spread_deg) +
                       ": must be within [0, 90]");
  }
  if (!(outlier_factor > 1.0)) {
    problems.push_back("outlier_factor = " + std::to_string(outlier_factor) + ": must be > 1");
  }
  if (max_iterations < 1) {
    problems.push_back("max_iterations = " + std::to_string(max_iterations) + ": must be >= 1");
  }
  if (!std::isfinite(huber_loss_px)) problems.push_back("huber_loss_px: must be finite");
  if (!(max_image_rms_px > 0.0 && std::isfinite(max_image_rms_px))) {
    problems.push_back("max_image_rms_px = " + std::to_string(max_image_rms_px) + ": must be > 0");
  }
  if (!(robot_sigma_mm > 0.0 && std::isfinite(robot_sigma_mm))) {
    problems.push_back("robot_sigma_mm = " + std::to_string(robot_sigma_mm) + ": must be > 0");
  }
  if (!(robot_sigma_deg > 0.0 && std::isfinite(robot_sigma_deg))) {
    problems.push_back("robot_sigma_deg = " + std::to_string(robot_sigma_deg) + ": must be > 0");
  }
  return problems;
}

std::string ToString(HandEyeRefinement refinement) {
  switch (refinement) {
    case HandEyeRefinement::kAuto:
      return "auto";
    case HandEyeRefinement::kImageSpace:
      return "image space";
    case HandEyeRefinement::kRobotPose:
      return "robot pose";
  }
  return "unknown";
}

std::string ToString(HandEyeStatus status) {
  switch (status) {
    case HandEyeStatus::kOk:
      return "ok";
    case HandEyeStatus::kTooFewPoses:
      return "too few poses";
    case HandEyeStatus::kDegenerateMotion:
      return "degenerate motion";
    case HandEyeStatus::kNoConvergence:
      return "no convergence";
    case HandEyeStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

std::optional<Pose> PlatePoseFromStereo(const StereoRig& rig,
                                        const std::vector<Eigen::Vector3d>& plate_points,
                                        const PlateObservation& left,
                                        const PlateObservation& right) {
  std::vector<Eigen::Vector3d> model;
  std::vector<Eigen::Vector3d> measured;
  for (std::size_t i = 0; i < left.point_ids.size(); ++i) {
    const auto it = std::find(right.point_ids.begin(), right.point_ids.end(), left.point_ids[i]);
    if (it == right.point_ids.end()) continue;
    const auto t = rig.Triangulate(left.pixels[i], right.pixels[it - right.point_ids.begin()]);
    if (!t) continue;
    model.push_back(plate_points.at(left.point_ids[i]));
    measured.push_back(t->p_in_left);
  }
  if (model.size() >= 4) {
    try {
      return FitRigid(model, measured).target_from_source;
    } catch (const std::invalid_argument&) {
      // collinear marks: fall through to PnP
    }
  }
  // PnP in the left camera on undistorted coordinates.
  return PlatePoseFromMono(rig.left(), plate_points, left);
}

std::optional<Pose> PlatePoseFromMono(const CameraModel& camera,
                                      const std::vector<Eigen::Vector3d>& plate_points,
                                      const PlateObservation& view) {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (std::size_t i = 0; i < view.point_ids.size() && i < view.pixels.size(); ++i) {
    const auto n = camera.UndistortPixel(view.pixels[i]);
    if (!n) continue;
    const Eigen::Vector3d& p = plate_points.at(view.point_ids[i]);
    obj.emplace_back(p.x(), p.y(), p.z());
    img.emplace_back(n->x(), n->y());
  }
  if (obj.size() < 4) return std::nullopt;
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false,
                    cv::SOLVEPNP_IPPE)) {
    return std::nullopt;
  }
  cv::solvePnPRefineLM(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec);
  cv::Mat rmat;
  cv::Rodrigues(rvec, rmat);
  return PoseFromCv(rmat, tvec);
}

HandEyeResult CalibrateHandEye(const StereoRig& rig,
                               const std::vector<Eigen::Vector3d>& plate_points,
                               const std::vector<HandEyePose>& poses, const HandEyeOptions& options,
                               const CancellationToken& cancel, ProgressSink& progress) {
  HandEyeResult result;
  if (const auto problems = options.Validate(); !problems.empty()) {
    result.message = "invalid hand-eye options: " + Join(problems, "; ");
    return result;
  }
  HandEyeProblem p{rig, plate_points, poses, options,
                   MeasurePlatePoses(rig, plate_points, poses, result.unusable_poses)};
  progress.Report(0.1, "plate poses");
  if (TooFewPoses(p, result)) return result;
  const double spread_deg = MotionAxisSpreadDeg(p.usable.base_from_flange);
  if (DegenerateMotion(spread_deg, options, result)) return result;

  const std::optional<ClosedForm> closed_form = BestClosedForm(p, result);
  cancel.ThrowIfCancelled();
  progress.Report(0.3, "closed form");
  if (!closed_form) {
    result.status = HandEyeStatus::kNoConvergence;
    result.message =
        "no closed-form hand-eye method gave a plausible result; check that the "
        "robot poses belong to the images (same order) and are in metres";
    return result;
  }

  Pose x = closed_form->x;
  Pose z = closed_form->z;
  if (!Refine(p, *closed_form, cancel, x, z, result)) return result;
  progress.Report(0.9, "refined");

  result.flange_from_camera = x.WithFrames(Frame::Flange(), Frame::Camera());
  result.base_from_plate = z.WithFrames(Frame::Base(), Frame::Plate());
  const ChainSummary chain = ReportChainErrors(p, x, z, result);
  Judge(p, spread_deg, chain, x, z, result);
  result.status = HandEyeStatus::kOk;
  result.message = SuccessMessage(p.usable.index.size(), result.initial_method, chain);
  progress.Report(1.0, "done");
  return result;
}

}  // namespace waymark::calibration
