// SPDX-License-Identifier: GPL-3.0-or-later
// UR10 kinematics: FK against known poses, FK/IK round trips over all 8 branches, singular and
// unreachable targets, joint limits, perturbed DH models, Jacobian, bad parameters.

#include "engine/robot/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "engine/core/units.h"

namespace waymark::robot {
namespace {

JointVector RandomJoints(std::mt19937_64& rng, double bound = kPi) {
  std::uniform_real_distribution<double> u(-bound, bound);
  JointVector q{};
  for (double& v : q) v = u(rng);
  return q;
}

// Largest joint difference modulo 2π.
double WrappedDistance(const JointVector& a, const JointVector& b) {
  double m = 0.0;
  for (int i = 0; i < kJointCount; ++i) m = std::max(m, std::abs(WrapToPi(a[i] - b[i])));
  return m;
}

TEST(Ur10Kinematics, NominalParametersAreUniversalRobotsTable) {
  const DhParameters p = DhParameters::NominalUr10();
  EXPECT_DOUBLE_EQ(p.d[0], 0.1273);
  EXPECT_DOUBLE_EQ(p.a[1], -0.612);
  EXPECT_DOUBLE_EQ(p.a[2], -0.5723);
  EXPECT_DOUBLE_EQ(p.d[3], 0.163941);
  EXPECT_DOUBLE_EQ(p.d[4], 0.1157);
  EXPECT_DOUBLE_EQ(p.d[5], 0.0922);
  EXPECT_DOUBLE_EQ(p.alpha[0], kPi / 2);
  EXPECT_DOUBLE_EQ(p.alpha[3], kPi / 2);
  EXPECT_DOUBLE_EQ(p.alpha[4], -kPi / 2);
  EXPECT_TRUE(p.Validate().empty());
}

TEST(Ur10Kinematics, ZeroConfigurationIsStretchedArm) {
  // At q = 0 the UR10 arm points along -x: x = a2 + a3, y = -(d4 + d6), z = d1 - d5, and the
  // flange z axis is -y of the base.
  const Ur10Kinematics kin;
  const Pose t = kin.BaseFromFlange({0, 0, 0, 0, 0, 0});
  EXPECT_EQ(t.target(), Frame::Base());
  EXPECT_EQ(t.source(), Frame::Flange());
  EXPECT_NEAR(t.translation().x(), -0.612 - 0.5723, 1e-12);
  EXPECT_NEAR(t.translation().y(), -(0.163941 + 0.0922), 1e-12);
  EXPECT_NEAR(t.translation().z(), 0.1273 - 0.1157, 1e-12);
  EXPECT_NEAR(t.rotation().col(2).dot(Eigen::Vector3d(0, -1, 0)), 1.0, 1e-12);
}

TEST(Ur10Kinematics, LinkFramesEndAtFlangeAndKeepLinkLengths) {
  const Ur10Kinematics kin;
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const JointVector q = RandomJoints(rng);
    const auto links = kin.LinkFrames(q);
    EXPECT_TRUE(links[0].IsApprox(Pose::Identity()));
    EXPECT_TRUE(links[6].IsApprox(kin.BaseFromFlange(q), 1e-12, 1e-12));
    EXPECT_EQ(links[6].source(), Frame::Flange());
    // Upper arm and forearm lengths between frames 1-2 and 2-3 do not depend on the joints.
    EXPECT_NEAR((links[2].translation() - links[1].translation()).norm(), 0.612, 1e-12);
    EXPECT_NEAR((links[3].translation() - links[2].translation()).norm(), 0.5723, 1e-12);
  }
}

TEST(Ur10Kinematics, EightSolutionsForATypicalWorkPose) {
  // Tool down in front of the robot, well inside the workspace: every branch reaches it.
  const Ur10Kinematics kin;
  const JointVector q{0.2, -1.3, 1.6, -1.9, -1.57, 0.3};
  const IkResult ik = kin.Solve(kin.BaseFromFlange(q), q[5]);
  ASSERT_EQ(ik.status, IkStatus::kSolved) << ik.message;
  ASSERT_EQ(ik.solutions.size(), 8u) << ik.message;
  std::set<int> branches;
  for (const IkSolution& s : ik.solutions) {
    branches.insert(static_cast<int>(s.shoulder) * 4 + static_cast<int>(s.wrist) * 2 +
                    static_cast<int>(s.elbow));
    EXPECT_TRUE(kin.BaseFromFlange(s.joints).IsApprox(kin.BaseFromFlange(q), 1e-9, 1e-9));
  }
  EXPECT_EQ(branches.size(), 8u);
}

TEST(Ur10Kinematics, AllBranchesRoundTripOverRandomConfigurations) {
  const Ur10Kinematics kin;
  std::mt19937_64 rng(1);
  int with_eight = 0;
  const int trials = 2000;
  for (int trial = 0; trial < trials; ++trial) {
    const JointVector q = RandomJoints(rng);
    const Pose target = kin.BaseFromFlange(q);
    const IkResult ik = kin.Solve(target, q[5]);
    ASSERT_EQ(ik.status, IkStatus::kSolved) << ik.message;
    // Every branch is accounted for: returned, or without a real solution (the other shoulder
    // or wrist branch can put the wrist centre out of the elbow's reach).
    EXPECT_EQ(static_cast<int>(ik.solutions.size()) + ik.unreachable_branches, 8) << ik.message;
    EXPECT_EQ(ik.failed_validation_branches, 0);
    if (ik.solutions.size() == 8u) ++with_eight;
    bool original_found = false;
    for (const IkSolution& s : ik.solutions) {
      const PoseDifference diff = Difference(target, kin.BaseFromFlange(s.joints));
      EXPECT_LT(diff.translation_m, 1e-9);
      EXPECT_LT(diff.rotation_rad, 1e-9);
      EXPECT_LE(s.fk_error_m, 1e-9);
      for (double v : s.joints) ASSERT_TRUE(std::isfinite(v));
      if (WrappedDistance(s.joints, q) < 1e-6) original_found = true;
    }
    EXPECT_TRUE(original_found) << "trial " << trial;
  }
  // Random joints over the full circle often fold the arm; still most poses have 8 branches.
  EXPECT_GT(with_eight, trials / 2);
  std::printf("random configurations with all 8 branches: %d of %d\n", with_eight, trials);
}

TEST(Ur10Kinematics, NearestSolutionReturnsTheConfigurationWeCameFrom) {
  const Ur10Kinematics kin;
  std::mt19937_64 rng(2);
  std::normal_distribution<double> jitter(0.0, 0.01);
  int came_back = 0;
  for (int trial = 0; trial < 500; ++trial) {
    // Use the full ±2π range so that 2π-equivalents matter.
    const JointVector q = RandomJoints(rng, 2 * kPi - 0.1);
    JointVector current = q;
    for (double& v : current) v += jitter(rng);
    const NearestIkResult nearest = kin.NearestSolution(kin.BaseFromFlange(q), current);
    ASSERT_EQ(nearest.status, IkStatus::kSolved) << nearest.message;
    // Never farther than the configuration we came from; next to a singularity another
    // branch can be nearer.
    EXPECT_LE(nearest.joint_distance_rad, MaxJointDistance(q, current) + 1e-9);
    if (MaxJointDistance(nearest.solution.joints, q) < 1e-6) ++came_back;
  }
  EXPECT_GE(came_back, 495);
}

TEST(Ur10Kinematics, WristSingularityIsReportedWithFiniteJoints) {
  const Ur10Kinematics kin;
  // q5 = 0: wrist 3 axis parallel to the shoulder/elbow axes.
  const JointVector q{0.3, -1.2, 1.4, -0.9, 0.0, 0.5};
  const IkResult ik = kin.Solve(kin.BaseFromFlange(q), q[5]);
  ASSERT_EQ(ik.status, IkStatus::kSolved) << ik.message;
  EXPECT_TRUE(ik.any_singular);
  bool wrist_flagged = false;
  for (const IkSolution& s : ik.solutions) {
    for (double v : s.joints) ASSERT_TRUE(std::isfinite(v));
    EXPECT_LE(s.fk_error_m, 1e-9);
    if (s.wrist_singular) {
      wrist_flagged = true;
      // q6 is free at the singularity; it is taken from the hint.
      EXPECT_NEAR(s.joints[5], q[5], 1e-6);
    }
  }
  EXPECT_TRUE(wrist_flagged);
  EXPECT_NE(ik.message.find("singular"), std::string::npos);
}

TEST(Ur10Kinematics, ElbowSingularityIsReportedWithFiniteJoints) {
  const Ur10Kinematics kin;
  const JointVector q{0.3, -1.2, 0.0, -0.9, 1.1, 0.5};  // arm stretched
  const IkResult ik = kin.Solve(kin.BaseFromFlange(q), q[5]);
  ASSERT_EQ(ik.status, IkStatus::kSolved) << ik.message;
  bool elbow_flagged = false;
  for (const IkSolution& s : ik.solutions) {
    for (double v : s.joints) ASSERT_TRUE(std::isfinite(v));
    EXPECT_LE(s.fk_error_m, 1e-9);
    elbow_flagged = elbow_flagged || s.elbow_singular;
  }
  EXPECT_TRUE(elbow_flagged);
}

TEST(Ur10Kinematics, TargetBeyondReachIsUnreachable) {
  const Ur10Kinematics kin;
  const Pose far(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1.6, 0.2, 0.3), Frame::Base(),
                 Frame::Flange());
  const IkResult ik = kin.Solve(far);
  EXPECT_EQ(ik.status, IkStatus::kUnreachable);
  EXPECT_TRUE(ik.solutions.empty());
  EXPECT_EQ(ik.unreachable_branches, 8);
  EXPECT_NE(ik.message.find("unreachable"), std::string::npos);
  const NearestIkResult nearest = kin.NearestSolution(far, {0, -1.5, 1.5, -1.5, -1.5, 0});
  EXPECT_EQ(nearest.status, IkStatus::kUnreachable);
}

TEST(Ur10Kinematics, WristCentreOnBaseAxisIsUnreachable) {
  const Ur10Kinematics kin;
  // Flange pointing down above the base: wrist centre on the z axis, inside the d4 cylinder.
  Eigen::Matrix3d down;
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Pose above(down, Eigen::Vector3d(0.0, 0.0, 0.8), Frame::Base(), Frame::Flange());
  const IkResult ik = kin.Solve(above);
  EXPECT_EQ(ik.status, IkStatus::kUnreachable);
  EXPECT_NE(ik.message.find("shoulder offset"), std::string::npos);
}

TEST(Ur10Kinematics, JointLimitsDropSolutions) {
  const JointVector q{0.4, -1.3, 1.2, -1.4, -1.5, 0.2};
  IkOptions narrow;
  // Only q1 near 0.4 is allowed: the other shoulder branch disappears.
  narrow.limits.lower[0] = 0.2;
  narrow.limits.upper[0] = 0.6;
  const Ur10Kinematics full;
  const Ur10Kinematics limited(DhParameters::NominalUr10(), narrow);
  const Pose target = full.BaseFromFlange(q);
  const IkResult all = full.Solve(target);
  const IkResult some = limited.Solve(target);
  ASSERT_EQ(all.solutions.size(), 8u);
  ASSERT_EQ(some.status, IkStatus::kSolved);
  EXPECT_EQ(some.solutions.size(), 4u);
  EXPECT_EQ(some.outside_limit_branches, 4);
  for (const IkSolution& s : some.solutions) {
    EXPECT_TRUE(narrow.limits.Contains(s.joints));
  }

  IkOptions impossible;
  impossible.limits.lower[0] = 1.5;  // no branch has q1 in [1.5, 1.6]
  impossible.limits.upper[0] = 1.6;
  const Ur10Kinematics none(DhParameters::NominalUr10(), impossible);
  const IkResult r = none.Solve(target);
  EXPECT_EQ(r.status, IkStatus::kOutsideJointLimits);
  EXPECT_NE(r.message.find("joint limits"), std::string::npos);
}

TEST(Ur10Kinematics, SolutionsUseTheEquivalentInsideTheLimits) {
  IkOptions options;
  options.limits.lower[5] = -0.5;  // q6 only in [-0.5, 6]: q6 = -2 must become 2π - 2
  options.limits.upper[5] = 6.0;
  const Ur10Kinematics kin(DhParameters::NominalUr10(), options);
  const JointVector q{0.4, -1.3, 1.2, -1.4, -1.5, -2.0};
  const IkResult ik = kin.Solve(kin.BaseFromFlange(q), q[5]);
  ASSERT_EQ(ik.status, IkStatus::kSolved);
  bool original_found = false;
  for (const IkSolution& s : ik.solutions) {
    EXPECT_TRUE(options.limits.Contains(s.joints));
    if (WrappedDistance(s.joints, q) < 1e-6) {
      original_found = true;
      EXPECT_NEAR(s.joints[5], 2 * kPi - 2.0, 1e-6);
    }
  }
  EXPECT_TRUE(original_found);
  // Standing right next to the forbidden q6 = -2, the nearest solution is still inside.
  const NearestIkResult nearest =
      kin.NearestSolution(kin.BaseFromFlange(q), {0.4, -1.3, 1.2, -1.4, -1.5, -0.45});
  ASSERT_EQ(nearest.status, IkStatus::kSolved);
  EXPECT_TRUE(options.limits.Contains(nearest.solution.joints));
}

TEST(Ur10Kinematics, PerturbedParametersRoundTripThroughRefinement) {
  DhParameters dh = DhParameters::NominalUr10();
  std::mt19937_64 rng(5);
  std::normal_distribution<double> len(0.0, 0.001);
  std::normal_distribution<double> ang(0.0, RadFromDeg(0.2));
  for (int i = 0; i < kJointCount; ++i) {
    dh.a[i] += len(rng);
    dh.d[i] += len(rng);
    dh.alpha[i] += ang(rng);
    dh.theta_offset[i] += ang(rng);
  }
  const Ur10Kinematics kin(dh);
  int tested = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const JointVector q = RandomJoints(rng);
    // Away from the wrist, elbow and shoulder singularities, where the ideal-structure seed is
    // good (the wrist centre must be clear of the d4 cylinder around the base axis).
    if (std::abs(std::sin(q[4])) < 0.2 || std::abs(std::sin(q[2])) < 0.2) continue;
    const Pose target = kin.BaseFromFlange(q);
    const Eigen::Vector3d wrist = target.translation() - dh.d[5] * target.rotation().col(2);
    if (std::hypot(wrist.x(), wrist.y()) - std::abs(dh.d[3]) < 0.03) continue;
    ++tested;
    const NearestIkResult nearest = kin.NearestSolution(target, q);
    ASSERT_EQ(nearest.status, IkStatus::kSolved) << nearest.message;
    EXPECT_TRUE(kin.BaseFromFlange(nearest.solution.joints).IsApprox(target, 1e-9, 1e-9));
    EXPECT_LT(MaxJointDistance(nearest.solution.joints, q), 1e-6) << "trial " << trial;
  }
  EXPECT_GT(tested, 150);
}

TEST(Ur10Kinematics, PerturbedParametersNearSingularitiesReportInsteadOfNaN) {
  DhParameters dh = DhParameters::NominalUr10();
  dh.alpha[4] += RadFromDeg(0.3);
  dh.a[2] += 0.002;
  const Ur10Kinematics kin(dh);
  const JointVector q{0.3, -1.2, 1.4, -0.9, 0.001, 0.5};  // wrist almost singular
  const IkResult ik = kin.Solve(kin.BaseFromFlange(q), q[5]);
  EXPECT_EQ(static_cast<int>(ik.solutions.size()) + ik.unreachable_branches +
                ik.failed_validation_branches + ik.outside_limit_branches,
            8);
  for (const IkSolution& s : ik.solutions) {
    for (double v : s.joints) ASSERT_TRUE(std::isfinite(v));
    EXPECT_LE(s.fk_error_m, 1e-9);
  }
}

TEST(Ur10Kinematics, JacobianMatchesFiniteDifferences) {
  const Ur10Kinematics kin;
  std::mt19937_64 rng(7);
  const JointVector q = RandomJoints(rng);
  const Eigen::Matrix<double, 6, 6> j = kin.Jacobian(q);
  const double h = 1e-6;
  const Pose t0 = kin.BaseFromFlange(q);
  for (int i = 0; i < kJointCount; ++i) {
    JointVector qh = q;
    qh[i] += h;
    const Pose t1 = kin.BaseFromFlange(qh);
    const Eigen::Vector3d dv = (t1.translation() - t0.translation()) / h;
    const Eigen::Vector3d dw =
        Eigen::AngleAxisd(t1.rotation() * t0.rotation().transpose()).angle() *
        Eigen::AngleAxisd(t1.rotation() * t0.rotation().transpose()).axis() / h;
    EXPECT_LT((dv - j.block<3, 1>(0, i)).norm(), 1e-5) << "joint " << i;
    EXPECT_LT((dw - j.block<3, 1>(3, i)).norm(), 1e-5) << "joint " << i;
  }
}

TEST(Ur10KinematicsBadInput, InvalidParametersAreNamed) {
  DhParameters dh = DhParameters::NominalUr10();
  dh.a[2] = std::nan("");
  dh.d[5] = 0.0;
  const auto problems = dh.Validate();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("a[2]"), std::string::npos);
  EXPECT_NE(problems[1].find("d[5]"), std::string::npos);
  EXPECT_THROW(Ur10Kinematics{dh}, std::invalid_argument);
  try {
    Ur10Kinematics bad(dh);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("a[2]"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("d[5]"), std::string::npos);
  }
}

TEST(Ur10KinematicsBadInput, InvalidLimitsAndOptionsAreNamed) {
  IkOptions options;
  options.limits.lower[3] = 1.0;
  options.limits.upper[3] = 1.0;
  options.validation_tol_m = 0.0;
  options.singularity_tol = -1.0;
  options.max_refinement_iterations = -2;
  const auto problems = options.Validate();
  ASSERT_EQ(problems.size(), 4u);
  EXPECT_NE(problems[0].find("limits.lower[3]"), std::string::npos);
  EXPECT_NE(problems[1].find("validation_tol_m"), std::string::npos);
  EXPECT_NE(problems[2].find("singularity_tol"), std::string::npos);
  EXPECT_NE(problems[3].find("max_refinement_iterations"), std::string::npos);
  EXPECT_THROW(Ur10Kinematics(DhParameters::NominalUr10(), options), std::invalid_argument);
}

TEST(Ur10KinematicsBadInput, NonFiniteJointsThrow) {
  const Ur10Kinematics kin;
  EXPECT_THROW(kin.BaseFromFlange({0, std::nan(""), 0, 0, 0, 0}), std::invalid_argument);
  EXPECT_THROW(
      kin.NearestSolution(kin.BaseFromFlange({0, -1, 1, 0, 1, 0}), {0, 0, 0, 0, 0, INFINITY}),
      std::invalid_argument);
}

TEST(WrapToPi, WrapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(WrapToPi(kPi), kPi);
  EXPECT_DOUBLE_EQ(WrapToPi(-kPi), kPi);
  EXPECT_NEAR(WrapToPi(3 * kPi + 0.1), -kPi + 0.1, 1e-12);
  EXPECT_NEAR(WrapToPi(-0.2), -0.2, 1e-15);
}

}  // namespace
}  // namespace waymark::robot
