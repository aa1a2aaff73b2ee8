// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/kinematic_identification.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/calibration/calibration_impl.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/geometry/rotation.h"

namespace waymark::calibration {
namespace {

using detail::FromBlock;
using detail::PoseBlock;
using detail::ToBlock;

// The DH block: a[0..5], d[0..5], alpha[0..5], theta_offset[0..5].
constexpr int kDhCount = 24;
using DhBlock = std::array<double, kDhCount>;
constexpr const char* kFieldNames[4] = {"a", "d", "alpha", "theta_offset"};
enum Field { kA = 0, kD = 1, kAlpha = 2, kTheta = 3 };
constexpr int Index(Field field, int joint) { return 6 * field + joint; }

DhBlock ToDhBlock(const robot::DhParameters& dh) {
  DhBlock b{};
  for (int j = 0; j < 6; ++j) {
    b[Index(kA, j)] = dh.a[j];
    b[Index(kD, j)] = dh.d[j];
    b[Index(kAlpha, j)] = dh.alpha[j];
    b[Index(kTheta, j)] = dh.theta_offset[j];
  }
  return b;
}

robot::DhParameters FromDhBlock(const DhBlock& b) {
  robot::DhParameters dh;
  for (int j = 0; j < 6; ++j) {
    dh.a[j] = b[Index(kA, j)];
    dh.d[j] = b[Index(kD, j)];
    dh.alpha[j] = b[Index(kAlpha, j)];
    dh.theta_offset[j] = b[Index(kTheta, j)];
  }
  return dh;
}

std::string ParameterName(int k) {
  return std::string(kFieldNames[k / 6]) + "[" + std::to_string(k % 6) + "]";
}

// Forward kinematics of Eq. 43–44 for DH block `dh` (layout above): base_from_flange as rotation
// `r` and translation `t`.
template <typename T>
void ForwardKinematics(const T* dh, const robot::JointVector& q, Eigen::Matrix<T, 3, 3>& r,
                       Eigen::Matrix<T, 3, 1>& t) {
  r.setIdentity();
  t.setZero();
  for (int i = 0; i < 6; ++i) {
    using std::cos;
    using std::sin;
    const T theta = T(q[i]) + dh[Index(kTheta, i)];
    const T d = dh[Index(kD, i)];
    const T a = dh[Index(kA, i)];
    const T alpha = dh[Index(kAlpha, i)];
    const T ct = cos(theta), st = sin(theta), ca = cos(alpha), sa = sin(alpha);
    Eigen::Matrix<T, 3, 3> ri;
    ri << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, T(0), sa, ca;
    const Eigen::Matrix<T, 3, 1> ti(a * ct, a * st, d);
    t = t + r * ti;
    r = r * ri;
  }
}

// Eq. 85 with the identified kinematics: the flange-frame loop error E = FK_dh(q)^-1 * Z *
// camera_from_plate^-1 * X^-1, rotation vector over sigma_rad, translation over sigma_m.
struct KinematicLoopCost {
  KinematicLoopCost(const robot::JointVector& joints, const Pose& camera_from_plate,
                    double sigma_rad, double sigma_m)
      : q(joints),
        pc_r(camera_from_plate.inverse().rotation()),
        pc_t(camera_from_plate.inverse().translation()),
        inv_sigma_rad(1.0 / sigma_rad),
        inv_sigma_m(1.0 / sigma_m) {}

  template <typename T>
  bool operator()(const T* dh, const T* x, const T* z, T* residual) const {
    using M3 = Eigen::Matrix<T, 3, 3>;
    using V3 = Eigen::Matrix<T, 3, 1>;
    M3 fr;
    V3 ft;
    ForwardKinematics(dh, q, fr, ft);
    M3 xr, zr;
    ceres::AngleAxisToRotationMatrix(x, xr.data());
    ceres::AngleAxisToRotationMatrix(z, zr.data());
    const V3 xt(x[3], x[4], x[5]);
    const V3 zt(z[3], z[4], z[5]);
    // The flange pose the camera implies: Z * plate_from_camera * X^-1.
    const M3 pr = pc_r.cast<T>();
    const V3 pt = pc_t.cast<T>();
    const M3 mr = zr * pr * xr.transpose();
    const V3 mt = zr * (pt - pr * (xr.transpose() * xt)) + zt;
    // E = FK^-1 * measured flange.
    const M3 er = fr.transpose() * mr;
    const V3 et = fr.transpose() * (mt - ft);
    T aa[3];
    ceres::RotationMatrixToAngleAxis(er.data(), aa);
    for (int k = 0; k < 3; ++k) {
      residual[k] = aa[k] * T(inv_sigma_rad);
      residual[3 + k] = et[k] * T(inv_sigma_m);
    }
    return true;
  }

  robot::JointVector q;
  Eigen::Matrix3d pc_r;
  Eigen::Vector3d pc_t;
  double inv_sigma_rad;
  double inv_sigma_m;
};

// The parameters of one solve and its problem.
struct Model {
  DhBlock dh{};
  PoseBlock x{};
  PoseBlock z{};
};

// The three blocks' values as one column layout: DH (24), X (6), Z (6).
constexpr int kAllCount = kDhCount + 12;

std::string XzName(int k) {
  static const char* kPart[6] = {"rx", "ry", "rz", "tx", "ty", "tz"};
  return std::string(k < 6 ? "X." : "Z.") + kPart[k % 6];
}

std::string AnyName(int column) {
  return column < kDhCount ? ParameterName(column) : XzName(column - kDhCount);
}

// Builds the problem over `poses[subset]`; DH parameters with held[k] stay constant (all of them
// when every entry is held). No robust loss when `robust` is false (Jacobians for the checks).
void BuildProblem(const std::vector<KinematicPose>& poses, const std::vector<int>& subset,
                  const KinematicIdentificationOptions& o, bool robust,
                  const std::array<bool, kDhCount>& held, Model& m, ceres::Problem& problem) {
  for (const int i : subset) {
    auto* cost = new ceres::AutoDiffCostFunction<KinematicLoopCost, 6, kDhCount, 6, 6>(
        new KinematicLoopCost(poses[i].joints, poses[i].camera_from_plate,
                              RadFromDeg(o.rotation_sigma_deg), MFromMm(o.position_sigma_mm)));
    ceres::LossFunction* loss =
        robust && o.huber_sigmas > 0.0 ? new ceres::HuberLoss(o.huber_sigmas) : nullptr;
    problem.AddResidualBlock(cost, loss, m.dh.data(), m.x.data(), m.z.data());
  }
  std::vector<int> constant;
  for (int k = 0; k < kDhCount; ++k) {
    if (held[k]) constant.push_back(k);
  }
  if (static_cast<int>(constant.size()) == kDhCount) {
    problem.SetParameterBlockConstant(m.dh.data());
  } else if (!constant.empty()) {
    problem.SetManifold(m.dh.data(), new ceres::SubsetManifold(kDhCount, constant));
  }
}

// Solves in place; false (with the solver's words) when it gives no usable solution.
bool Solve(const std::vector<KinematicPose>& poses, const std::vector<int>& subset,
           const KinematicIdentificationOptions& o, const std::array<bool, kDhCount>& held,
           Model& m, std::string& why) {
  ceres::Problem problem;
  BuildProblem(poses, subset, o, true, held, m, problem);
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = o.max_iterations;
  solver.function_tolerance = 1e-14;
  solver.parameter_tolerance = 1e-14;
  solver.gradient_tolerance = 1e-16;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    why = summary.message;
    return false;
  }
  return true;
}

// Dense Jacobian (6 per pose x 36 columns: DH, X, Z) of the unweighted-by-loss residuals at `m`,
// and the residuals.
void Jacobian(const std::vector<KinematicPose>& poses, const std::vector<int>& subset,
              const KinematicIdentificationOptions& o, Model m, Eigen::MatrixXd& jacobian,
              Eigen::VectorXd& residuals) {
  ceres::Problem problem;
  std::array<bool, kDhCount> none{};
  BuildProblem(poses, subset, o, false, none, m, problem);
  ceres::Problem::EvaluateOptions eval;
  eval.parameter_blocks = {m.dh.data(), m.x.data(), m.z.data()};
  ceres::CRSMatrix crs;
  std::vector<double> r;
  problem.Evaluate(eval, nullptr, &r, nullptr, &crs);
  jacobian = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) {
      jacobian(row, crs.cols[k]) = crs.values[k];
    }
  }
  residuals = Eigen::Map<Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
}

// Singular values of the column-scaled Jacobian restricted to `columns`; right singular vectors.
Eigen::JacobiSVD<Eigen::MatrixXd> ScaledSvd(const Eigen::MatrixXd& j,
                                            const std::vector<int>& columns) {
  Eigen::MatrixXd s(j.rows(), static_cast<Eigen::Index>(columns.size()));
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const double norm = j.col(columns[c]).norm();
    s.col(static_cast<Eigen::Index>(c)) =
        norm > 0.0 ? Eigen::VectorXd(j.col(columns[c]) / norm) : Eigen::VectorXd(j.col(columns[c]));
  }
  return Eigen::JacobiSVD<Eigen::MatrixXd>(s, Eigen::ComputeThinV);
}

double Condition(const Eigen::VectorXd& singular) {
  if (singular.size() == 0) return 0.0;
  const double smallest = singular(singular.size() - 1);
  return smallest > 0.0 ? singular(0) / smallest : std::numeric_limits<double>::infinity();
}

std::vector<int> FreeColumns(const std::array<bool, kDhCount>& held) {
  std::vector<int> columns;
  for (int k = 0; k < kDhCount; ++k) {
    if (!held[k]) columns.push_back(k);
  }
  for (int k = kDhCount; k < kAllCount; ++k) columns.push_back(k);
  return columns;
}

// The structural holds (header comment) and those the options ask for.
std::array<bool, kDhCount> StructuralHolds(const KinematicIdentificationOptions& o,
                                           std::vector<std::string>& why) {
  why.assign(kDhCount, "");
  std::array<bool, kDhCount> held{};
  const auto hold = [&](int k, const std::string& reason) {
    held[k] = true;
    why[k] = reason;
  };
  for (int j = 0; j < 6; ++j) {
    if (!o.identify_link_lengths) {
      hold(Index(kA, j), "link lengths not identified (options)");
      hold(Index(kD, j), "link lengths not identified (options)");
    }
    if (!o.identify_twists) hold(Index(kAlpha, j), "twists not identified (options)");
    if (!o.identify_zero_offsets) hold(Index(kTheta, j), "zero offsets not identified (options)");
  }
  const std::string base = "moves the whole arm about/along the base z axis: Z absorbs it";
  hold(Index(kTheta, 0), base);
  hold(Index(kD, 0), base);
  const std::string tool =
      "moves the flange relative to the joint-6 axis: X absorbs it (never seen by a camera on "
      "the flange)";
  hold(Index(kTheta, 5), tool);
  hold(Index(kD, 5), tool);
  hold(Index(kA, 5), tool);
  hold(Index(kAlpha, 5), tool);
  const std::string parallel =
      "joints 2-4 are parallel: only d[1] + d[2] + d[3] acts (d[3] is estimated)";
  hold(Index(kD, 1), parallel);
  hold(Index(kD, 2), parallel);
  return held;
}

// The numerical check: fixes the DH parameter dominating the weakest direction while the
// condition number of the free columns exceeds the limit. Returns the final SVD's rank and
// condition number.
void NumericalHolds(const Eigen::MatrixXd& j, const KinematicIdentificationOptions& o,
                    std::array<bool, kDhCount>& held, std::vector<std::string>& why,
                    KinematicIdentificationResult& result) {
  for (;;) {
    const std::vector<int> columns = FreeColumns(held);
    const auto svd = ScaledSvd(j, columns);
    const Eigen::VectorXd s = svd.singularValues();
    result.condition_number = Condition(s);
    result.estimated_count = static_cast<int>(columns.size());
    result.rank = 0;
    for (Eigen::Index k = 0; k < s.size(); ++k) result.rank += s(k) > 1e-9 * s(0) ? 1 : 0;
    if (result.condition_number <= o.max_condition_number) return;
    const Eigen::VectorXd v = svd.matrixV().col(s.size() - 1);
    int worst = -1;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (columns[c] >= kDhCount) continue;
      if (worst < 0 || std::abs(v(c)) > std::abs(v(worst))) worst = static_cast<int>(c);
    }
    if (worst < 0) return;  // only X and Z left: nothing to hold
    std::vector<std::string> partners;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (static_cast<int>(c) != worst && std::abs(v(c)) > 0.25) {
        partners.push_back(AnyName(columns[c]));
      }
    }
    const int k = columns[worst];
    held[k] = true;
    std::ostringstream reason;
    reason << "not excited by these poses (condition number " << Fixed(result.condition_number, 0)
           << " > " << Fixed(o.max_condition_number, 0) << ")";
    if (!partners.empty()) reason << "; trades off with " << Join(partners, ", ");
    why[k] = reason.str();
    result.numerically_fixed.push_back(ParameterName(k) + ": " + reason.str());
  }
}

LoopErrorStats Stats(const std::vector<KinematicPose>& poses, const std::vector<int>& subset,
                     const Model& m) {
  LoopErrorStats s;
  const robot::DhParameters dh = FromDhBlock(m.dh);
  const Pose x = FromBlock(m.x);
  const Pose z = FromBlock(m.z);
  double sum_t2 = 0.0, sum_r2 = 0.0;
  for (const int i : subset) {
    const auto [t, r] = LoopErrorMmDeg(dh, poses[i], x, z);
    s.mean_mm += t;
    s.mean_deg += r;
    sum_t2 += t * t;
    sum_r2 += r * r;
    s.max_mm = std::max(s.max_mm, t);
    s.max_deg = std::max(s.max_deg, r);
    ++s.poses;
  }
  if (s.poses > 0) {
    s.mean_mm /= s.poses;
    s.mean_deg /= s.poses;
    s.rms_mm = std::sqrt(sum_t2 / s.poses);
    s.rms_deg = std::sqrt(sum_r2 / s.poses);
  }
  return s;
}

// Covariance of the free parameters at the solution, scaled by the observed residual variance
// (2 cost / dof); fills the standard deviations of the result.
void Covariance(const std::vector<KinematicPose>& poses, const std::vector<int>& subset,
                const KinematicIdentificationOptions& o, const Model& m,
                const std::array<bool, kDhCount>& held, KinematicIdentificationResult& result) {
  Eigen::MatrixXd j;
  Eigen::VectorXd r;
  Jacobian(poses, subset, o, m, j, r);
  const std::vector<int> columns = FreeColumns(held);
  Eigen::MatrixXd jf(j.rows(), static_cast<Eigen::Index>(columns.size()));
  for (std::size_t c = 0; c < columns.size(); ++c) jf.col(c) = j.col(columns[c]);
  const int dof = static_cast<int>(j.rows()) - static_cast<int>(columns.size());
  const Eigen::MatrixXd information = jf.transpose() * jf;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(information);
  result.estimated_names.clear();
  for (const int c : columns) result.estimated_names.push_back(AnyName(c));
  if (dof <= 0 || !lu.isInvertible()) return;
  const double scale = r.squaredNorm() / dof;
  result.covariance = scale * lu.inverse();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const double sd = std::sqrt(std::max(0.0, result.covariance(c, c)));
    const int k = columns[c];
    if (k < kDhCount) {
      result.parameters[k].std_dev = sd;
    } else if (k < kDhCount + 6) {
      result.flange_from_camera_std.push_back(sd);
    } else {
      result.base_from_plate_std.push_back(sd);
    }
  }
}

std::string StatsText(const LoopErrorStats& s) {
  return Fixed(s.rms_mm, 3) + " mm / " + Fixed(s.rms_deg, 4) + " deg RMS (max " +
         Fixed(s.max_mm, 3) + " mm / " + Fixed(s.max_deg, 4) + " deg) over " +
         std::to_string(s.poses) + " poses";
}

bool Finite(const Pose& p) { return p.isometry().matrix().allFinite(); }

}  // namespace

std::vector<std::string> KinematicIdentificationOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(position_sigma_mm > 0.0 && std::isfinite(position_sigma_mm), "position_sigma_mm",
        position_sigma_mm, "must be > 0");
  check(rotation_sigma_deg > 0.0 && std::isfinite(rotation_sigma_deg), "rotation_sigma_deg",
        rotation_sigma_deg, "must be > 0");
  check(std::isfinite(huber_sigmas), "huber_sigmas", huber_sigmas, "must be finite");
  check(holdout_fraction >= 0.0 && holdout_fraction <= 0.5, "holdout_fraction", holdout_fraction,
        "must be within [0, 0.5]");
  check(min_fit_poses >= 6, "min_fit_poses", min_fit_poses,
        "must be >= 6 (36 parameters, 6 residuals per pose)");
  check(max_condition_number > 1.0 && std::isfinite(max_condition_number), "max_condition_number",
        max_condition_number, "must be > 1");
  check(max_iterations >= 1, "max_iterations", max_iterations, "must be >= 1");
  return problems;
}

std::string ToString(KinematicIdentificationStatus status) {
  switch (status) {
    case KinematicIdentificationStatus::kOk:
      return "ok";
    case KinematicIdentificationStatus::kInvalidInput:
      return "invalid input";
    case KinematicIdentificationStatus::kTooFewPoses:
      return "too few poses";
    case KinematicIdentificationStatus::kNoConvergence:
      return "no convergence";
  }
  return "unknown";
}

std::pair<double, double> LoopErrorMmDeg(const robot::DhParameters& dh, const KinematicPose& pose,
                                         const Pose& flange_from_camera,
                                         const Pose& base_from_plate) {
  const Pose fk = robot::Ur10Kinematics(dh).BaseFromFlange(pose.joints).WithFrames({}, {});
  const Pose e = fk.inverse() * base_from_plate.WithFrames({}, {}) *
                 pose.camera_from_plate.WithFrames({}, {}).inverse() *
                 flange_from_camera.WithFrames({}, {}).inverse();
  return {MmFromM(e.translation().norm()), DegFromRad(RotationAngle(e.rotation()))};
}

KinematicIdentificationResult IdentifyKinematics(const std::vector<KinematicPose>& poses,
                                                 const robot::DhParameters& nominal,
                                                 const Pose& initial_flange_from_camera,
                                                 const Pose& initial_base_from_plate,
                                                 const KinematicIdentificationOptions& options,
                                                 const CancellationToken& cancel) {
  KinematicIdentificationResult result;
  result.nominal_dh = nominal;
  result.dh = nominal;
  std::vector<std::string> problems = options.Validate();
  for (const std::string& p : nominal.Validate()) problems.push_back("nominal DH: " + p);
  if (!Finite(initial_flange_from_camera) || !Finite(initial_base_from_plate)) {
    problems.push_back("the initial X or Z is not finite");
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    bool finite = Finite(poses[i].camera_from_plate);
    for (const double q : poses[i].joints) finite = finite && std::isfinite(q);
    if (!finite)
      problems.push_back("pose " + std::to_string(i) + ": joints or plate pose not finite");
  }
  if (!problems.empty()) {
    result.message = "invalid kinematic identification input: " + Join(problems, "; ");
    return result;
  }
  // Split: every k-th pose held out.
  const int n = static_cast<int>(poses.size());
  const int k = options.holdout_fraction > 0.0
                    ? std::max(2, static_cast<int>(std::lround(1.0 / options.holdout_fraction)))
                    : 0;
  std::vector<int> all;
  for (int i = 0; i < n; ++i) {
    all.push_back(i);
    if (k > 0 && i % k == k - 1) {
      result.held_out_poses.push_back(i);
    } else {
      result.fit_poses.push_back(i);
    }
  }
  if (static_cast<int>(result.fit_poses.size()) < options.min_fit_poses) {
    result.status = KinematicIdentificationStatus::kTooFewPoses;
    result.message = std::to_string(result.fit_poses.size()) + " of " + std::to_string(n) +
                     " poses are left for the fit (need " + std::to_string(options.min_fit_poses) +
                     "; " + std::to_string(result.held_out_poses.size()) +
                     " are held out for the validation). Add poses.";
    return result;
  }
  std::vector<std::string> why;
  std::array<bool, kDhCount> held = StructuralHolds(options, why);
  const std::array<bool, kDhCount> all_held = [] {
    std::array<bool, kDhCount> h;
    h.fill(true);
    return h;
  }();
  std::string failure;
  const auto fail = [&](const std::string& what) {
    result.status = KinematicIdentificationStatus::kNoConvergence;
    result.message = "the kinematic identification failed (" + what + "): " + failure;
    return result;
  };
  // Before: X and Z with the nominal kinematics on the fit poses.
  Model before{ToDhBlock(nominal), ToBlock(initial_flange_from_camera.WithFrames({}, {})),
               ToBlock(initial_base_from_plate.WithFrames({}, {}))};
  if (!Solve(poses, result.fit_poses, options, all_held, before, failure)) {
    return fail("nominal kinematics");
  }
  cancel.ThrowIfCancelled();
  // Identifiability at the start of the full problem.
  {
    Eigen::MatrixXd j;
    Eigen::VectorXd r;
    Jacobian(poses, result.fit_poses, options, before, j, r);
    NumericalHolds(j, options, held, why, result);
  }
  Model after = before;
  if (!Solve(poses, result.fit_poses, options, held, after, failure)) {
    return fail("identification on the fit poses");
  }
  cancel.ThrowIfCancelled();
  result.fit_before = Stats(poses, result.fit_poses, before);
  result.fit_after = Stats(poses, result.fit_poses, after);
  result.held_out_before = Stats(poses, result.held_out_poses, before);
  result.held_out_after = Stats(poses, result.held_out_poses, after);
  // The final model.
  const std::vector<int>& final_poses =
      options.refit_on_all_poses && !result.held_out_poses.empty() ? all : result.fit_poses;
  if (&final_poses == &all) {
    if (!Solve(poses, all, options, all_held, before, failure)) return fail("nominal, all poses");
    if (!Solve(poses, all, options, held, after, failure)) return fail("all poses");
    cancel.ThrowIfCancelled();
  }
  result.final_fit = Stats(poses, final_poses, after);
  result.dh = FromDhBlock(after.dh);
  result.flange_from_camera = FromBlock(after.x).WithFrames(Frame::Flange(), Frame::Camera());
  result.base_from_plate = FromBlock(after.z).WithFrames(Frame::Base(), Frame::Plate());
  result.nominal_flange_from_camera =
      FromBlock(before.x).WithFrames(Frame::Flange(), Frame::Camera());
  result.nominal_base_from_plate = FromBlock(before.z).WithFrames(Frame::Base(), Frame::Plate());
  const DhBlock nominal_block = ToDhBlock(nominal);
  for (int p = 0; p < kDhCount; ++p) {
    IdentifiedDhParameter ip;
    ip.name = ParameterName(p);
    ip.nominal = nominal_block[p];
    ip.value = after.dh[p];
    ip.estimated = !held[p];
    ip.held_because = why[p];
    result.parameters.push_back(ip);
  }
  Covariance(poses, final_poses, options, after, held, result);
  // Verdict.
  int estimated_dh = 0;
  for (const bool h : held) estimated_dh += h ? 0 : 1;
  result.verdict.push_back(std::to_string(estimated_dh) +
                           " of 24 DH parameters estimated with X "
                           "and Z (rank " +
                           std::to_string(result.rank) + " of " +
                           std::to_string(result.estimated_count) + ", condition number " +
                           Fixed(result.condition_number, 0) + ").");
  if (result.flange_from_camera_std.size() == 6) {
    const auto& sd = result.flange_from_camera_std;
    result.verdict.push_back(
        "X standard deviation " + Fixed(MmFromM(sd[3]), 3) + " / " + Fixed(MmFromM(sd[4]), 3) +
        " / " + Fixed(MmFromM(sd[5]), 3) + " mm, " + Fixed(DegFromRad(sd[0]), 4) + " / " +
        Fixed(DegFromRad(sd[1]), 4) + " / " + Fixed(DegFromRad(sd[2]), 4) +
        " deg: a large one means the poses do not separate X from the robot's geometry (tilt "
        "the camera further, turn the wrist joints more).");
  }
  for (const std::string& f : result.numerically_fixed) {
    result.verdict.push_back("Held at nominal: " + f + ". Add poses that move this joint more.");
  }
  result.verdict.push_back("Loop error on the fit poses: nominal kinematics " +
                           StatsText(result.fit_before) + "; identified " +
                           StatsText(result.fit_after) + ".");
  if (!result.held_out_poses.empty()) {
    result.verdict.push_back("Held-out poses (not fitted): nominal kinematics " +
                             StatsText(result.held_out_before) + "; identified " +
                             StatsText(result.held_out_after) + ".");
    if (!(result.held_out_after.rms_mm < result.held_out_before.rms_mm)) {
      result.verdict.push_back(
          "The identified model does not predict the held-out poses better than the nominal "
          "one: keep the nominal kinematics and check the poses (too few, or not spread over the "
          "joints).");
    }
  }
  result.status = KinematicIdentificationStatus::kOk;
  result.message = "kinematics identified from " + std::to_string(final_poses.size()) +
                   " poses: loop error " + StatsText(result.final_fit);
  if (!result.held_out_poses.empty()) {
    result.message += "; held-out " + Fixed(result.held_out_before.rms_mm, 3) + " -> " +
                      Fixed(result.held_out_after.rms_mm, 3) + " mm RMS";
  }
  return result;
}

std::string DhParametersToJson(const robot::DhParameters& dh) {
  nlohmann::json j = {
      {"a", dh.a}, {"d", dh.d}, {"alpha", dh.alpha}, {"theta_offset", dh.theta_offset}};
  return j.dump();
}

robot::DhParameters ParseDhParametersJson(const std::string& text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    ThrowBadInput(std::string("kinematics: not JSON (") + e.what() + ")");
  }
  if (!j.is_object())
    ThrowBadInput("kinematics: expected a JSON object with a, d, alpha, theta_offset");
  robot::DhParameters dh;
  std::vector<std::string> problems;
  const auto read = [&](const char* field, std::array<double, 6>& out) {
    if (!j.contains(field) || !j[field].is_array() || j[field].size() != 6) {
      problems.push_back(std::string(field) + ": expected an array of 6 numbers");
      return;
    }
    for (int i = 0; i < 6; ++i) {
      if (!j[field][i].is_number()) {
        problems.push_back(std::string(field) + "[" + std::to_string(i) + "]: not a number");
        continue;
      }
      out[i] = j[field][i].get<double>();
    }
  };
  read("a", dh.a);
  read("d", dh.d);
  read("alpha", dh.alpha);
  read("theta_offset", dh.theta_offset);
  for (const std::string& p : dh.Validate()) problems.push_back(p);
  ThrowIfProblems("kinematics", problems);
  return dh;
}

}  // namespace waymark::calibration
