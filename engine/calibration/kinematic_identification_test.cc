// SPDX-License-Identifier: GPL-3.0-or-later
// Kinematic identification round trips: the simulator's perturbed UR10 (sim::RobotErrorModel)
// carries a camera with a known flange_from_camera over a plate at a known base_from_plate; the
// plate pose each joint configuration would show is computed from the true geometry (noise-free,
// or with the robot's repeatability and the stereo plate pose's noise); the identified DH, X and
// Z are compared with the truth up to the gauge the header names (base and tool parameters held).

#include "engine/calibration/kinematic_identification.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <iostream>
#include <random>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/sim/robot_error_model.h"

namespace waymark::calibration {
namespace {

Pose TrueX() {
  Vector6d v;
  v << 71.3, 120.6, -56.2, 12.4, -8.1, 2.6;  // camera_from_flange as Table 34, mm and degrees
  return Pose::FromXyzMmEulerDeg(v).inverse();
}

Pose TrueZ() {
  return Pose(Eigen::Matrix3d(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())),
              Eigen::Vector3d(0.04, -0.66, 0.01));
}

Pose Dh(double theta, double d, double a, double alpha) {
  const Eigen::Isometry3d t =
      Eigen::Isometry3d(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ())) *
      Eigen::Translation3d(0, 0, d) * Eigen::Translation3d(a, 0, 0) *
      Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX());
  return Pose(t);
}

// Random joint configurations around the home pose (tool down, elbow up) with every joint moved.
std::vector<robot::JointVector> RandomJoints(int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const std::array<double, 6> spread_deg{25, 15, 15, 25, 25, 180};
  std::vector<robot::JointVector> out;
  const robot::JointVector home = sim::HomeJoints();
  for (int i = 0; i < count; ++i) {
    robot::JointVector q = home;
    for (int j = 0; j < 6; ++j) {
      std::uniform_real_distribution<double> u(-spread_deg[j], spread_deg[j]);
      q[j] += RadFromDeg(u(rng));
    }
    out.push_back(q);
  }
  return out;
}

struct Noise {
  double robot_mm = 0.0;   // ± uniform per axis of the flange position (repeatability)
  double robot_deg = 0.0;  // ± uniform per axis of the flange rotation
  double plate_mm = 0.0;   // 1 sigma per axis of the measured plate position
  double plate_deg = 0.0;  // 1 sigma per axis of the measured plate rotation
};

std::vector<KinematicPose> Observe(const sim::RobotErrorModel& model,
                                   const std::vector<robot::JointVector>& joints,
                                   const Noise& noise, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<KinematicPose> out;
  for (const robot::JointVector& q : joints) {
    Pose flange = model.TrueBaseFromFlange(q).WithFrames({}, {});
    const Eigen::Vector3d dt = MFromMm(noise.robot_mm) * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d dr =
        RadFromDeg(noise.robot_deg) * Eigen::Vector3d(u(rng), u(rng), u(rng));
    flange = Pose(RotationFromRotationVector(dr), dt) * flange;
    Pose c = (flange * TrueX()).inverse() * TrueZ();
    const Eigen::Vector3d pt = MFromMm(noise.plate_mm) * Eigen::Vector3d(n(rng), n(rng), n(rng));
    const Eigen::Vector3d pr =
        RadFromDeg(noise.plate_deg) * Eigen::Vector3d(n(rng), n(rng), n(rng));
    c = Pose(RotationFromRotationVector(pr), pt) * c;
    out.push_back({q, c});
  }
  return out;
}

// X and Z the identification can reach: the true ones moved by the held base parameters
// (theta_offset[0], d[0]) and the held tool parameters (joint 6), see the header.
Pose GaugeX(const robot::DhParameters& truth, const robot::DhParameters& nominal) {
  const Pose c =
      Dh(0.0, nominal.d[5], nominal.a[5], nominal.alpha[5]).inverse() *
      Dh(truth.theta_offset[5] - nominal.theta_offset[5], truth.d[5], truth.a[5], truth.alpha[5]);
  return c * TrueX();
}

Pose GaugeZ(const robot::DhParameters& truth, const robot::DhParameters& nominal) {
  const Pose g =
      Dh(truth.theta_offset[0] - nominal.theta_offset[0], truth.d[0] - nominal.d[0], 0.0, 0.0);
  return g.inverse() * TrueZ();
}

sim::RobotErrorOptions DhOnly() {
  sim::RobotErrorOptions o;
  o.wrist_axis_tilt_sigma_deg = 0.0;
  o.joint_elasticity_deg_per_nm = 0.0;
  return o;
}

TEST(KinematicIdentification, NoiseFreeRecoversTheSimulatorsDhErrorsExactly) {
  const sim::RobotErrorModel model(DhOnly(), 3);
  const robot::DhParameters nominal = robot::DhParameters::NominalUr10();
  const robot::DhParameters& truth = model.true_dh();
  const auto poses = Observe(model, RandomJoints(40, 11), {}, 5);
  // Start from the X and Z of the mechanical drawing: a few mm and degrees off.
  const Pose x0 =
      Pose::FromTranslationRotationVector({0.003, -0.002, 0.004}, {0.01, -0.02, 0.015}) * TrueX();
  const Pose z0 =
      Pose::FromTranslationRotationVector({-0.004, 0.003, 0.002}, {0.01, 0.01, -0.02}) * TrueZ();
  const KinematicIdentificationResult r = IdentifyKinematics(poses, nominal, x0, z0);
  ASSERT_TRUE(r.IsUsable()) << r.message;
  EXPECT_TRUE(r.numerically_fixed.empty()) << r.numerically_fixed.front();
  EXPECT_EQ(r.rank, r.estimated_count);
  EXPECT_EQ(r.estimated_count, 16 + 12);  // 24 DH minus 8 held, plus X and Z
  EXPECT_LT(r.final_fit.max_mm, 1e-5);
  EXPECT_LT(r.final_fit.max_deg, 1e-6);
  EXPECT_LT(r.held_out_after.max_mm, 1e-5);
  EXPECT_GT(r.held_out_before.rms_mm, 0.1);  // the nominal model misses (≈ ±1 mm robot)
  // Every estimated DH parameter is the simulator's (d[3] carries d[1] + d[2]: parallel axes).
  // The parallel axes are off by 0.01 deg, so the sum is exact to d × alpha ≈ 1e-7 m.
  for (const IdentifiedDhParameter& p : r.parameters) {
    const int j = p.name.back() == ']' ? p.name[p.name.size() - 2] - '0' : -1;
    const std::string field = p.name.substr(0, p.name.find('['));
    double expected = 0.0;
    if (field == "a") expected = truth.a[j];
    if (field == "d") expected = truth.d[j];
    if (field == "alpha") expected = truth.alpha[j];
    if (field == "theta_offset") expected = truth.theta_offset[j];
    if (p.name == "d[3]") expected += truth.d[1] + truth.d[2] - nominal.d[1] - nominal.d[2];
    if (!p.estimated) {
      EXPECT_EQ(p.value, p.nominal) << p.name;
      EXPECT_FALSE(p.held_because.empty()) << p.name;
      continue;
    }
    EXPECT_NEAR(p.value, expected, 1e-6) << p.name << " nominal " << p.nominal;
  }
  const PoseDifference dx = Difference(r.flange_from_camera, GaugeX(truth, nominal));
  const PoseDifference dz =
      Difference(r.base_from_plate.WithFrames({}, {}), GaugeZ(truth, nominal));
  EXPECT_LT(dx.translation_m, 1e-6);
  EXPECT_LT(dx.rotation_rad, 1e-7);
  EXPECT_LT(dz.translation_m, 1e-6);
  EXPECT_LT(dz.rotation_rad, 1e-7);
}

TEST(KinematicIdentification, NoiseFreeWithWristTiltPredictsUnseenPosesExactly) {
  sim::RobotErrorOptions o;
  o.joint_elasticity_deg_per_nm = 0.0;  // tilt + DH errors: exactly representable (header)
  const sim::RobotErrorModel model(o, 2);
  const auto poses = Observe(model, RandomJoints(40, 21), {}, 6);
  const KinematicIdentificationResult r =
      IdentifyKinematics(poses, robot::DhParameters::NominalUr10(), TrueX(), TrueZ());
  ASSERT_TRUE(r.IsUsable()) << r.message;
  // The simulator turns the tilt about the flange origin, which lies a[5] (≈ 0.2 mm) off the
  // joint-6 axis: a q6-dependent shift of tilt × a[5] ≈ 0.007 × 0.2 mm ≈ 1.4e-3 mm that no DH
  // model represents. Everything else is exact, so the tolerance is a few times that shift.
  EXPECT_LT(r.final_fit.max_mm, 5e-3);
  EXPECT_LT(r.final_fit.max_deg, 1e-4);
  // Unseen configurations: the camera in the plate frame, Z^-1 FK(q) X, as the truth has it.
  const robot::Ur10Kinematics identified = r.Kinematics();
  for (const robot::JointVector& q : RandomJoints(20, 99)) {
    const Pose predicted = r.base_from_plate.WithFrames({}, {}).inverse() *
                           identified.BaseFromFlange(q).WithFrames({}, {}) *
                           r.flange_from_camera.WithFrames({}, {});
    const Pose truth = TrueZ().inverse() * model.TrueBaseFromFlange(q).WithFrames({}, {}) * TrueX();
    const PoseDifference d = Difference(predicted, truth);
    EXPECT_LT(d.translation_m, 1e-5);
    EXPECT_LT(d.rotation_rad, 2e-6);
  }
}

TEST(KinematicIdentification, WithNoiseXIsWithinItsCovarianceAndHeldOutImproves) {
  const sim::RobotErrorModel model(DhOnly(), 1);
  const robot::DhParameters nominal = robot::DhParameters::NominalUr10();
  // The simulator's repeatability (±0.1 mm, ±0.005 deg) and a stereo plate pose of 0.01 mm /
  // 0.005 deg (1 sigma); the identification's default sigmas describe this noise.
  const Noise noise{0.1, 0.005, 0.01, 0.005};
  const auto poses = Observe(model, RandomJoints(60, 31), noise, 7);
  const KinematicIdentificationResult r = IdentifyKinematics(poses, nominal, TrueX(), TrueZ());
  ASSERT_TRUE(r.IsUsable()) << r.message;
  ASSERT_EQ(r.flange_from_camera_std.size(), 6u);
  // The loop residual is the noise. Per axis: uniform ±0.1 mm has RMS 0.058 mm; the plate's
  // 0.01 mm, and its 0.005 deg about the camera 0.45 m away, 0.039 mm. The norm's RMS is
  // sqrt(3) times the per-axis RMS; the fit removes 28 of 360 degrees of freedom.
  const double per_axis_mm = std::sqrt(std::pow(0.1 / std::sqrt(3.0), 2) + std::pow(0.01, 2) +
                                       std::pow(450.0 * RadFromDeg(0.005), 2));
  const double expected_rms_mm = std::sqrt(3.0) * per_axis_mm * std::sqrt(332.0 / 360.0);
  EXPECT_NEAR(r.final_fit.rms_mm, expected_rms_mm, 0.2 * expected_rms_mm);
  // Held-out: the identified model misses by the noise plus its parameters' error, the nominal
  // one by the robot's geometry error.
  EXPECT_LT(r.held_out_after.rms_mm, 1.5 * expected_rms_mm);
  EXPECT_LT(r.held_out_after.rms_mm, r.held_out_before.rms_mm);
  // X against the reachable truth, per component within 4 standard deviations of the
  // identification's own covariance (scaled by the observed residual).
  const Pose expected = GaugeX(model.true_dh(), nominal);
  const Eigen::Vector3d dt = r.flange_from_camera.translation() - expected.translation();
  const Eigen::Vector3d dr =
      RotationVectorFromRotation(r.flange_from_camera.rotation() * expected.rotation().transpose());
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(std::abs(dt[k]), 4.0 * r.flange_from_camera_std[3 + k] + 1e-6) << "t" << k;
    EXPECT_LT(std::abs(dr[k]), 4.0 * r.flange_from_camera_std[k] + 1e-7) << "r" << k;
  }
  std::cout << "identification (noise): X error vs reachable truth " << MmFromM(dt.norm())
            << " mm / " << DegFromRad(dr.norm()) << " deg; X std "
            << MmFromM(r.flange_from_camera_std[3]) << " / " << MmFromM(r.flange_from_camera_std[4])
            << " / " << MmFromM(r.flange_from_camera_std[5]) << " mm; held-out "
            << r.held_out_before.rms_mm << " -> " << r.held_out_after.rms_mm << " mm RMS\n";
  // The standard deviations are those of 60 poses with ~0.06 mm per axis: well below 0.1 mm.
  for (int k = 3; k < 6; ++k) EXPECT_LT(r.flange_from_camera_std[k], MFromMm(0.05));
}

TEST(KinematicIdentification, PosesThatDoNotMoveAJointReportWhatIsHeld) {
  const sim::RobotErrorModel model(DhOnly(), 4);
  std::vector<robot::JointVector> joints = RandomJoints(40, 41);
  for (robot::JointVector& q : joints) q[4] = sim::HomeJoints()[4];  // joint 5 never moves
  const auto poses = Observe(model, joints, {}, 8);
  const KinematicIdentificationResult r =
      IdentifyKinematics(poses, robot::DhParameters::NominalUr10(), TrueX(), TrueZ());
  ASSERT_TRUE(r.IsUsable()) << r.message;
  ASSERT_FALSE(r.numerically_fixed.empty());
  EXPECT_LE(r.condition_number, KinematicIdentificationOptions{}.max_condition_number);
  bool mentioned = false;
  for (const std::string& line : r.verdict) mentioned |= line.find("Held at nominal") == 0;
  EXPECT_TRUE(mentioned);
  // Still a consistent model: the loop closes on the poses it has.
  EXPECT_LT(r.final_fit.max_mm, 1e-4);
}

TEST(KinematicIdentification, BadOptionsAreAllReported) {
  KinematicIdentificationOptions o;
  o.position_sigma_mm = 0.0;
  o.rotation_sigma_deg = -1.0;
  o.holdout_fraction = 0.7;
  o.min_fit_poses = 2;
  o.max_condition_number = 0.5;
  o.max_iterations = 0;
  const std::vector<std::string> problems = o.Validate();
  EXPECT_EQ(problems.size(), 6u);
  const KinematicIdentificationResult r =
      IdentifyKinematics({}, robot::DhParameters::NominalUr10(), TrueX(), TrueZ(), o);
  EXPECT_EQ(r.status, KinematicIdentificationStatus::kInvalidInput);
  EXPECT_NE(r.message.find("position_sigma_mm"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("max_iterations"), std::string::npos) << r.message;
}

TEST(KinematicIdentification, NonFiniteAndTooFewPosesAreRejected) {
  const sim::RobotErrorModel model(DhOnly(), 1);
  auto poses = Observe(model, RandomJoints(10, 51), {}, 9);
  KinematicIdentificationResult r =
      IdentifyKinematics(poses, robot::DhParameters::NominalUr10(), TrueX(), TrueZ());
  EXPECT_EQ(r.status, KinematicIdentificationStatus::kTooFewPoses);
  EXPECT_NE(r.message.find("need 12"), std::string::npos) << r.message;
  poses[3].joints[2] = std::nan("");
  r = IdentifyKinematics(poses, robot::DhParameters::NominalUr10(), TrueX(), TrueZ());
  EXPECT_EQ(r.status, KinematicIdentificationStatus::kInvalidInput);
  EXPECT_NE(r.message.find("pose 3"), std::string::npos) << r.message;
}

TEST(KinematicIdentification, DhJsonRoundTripsAndBadJsonNamesTheField) {
  robot::DhParameters dh = robot::DhParameters::NominalUr10();
  dh.theta_offset[2] = 1.25e-4;
  dh.a[1] -= 2.5e-4;
  const robot::DhParameters back = ParseDhParametersJson(DhParametersToJson(dh));
  EXPECT_EQ(back.a, dh.a);
  EXPECT_EQ(back.d, dh.d);
  EXPECT_EQ(back.alpha, dh.alpha);
  EXPECT_EQ(back.theta_offset, dh.theta_offset);
  EXPECT_THROW(ParseDhParametersJson("not json"), BadInput);
  try {
    ParseDhParametersJson(R"({"a": [0, 0, 0, 0, 0, 0], "d": [1, 2], "alpha": [0,0,0,0,0,0]})");
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("d: expected an array of 6"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("theta_offset"), std::string::npos);
  }
}

}  // namespace
}  // namespace waymark::calibration
