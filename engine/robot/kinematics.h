// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// UR10 kinematics (thesis 3.3): standard Denavit–Hartenberg forward kinematics (Eq. 43–44) and
// the closed-form inverse kinematics of the UR arm family with all 8 solutions, joint limits,
// singularity reporting and the solution nearest to the current joints.
//
// Frames: base (RCS) and flange (FCS) as in DESIGN.md; link frame i is the DH frame after
// joint i (link 0 = base, link 6 = flange). Units: metres and radians.
//
// The same code serves the nominal robot (what the controller believes) and a perturbed "true"
// robot in the simulator: everything is parametrised by DhParameters. The closed form is exact
// for the UR structure (a1 = a4 = a5 = a6 = 0, d2 = d3 = 0, alpha = [pi/2, 0, 0, pi/2, -pi/2, 0]);
// for perturbed parameters it gives a seed that a few Gauss–Newton steps on the full FK refine,
// and every returned solution is checked by FK. Within a few centimetres (or degrees) of a
// singularity that refinement can fail for perturbed parameters; such branches are counted in
// IkResult::failed_validation_branches, never returned with NaN or unchecked joints.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "engine/core/units.h"
#include "engine/geometry/pose.h"

namespace waymark::robot {

// Joint angles q1..q6 in radians (index 0 = base joint, 5 = wrist 3).
using JointVector = std::array<double, 6>;
inline constexpr int kJointCount = 6;

// Standard DH parameters per joint i (Eq. 43): ^{i-1}T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)
// with theta_i = q_i + theta_offset_i.
struct DhParameters {
  std::array<double, 6> a{};             // link length along x_i, m
  std::array<double, 6> d{};             // link offset along z_{i-1}, m
  std::array<double, 6> alpha{};         // link twist about x_i, rad
  std::array<double, 6> theta_offset{};  // joint zero offset added to q_i, rad

  // Nominal UR10 (Universal Robots' published DH table).
  static DhParameters NominalUr10();
  // Every problem (non-finite values, zero-length arm) naming the field; empty when usable.
  std::vector<std::string> Validate() const;
};

// Per-joint limits, radians; the UR default is ±2π on every joint.
struct JointLimits {
  JointVector lower{-2 * kPi, -2 * kPi, -2 * kPi, -2 * kPi, -2 * kPi, -2 * kPi};  // rad
  JointVector upper{2 * kPi, 2 * kPi, 2 * kPi, 2 * kPi, 2 * kPi, 2 * kPi};        // rad

  // Every problem (non-finite bound, lower >= upper), naming the joint.
  std::vector<std::string> Validate() const;
  bool Contains(const JointVector& q) const;
};

// Options of the inverse kinematics.
struct IkOptions {
  JointLimits limits;                  // solutions outside are dropped
  double validation_tol_m = 1e-9;      // FK of a solution must match the target this well, m
  double validation_tol_rad = 1e-9;    // ... and in rotation, rad
  double singularity_tol = 1e-6;       // |sin q5|, elbow and shoulder margins below this
                                       // are reported as singular (dimensionless / m)
  int max_refinement_iterations = 20;  // Gauss–Newton steps on the full FK per solution

  std::vector<std::string> Validate() const;
};

// The three binary choices of the closed form (thesis Figure 30 shows the 2-link analogue).
enum class ShoulderBranch { kPlus, kMinus };  // q1 = phi ± acos(d4 / r) + pi/2
enum class WristBranch { kPlus, kMinus };     // q5 = ± acos(...): kMinus is the flipped wrist
enum class ElbowBranch { kPlus, kMinus };     // q3 = ± acos(...): sign of the elbow angle

// One closed-form branch.
struct IkSolution {
  JointVector joints{};  // canonical angles in (-pi, pi]; NearestSolution picks 2π-equivalents
  ShoulderBranch shoulder = ShoulderBranch::kPlus;
  WristBranch wrist = WristBranch::kPlus;
  ElbowBranch elbow = ElbowBranch::kPlus;
  bool wrist_singular = false;     // q5 ≈ 0 or pi: q6 and q4 are not independent (q6 from hint)
  bool elbow_singular = false;     // arm (nearly) stretched or folded: elbow branches coincide
  bool shoulder_singular = false;  // wrist centre (nearly) on the shoulder cylinder r = |d4|
  double fk_error_m = 0.0;         // |FK(joints) - target| translation, m
  double fk_error_rad = 0.0;       // rotation angle between FK(joints) and target, rad
};

enum class IkStatus {
  kSolved,              // at least one solution within limits
  kUnreachable,         // no branch reaches the target (outside the workspace)
  kOutsideJointLimits,  // reachable, but every solution violates the joint limits
};
std::string ToString(IkStatus status);

struct IkResult {
  IkStatus status = IkStatus::kUnreachable;
  std::string message;                 // plain words: why nothing was found
  std::vector<IkSolution> solutions;   // only solutions validated by FK and within limits
  int unreachable_branches = 0;        // of the 8 branches, how many had no real solution
  int outside_limit_branches = 0;      // ... how many were dropped for the joint limits
  int failed_validation_branches = 0;  // ... how many failed the FK check
  bool any_singular = false;           // some returned solution is at a singularity
};

struct NearestIkResult {
  IkStatus status = IkStatus::kUnreachable;
  std::string message;
  IkSolution solution;              // joints already moved to the 2π-equivalent nearest current
  double joint_distance_rad = 0.0;  // max |q - current| over joints
};

class Ur10Kinematics {
 public:
  explicit Ur10Kinematics(DhParameters dh = DhParameters::NominalUr10(), IkOptions options = {});

  const DhParameters& dh() const { return dh_; }
  const IkOptions& options() const { return options_; }

  // base_from_flange (frames Base/Flange), Eq. 44.
  Pose BaseFromFlange(const JointVector& joints) const;
  // base_from_link_i for i = 0..6 (0 = identity at the base, 6 = flange), frames Base/untagged.
  std::array<Pose, 7> LinkFrames(const JointVector& joints) const;
  // Geometric Jacobian (rows: linear velocity of the flange origin, then angular velocity, both
  // in the base frame), exact for any DH parameters.
  Eigen::Matrix<double, 6, 6> Jacobian(const JointVector& joints) const;

  // All closed-form solutions for `base_from_flange`. At a wrist singularity q6 is taken from
  // `q6_hint` (the current q6, usually).
  IkResult Solve(const Pose& base_from_flange, double q6_hint = 0.0) const;
  // The solution with the smallest joint motion from `current` (each joint moved to the
  // 2π-equivalent within limits nearest the current value; ties: smallest max joint step).
  NearestIkResult NearestSolution(const Pose& base_from_flange, const JointVector& current) const;

 private:
  Eigen::Isometry3d ForwardIsometry(const JointVector& joints) const;
  bool Refine(const Eigen::Isometry3d& target, JointVector& q) const;

  DhParameters dh_;
  IkOptions options_;
  bool ideal_structure_ = true;  // the closed form is exact (no refinement expected)
};

// Angle wrapped to (-pi, pi].
double WrapToPi(double angle_rad);
// Largest |a_i - b_i| over joints, radians (no wrapping).
double MaxJointDistance(const JointVector& a, const JointVector& b);

}  // namespace waymark::robot
