// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/robot/kinematics.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/geometry/rotation.h"

namespace waymark::robot {
namespace {

// Branch arguments (cosines, d4/r) this far beyond ±1 are rounding, not unreachable targets.
constexpr double kClampTol = 1e-10;

// Eq. 43: Rz(theta) Tz(d) Tx(a) Rx(alpha).
Eigen::Isometry3d DhTransform(double theta, double d, double a, double alpha) {
  const double ct = std::cos(theta);
  const double st = std::sin(theta);
  const double ca = std::cos(alpha);
  const double sa = std::sin(alpha);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.matrix() << ct, -st * ca, st * sa, a * ct,  //
      st, ct * ca, -ct * sa, a * st,            //
      0.0, sa, ca, d,                           //
      0.0, 0.0, 0.0, 1.0;
  return t;
}

std::string Name(const char* field, int joint) {
  return std::string(field) + "[" + std::to_string(joint) + "]";
}

// Moves q to the 2π-equivalent inside [lower, upper] that is nearest to `reference`; false when
// no equivalent lies inside.
bool NearestEquivalentInLimits(double q, double reference, double lower, double upper,
                               double& out) {
  const double k_center = std::round((reference - q) / (2 * kPi));
  bool found = false;
  double best = 0.0;
  for (double k = k_center - 2; k <= k_center + 2; k += 1.0) {
    const double candidate = q + 2 * kPi * k;
    if (candidate < lower || candidate > upper) continue;
    if (!found || std::abs(candidate - reference) < std::abs(best - reference)) best = candidate;
    found = true;
  }
  if (found) out = best;
  return found;
}

// 6-vector error target - current: translation (m) and rotation vector of R_t R^T (rad), both in
// the base frame, matching the geometric Jacobian's rows.
Eigen::Matrix<double, 6, 1> PoseError(const Eigen::Isometry3d& target,
                                      const Eigen::Isometry3d& current) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = target.translation() - current.translation();
  e.tail<3>() = RotationVectorFromRotation(target.linear() * current.linear().transpose());
  return e;
}

}  // namespace

double WrapToPi(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2 * kPi);  // [-pi, pi]
  if (wrapped <= -kPi) wrapped += 2 * kPi;
  return wrapped;
}

double MaxJointDistance(const JointVector& a, const JointVector& b) {
  double m = 0.0;
  for (int i = 0; i < kJointCount; ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

std::string ToString(IkStatus status) {
  switch (status) {
    case IkStatus::kSolved:
      return "solved";
    case IkStatus::kUnreachable:
      return "unreachable";
    case IkStatus::kOutsideJointLimits:
      return "outside joint limits";
  }
  return "unknown";
}

DhParameters DhParameters::NominalUr10() {
  DhParameters p;
  p.a = {0.0, -0.612, -0.5723, 0.0, 0.0, 0.0};
  p.d = {0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922};
  p.alpha = {kPi / 2, 0.0, 0.0, kPi / 2, -kPi / 2, 0.0};
  p.theta_offset = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  return p;
}

std::vector<std::string> DhParameters::Validate() const {
  std::vector<std::string> problems;
  for (int i = 0; i < kJointCount; ++i) {
    if (!std::isfinite(a[i])) problems.push_back(Name("a", i) + " is not finite");
    if (!std::isfinite(d[i])) problems.push_back(Name("d", i) + " is not finite");
    if (!std::isfinite(alpha[i])) problems.push_back(Name("alpha", i) + " is not finite");
    if (!std::isfinite(theta_offset[i]))
      problems.push_back(Name("theta_offset", i) + " is not finite");
  }
  if (std::isfinite(a[1]) && std::isfinite(a[2]) && (a[1] == 0.0 || a[2] == 0.0)) {
    problems.push_back("a[1] = " + std::to_string(a[1]) + ", a[2] = " + std::to_string(a[2]) +
                       ": upper arm and forearm lengths must be non-zero");
  }
  if (std::isfinite(d[5]) && d[5] == 0.0) problems.push_back("d[5] must be non-zero");
  return problems;
}

std::vector<std::string> JointLimits::Validate() const {
  std::vector<std::string> problems;
  for (int i = 0; i < kJointCount; ++i) {
    if (!std::isfinite(lower[i])) problems.push_back(Name("lower", i) + " is not finite");
    if (!std::isfinite(upper[i])) problems.push_back(Name("upper", i) + " is not finite");
    if (std::isfinite(lower[i]) && std::isfinite(upper[i]) && !(lower[i] < upper[i])) {
      problems.push_back(Name("lower", i) + " = " + std::to_string(lower[i]) + " must be below " +
                         Name("upper", i) + " = " + std::to_string(upper[i]));
    }
  }
  return problems;
}

bool JointLimits::Contains(const JointVector& q) const {
  for (int i = 0; i < kJointCount; ++i) {
    if (!(q[i] >= lower[i] && q[i] <= upper[i])) return false;
  }
  return true;
}

std::vector<std::string> IkOptions::Validate() const {
  std::vector<std::string> problems = limits.Validate();
  for (auto& p : problems) p = "limits." + p;
  if (!(validation_tol_m > 0.0))
    problems.push_back("validation_tol_m = " + std::to_string(validation_tol_m) + " must be > 0");
  if (!(validation_tol_rad > 0.0))
    problems.push_back("validation_tol_rad = " + std::to_string(validation_tol_rad) +
                       " must be > 0");
  if (!(singularity_tol > 0.0 && singularity_tol < 0.1))
    problems.push_back("singularity_tol = " + std::to_string(singularity_tol) +
                       " must be in (0, 0.1)");
  if (max_refinement_iterations < 0)
    problems.push_back("max_refinement_iterations = " + std::to_string(max_refinement_iterations) +
                       " must be >= 0");
  return problems;
}

Ur10Kinematics::Ur10Kinematics(DhParameters dh, IkOptions options)
    : dh_(std::move(dh)), options_(std::move(options)) {
  std::vector<std::string> problems = dh_.Validate();
  for (const auto& p : options_.Validate()) problems.push_back(p);
  if (!problems.empty()) {
    std::string text = "Ur10Kinematics: ";
    for (std::size_t i = 0; i < problems.size(); ++i) text += (i ? "; " : "") + problems[i];
    ThrowInvalidArgument(text);
  }
  const DhParameters nominal = DhParameters::NominalUr10();
  ideal_structure_ = true;
  for (int i : {0, 3, 4, 5}) ideal_structure_ = ideal_structure_ && dh_.a[i] == 0.0;
  for (int i : {1, 2}) ideal_structure_ = ideal_structure_ && dh_.d[i] == 0.0;
  for (int i = 0; i < kJointCount; ++i)
    ideal_structure_ = ideal_structure_ && dh_.alpha[i] == nominal.alpha[i];
}

Eigen::Isometry3d Ur10Kinematics::ForwardIsometry(const JointVector& joints) const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < kJointCount; ++i) {
    t = t * DhTransform(joints[i] + dh_.theta_offset[i], dh_.d[i], dh_.a[i], dh_.alpha[i]);
  }
  return t;
}

Pose Ur10Kinematics::BaseFromFlange(const JointVector& joints) const {
  for (int i = 0; i < kJointCount; ++i) Require(std::isfinite(joints[i]), "joint is not finite");
  Eigen::Isometry3d t = ForwardIsometry(joints);
  // Re-orthonormalise: products of six rotations drift by ~1e-16, far inside Pose's check, but
  // keep the matrix exactly proper for downstream decompositions.
  t.linear() = Eigen::Quaterniond(t.linear()).normalized().toRotationMatrix();
  return Pose(t, Frame::Base(), Frame::Flange());
}

std::array<Pose, 7> Ur10Kinematics::LinkFrames(const JointVector& joints) const {
  std::array<Pose, 7> frames;
  frames[0] = Pose::Identity(Frame::Base(), Frame::Base());
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < kJointCount; ++i) {
    t = t * DhTransform(joints[i] + dh_.theta_offset[i], dh_.d[i], dh_.a[i], dh_.alpha[i]);
    Eigen::Isometry3d clean = t;
    clean.linear() = Eigen::Quaterniond(t.linear()).normalized().toRotationMatrix();
    frames[i + 1] = Pose(clean, Frame::Base(), i == 5 ? Frame::Flange() : Frame::Unspecified());
  }
  return frames;
}

Eigen::Matrix<double, 6, 6> Ur10Kinematics::Jacobian(const JointVector& joints) const {
  Eigen::Matrix<double, 6, 6> j;
  std::array<Eigen::Isometry3d, 7> t;
  t[0] = Eigen::Isometry3d::Identity();
  for (int i = 0; i < kJointCount; ++i) {
    t[i + 1] =
        t[i] * DhTransform(joints[i] + dh_.theta_offset[i], dh_.d[i], dh_.a[i], dh_.alpha[i]);
  }
  const Eigen::Vector3d p = t[6].translation();
  for (int i = 0; i < kJointCount; ++i) {
    // Joint i turns about z of frame i-1 (Eq. 43: Rz(theta_i) comes first).
    const Eigen::Vector3d z = t[i].linear().col(2);
    j.block<3, 1>(0, i) = z.cross(p - t[i].translation());
    j.block<3, 1>(3, i) = z;
  }
  return j;
}

bool Ur10Kinematics::Refine(const Eigen::Isometry3d& target, JointVector& q) const {
  // Levenberg–Marquardt on the full FK: damping grows when a step does not reduce the error,
  // which keeps steps bounded next to singularities where the Jacobian loses rank.
  Eigen::Matrix<double, 6, 1> e = PoseError(target, ForwardIsometry(q));
  double lambda2 = 1e-8;
  for (int iteration = 0; iteration < 4 * options_.max_refinement_iterations; ++iteration) {
    if (e.head<3>().norm() <= 0.1 * options_.validation_tol_m &&
        e.tail<3>().norm() <= 0.1 * options_.validation_tol_rad) {
      return true;
    }
    const Eigen::Matrix<double, 6, 6> jac = Jacobian(q);
    const Eigen::Matrix<double, 6, 6> jjt =
        jac * jac.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 6, 1> dq = jac.transpose() * jjt.partialPivLu().solve(e);
    JointVector trial = q;
    for (int i = 0; i < kJointCount; ++i) trial[i] += dq[i];
    const Eigen::Matrix<double, 6, 1> e_trial = PoseError(target, ForwardIsometry(trial));
    if (e_trial.norm() < e.norm()) {
      q = trial;
      e = e_trial;
      lambda2 = std::max(lambda2 * 0.01, 1e-14);
    } else {
      lambda2 *= 100.0;
      if (lambda2 > 1e4) break;
    }
  }
  return e.head<3>().norm() <= 0.1 * options_.validation_tol_m &&
         e.tail<3>().norm() <= 0.1 * options_.validation_tol_rad;
}

IkResult Ur10Kinematics::Solve(const Pose& base_from_flange, double q6_hint) const {
  Require(std::isfinite(q6_hint), "q6_hint is not finite");
  const Eigen::Isometry3d& target = base_from_flange.isometry();
  const double d1 = dh_.d[0];
  const double a2 = dh_.a[1];
  const double a3 = dh_.a[2];
  const double d4 = dh_.d[3];
  const double d5 = dh_.d[4];
  const double d6 = dh_.d[5];
  const Eigen::Matrix3d r = target.linear();
  const Eigen::Vector3d p = target.translation();
  const double tol = options_.singularity_tol;
  // For perturbed parameters the closed form (on the ideal UR structure) only seeds the
  // refinement: accept branch arguments somewhat beyond ±1 and let the FK check decide.
  const double clamp_tol = ideal_structure_ ? kClampTol : 5e-2;

  IkResult result;
  // Wrist centre (origin of frame 5) lies d6 behind the flange along the flange z axis.
  const Eigen::Vector3d p05 = p - d6 * r.col(2);
  const double radius = std::hypot(p05.x(), p05.y());
  // Joint 2's axis is horizontal and the whole arm after it sits d4 along that axis, so the wrist
  // centre's component along z1 = (s1, -c1, 0) must equal d4: radius * sin(q1 - phi) = d4.
  double shoulder_ratio = radius > 0.0 ? d4 / radius : std::numeric_limits<double>::infinity();
  if (std::abs(shoulder_ratio) > 1.0 + clamp_tol) {
    result.unreachable_branches = 8;
    result.status = IkStatus::kUnreachable;
    std::ostringstream msg;
    msg << "target unreachable: the wrist centre is " << MmFromM(radius)
        << " mm from the base axis, inside the " << MmFromM(std::abs(d4))
        << " mm shoulder offset cylinder; move the target away from the base axis";
    result.message = msg.str();
    return result;
  }
  shoulder_ratio = std::clamp(shoulder_ratio, -1.0, 1.0);
  const bool shoulder_singular = radius - std::abs(d4) < tol;
  const double phi = std::atan2(p05.y(), p05.x());
  const double shoulder_angle = std::acos(shoulder_ratio);

  const std::array<ShoulderBranch, 2> shoulders{ShoulderBranch::kPlus, ShoulderBranch::kMinus};
  const std::array<WristBranch, 2> wrists{WristBranch::kPlus, WristBranch::kMinus};
  const std::array<ElbowBranch, 2> elbows{ElbowBranch::kPlus, ElbowBranch::kMinus};

  for (const ShoulderBranch shoulder : shoulders) {
    const double theta1 =
        phi + (shoulder == ShoulderBranch::kPlus ? shoulder_angle : -shoulder_angle) + kPi / 2;
    const double s1 = std::sin(theta1);
    const double c1 = std::cos(theta1);
    // Flange component along z1 is d4 + d6 cos(theta5).
    double c5 = (p.x() * s1 - p.y() * c1 - d4) / d6;
    if (std::abs(c5) > 1.0 + clamp_tol) {
      result.unreachable_branches += 4;
      continue;
    }
    c5 = std::clamp(c5, -1.0, 1.0);
    for (const WristBranch wrist : wrists) {
      const double theta5 = (wrist == WristBranch::kPlus ? 1.0 : -1.0) * std::acos(c5);
      const double s5 = std::sin(theta5);
      const bool wrist_singular = std::abs(s5) < tol;
      // z1 seen from the flange is (c6 s5, -s6 s5, c5).
      double theta6 = q6_hint + dh_.theta_offset[5];
      if (!wrist_singular) {
        theta6 =
            std::atan2((-r(0, 1) * s1 + r(1, 1) * c1) / s5, (r(0, 0) * s1 - r(1, 0) * c1) / s5);
      }
      // Planar 3R problem in frame 1: strip joint 1 and joints 5–6 off the target.
      const Eigen::Isometry3d t01 = DhTransform(theta1, d1, 0.0, kPi / 2);
      const Eigen::Isometry3d t45 = DhTransform(theta5, d5, 0.0, -kPi / 2);
      const Eigen::Isometry3d t56 = DhTransform(theta6, d6, 0.0, 0.0);
      const Eigen::Isometry3d t14 = t01.inverse() * target * (t45 * t56).inverse();
      const double x = t14.translation().x();
      const double y = t14.translation().y();
      // Eq. 46 with link lengths a2, a3.
      double c3 = (x * x + y * y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
      if (std::abs(c3) > 1.0 + clamp_tol) {
        result.unreachable_branches += 2;
        continue;
      }
      c3 = std::clamp(c3, -1.0, 1.0);
      const bool elbow_singular = 1.0 - std::abs(c3) < tol;
      for (const ElbowBranch elbow : elbows) {
        const double theta3 = (elbow == ElbowBranch::kPlus ? 1.0 : -1.0) * std::acos(c3);
        // Eq. 47.
        const double theta2 =
            std::atan2(y, x) - std::atan2(a3 * std::sin(theta3), a2 + a3 * std::cos(theta3));
        const Eigen::Isometry3d t13 =
            DhTransform(theta2, 0.0, a2, 0.0) * DhTransform(theta3, 0.0, a3, 0.0);
        const Eigen::Isometry3d t34 = t13.inverse() * t14;
        const double theta4 = std::atan2(t34(1, 0), t34(0, 0));

        const std::array<double, 6> theta{theta1, theta2, theta3, theta4, theta5, theta6};
        JointVector q{};
        for (int i = 0; i < kJointCount; ++i) q[i] = WrapToPi(theta[i] - dh_.theta_offset[i]);

        Eigen::Matrix<double, 6, 1> e = PoseError(target, ForwardIsometry(q));
        if (e.head<3>().norm() > 0.1 * options_.validation_tol_m ||
            e.tail<3>().norm() > 0.1 * options_.validation_tol_rad) {
          Refine(target, q);
          e = PoseError(target, ForwardIsometry(q));
        }
        IkSolution solution;
        solution.shoulder = shoulder;
        solution.wrist = wrist;
        solution.elbow = elbow;
        solution.wrist_singular = wrist_singular;
        solution.elbow_singular = elbow_singular;
        solution.shoulder_singular = shoulder_singular;
        solution.fk_error_m = e.head<3>().norm();
        solution.fk_error_rad = e.tail<3>().norm();
        if (!(solution.fk_error_m <= options_.validation_tol_m &&
              solution.fk_error_rad <= options_.validation_tol_rad)) {
          ++result.failed_validation_branches;
          continue;
        }
        bool inside = true;
        for (int i = 0; i < kJointCount && inside; ++i) {
          inside = NearestEquivalentInLimits(WrapToPi(q[i]), 0.0, options_.limits.lower[i],
                                             options_.limits.upper[i], solution.joints[i]);
        }
        if (!inside) {
          ++result.outside_limit_branches;
          continue;
        }
        result.any_singular =
            result.any_singular || wrist_singular || elbow_singular || shoulder_singular;
        result.solutions.push_back(solution);
      }
    }
  }

  std::ostringstream msg;
  if (!result.solutions.empty()) {
    result.status = IkStatus::kSolved;
    msg << result.solutions.size() << " of 8 inverse-kinematics branches reach the target";
    if (result.any_singular) msg << " (some at a singularity: joints there are not unique)";
  } else if (result.outside_limit_branches > 0) {
    result.status = IkStatus::kOutsideJointLimits;
    msg << "target reachable, but all " << result.outside_limit_branches
        << " reaching branches violate the joint limits; widen the limits or choose another pose";
  } else {
    result.status = IkStatus::kUnreachable;
    msg << "target unreachable: " << result.unreachable_branches
        << " of 8 branches have no real solution";
    if (result.failed_validation_branches > 0)
      msg << ", " << result.failed_validation_branches << " failed the FK check";
    msg << "; the flange pose is outside the arm's workspace (reach about 1.3 m)";
  }
  result.message = msg.str();
  return result;
}

NearestIkResult Ur10Kinematics::NearestSolution(const Pose& base_from_flange,
                                                const JointVector& current) const {
  for (int i = 0; i < kJointCount; ++i)
    Require(std::isfinite(current[i]), "current joint is not finite");
  const IkResult all = Solve(base_from_flange, current[5]);
  NearestIkResult nearest;
  nearest.status = all.status;
  nearest.message = all.message;
  if (all.status != IkStatus::kSolved) return nearest;
  double best_score = std::numeric_limits<double>::infinity();
  for (const IkSolution& candidate : all.solutions) {
    IkSolution moved = candidate;
    bool inside = true;
    for (int i = 0; i < kJointCount && inside; ++i) {
      inside = NearestEquivalentInLimits(candidate.joints[i], current[i], options_.limits.lower[i],
                                         options_.limits.upper[i], moved.joints[i]);
    }
    if (!inside) continue;
    // Motion time of a joint move is set by the largest joint step; the sum breaks ties.
    double sum = 0.0;
    for (int i = 0; i < kJointCount; ++i) sum += std::abs(moved.joints[i] - current[i]);
    const double max_step = MaxJointDistance(moved.joints, current);
    const double score = max_step + 1e-3 * sum;
    if (score < best_score) {
      best_score = score;
      nearest.solution = moved;
      nearest.joint_distance_rad = max_step;
    }
  }
  std::ostringstream msg;
  msg << "nearest of " << all.solutions.size() << " solutions needs a largest joint step of "
      << DegFromRad(nearest.joint_distance_rad) << " deg";
  nearest.message = msg.str();
  return nearest;
}

}  // namespace waymark::robot
