// SPDX-License-Identifier: GPL-3.0-or-later
// The simulated robot's true-vs-nominal error field: magnitude as in thesis 5.7.1/5.7.3,
// smooth and nearly linear over the 100-point grid, physically sensible components.

#include "engine/sim/robot_error_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::sim {
namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

RobotErrorOptions Only(double RobotErrorOptions::*field, double value) {
  RobotErrorOptions o;
  o.joint_zero_offset_sigma_deg = 0.0;
  o.wrist_zero_offset_sigma_deg = 0.0;
  o.link_length_sigma_mm = 0.0;
  o.link_twist_sigma_deg = 0.0;
  o.wrist_axis_tilt_sigma_deg = 0.0;
  o.joint_elasticity_deg_per_nm = 0.0;
  o.*field = value;
  return o;
}

// Twenty robots (seeds) measured on the thesis's 10 × 10 grid (5.7.3).
std::vector<ErrorFieldStats> FieldsOfTwentyRobots(const RobotErrorOptions& options) {
  const auto grid = GridOfFlangePoses();
  std::vector<ErrorFieldStats> fields;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    fields.push_back(MeasureErrorField(RobotErrorModel(options, seed), grid, 10, 10));
  }
  return fields;
}

TEST(RobotErrorModel, DefaultErrorFieldHasTheThesisMagnitude) {
  const auto fields = FieldsOfTwentyRobots(RobotErrorOptions{});
  std::vector<double> pos_mean, pos_max, rot_mean, rot_max;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const ErrorFieldStats& s = fields[i];
    std::printf(
        "seed %2zu  position mean %.2f max %.2f range %.2f mm | rotation mean %.2f max %.2f deg, "
        "component ranges %.2f %.2f %.2f deg | neighbour steps %.3f mm %.3f deg | "
        "non-linearity %.3f %.3f\n",
        i + 1, s.position_error_mm.mean, s.position_error_mm.max, s.position_range_mm,
        s.rotation_error_deg.mean, s.rotation_error_deg.max, s.rotation_component_deg[0].range,
        s.rotation_component_deg[1].range, s.rotation_component_deg[2].range,
        s.max_neighbour_position_step_mm, s.max_neighbour_rotation_step_deg,
        s.position_nonlinearity, s.rotation_nonlinearity);
    pos_mean.push_back(s.position_error_mm.mean);
    pos_max.push_back(s.position_error_mm.max);
    rot_mean.push_back(s.rotation_error_deg.mean);
    rot_max.push_back(s.rotation_error_deg.max);
    // No robot of the population is wildly off the thesis's ±1 mm / ±1.5°.
    EXPECT_LT(s.position_error_mm.max, 2.5) << "seed " << i + 1;
    EXPECT_LT(s.rotation_error_deg.max, 2.0) << "seed " << i + 1;
  }
  std::printf(
      "median over 20 robots: position mean %.2f max %.2f mm, rotation mean %.2f max %.2f "
      "deg\n",
      Median(pos_mean), Median(pos_max), Median(rot_mean), Median(rot_max));
  // The typical robot: about 1 mm; orientation error a few tenths of a degree. (Session 1 asked
  // for 0.8–1.8° here, reading DESIGN.md's "±1.5°" as an amplitude; Table 33's 0.8/1.45/1.0° are
  // ranges, i.e. ±0.4–0.7°, and with a 0.8° tilt sigma the hand-eye chain errors were 1.5–3×
  // Table 35's. The model is now calibrated to Table 35, see robot_error_model.h.)
  EXPECT_GT(Median(pos_max), 0.5);
  EXPECT_LT(Median(pos_max), 1.5);
  EXPECT_GT(Median(rot_max), 0.35);
  EXPECT_LT(Median(rot_max), 0.9);
}

TEST(RobotErrorModel, ErrorFieldIsSmoothAndNearlyLinear) {
  for (const ErrorFieldStats& s : FieldsOfTwentyRobots(RobotErrorOptions{})) {
    // A linear field over 10 points changes by range / 9 between neighbours.
    EXPECT_LT(s.max_neighbour_position_step_mm, 0.3 * s.position_range_mm);
    EXPECT_LT(s.max_neighbour_rotation_step_deg, 0.3 * s.rotation_range_deg);
    EXPECT_LT(s.max_neighbour_position_step_mm, 0.1);
    EXPECT_LT(s.max_neighbour_rotation_step_deg, 0.25);
    EXPECT_LT(s.position_nonlinearity, 0.25);
    EXPECT_LT(s.rotation_nonlinearity, 0.3);
  }
}

TEST(RobotErrorModel, ConstantOrientationGridShowsTheThesisPattern) {
  // Table 36: at constant commanded orientation alpha and beta vary by 0.5–0.75°, gamma by only
  // 0.10°. With the tilt fixed in link 5 and q6 following q1, the vertical component of the
  // rotation error stays nearly constant.
  for (const ErrorFieldStats& s : FieldsOfTwentyRobots(RobotErrorOptions{})) {
    const double horizontal =
        std::max(s.rotation_component_deg[0].range, s.rotation_component_deg[1].range);
    EXPECT_LT(s.rotation_component_deg[2].range, 0.1 * horizontal + 0.02);
  }
}

TEST(RobotErrorModel, PerfectRobotHasNoError) {
  RobotErrorOptions o;
  o.perfect = true;
  const ErrorFieldStats s = MeasureErrorField(RobotErrorModel(o, 3), GridOfFlangePoses(), 10, 10);
  EXPECT_LT(s.position_error_mm.max, 1e-9);
  EXPECT_LT(s.rotation_error_deg.max, 1e-9);
}

TEST(RobotErrorModel, WristAxisTiltRotatesWithoutMovingTheFlangeOrigin) {
  const RobotErrorModel model(Only(&RobotErrorOptions::wrist_axis_tilt_sigma_deg, 1.0), 4);
  const ErrorFieldStats s = MeasureErrorField(model, GridOfFlangePoses(), 10, 10);
  EXPECT_LT(s.position_error_mm.max, 1e-9);
  EXPECT_NEAR(s.rotation_error_deg.mean, DegFromRad(model.wrist_axis_tilt().norm()), 1e-9);
  EXPECT_GT(s.rotation_error_deg.mean, 0.05);
}

TEST(RobotErrorModel, GravityTorqueIsMinusGradientOfPotentialEnergy) {
  const RobotErrorModel model(RobotErrorOptions{}, 1);
  const robot::Ur10Kinematics& kin = model.nominal();
  auto potential = [&](const robot::JointVector& q) {
    const auto f = kin.LinkFrames(q);
    double v = 0.0;
    for (int i = 1; i <= 6; ++i) {
      v += kUr10LinkMassKg[i - 1] * 9.81 * 0.5 *
           (f[i - 1].translation().z() + f[i].translation().z());
    }
    v += model.options().payload_kg * 9.81 *
         (f[6] * Eigen::Vector3d(0, 0, MFromMm(model.options().payload_com_mm))).z();
    return v;
  };
  const robot::JointVector q{0.3, -0.7, 1.1, -1.9, -1.4, 0.2};
  const robot::JointVector torque = model.GravityTorqueNm(q);
  for (int i = 0; i < robot::kJointCount; ++i) {
    robot::JointVector qp = q, qm = q;
    qp[i] += 1e-6;
    qm[i] -= 1e-6;
    EXPECT_NEAR(torque[i], -(potential(qp) - potential(qm)) / 2e-6, 1e-4) << "joint " << i;
  }
  // Arm stretched horizontally: joint 2 carries the whole arm, tens of Nm.
  EXPECT_GT(std::abs(model.GravityTorqueNm({0, 0, 0, 0, 0, 0})[1]), 100.0);
}

TEST(RobotErrorModel, ElasticityAloneMakesTheArmSagSlightly) {
  const RobotErrorModel model(Only(&RobotErrorOptions::joint_elasticity_deg_per_nm,
                                   RobotErrorOptions{}.joint_elasticity_deg_per_nm),
                              1);
  // Arm stretched horizontally along -x, tool pointing down: the flange sinks.
  const robot::JointVector q{0.0, 0.0, 0.0, -kPi / 2, 0.0, 0.0};
  const Pose reported = model.ReportedBaseFromFlange(q);
  const Pose truth = model.TrueBaseFromFlange(q);
  const double dz_mm = MmFromM(truth.translation().z() - reported.translation().z());
  std::printf("elastic sag of the stretched arm: %.3f mm\n", dz_mm);
  EXPECT_LT(dz_mm, -0.05);
  EXPECT_GT(dz_mm, -0.5);
  // On the thesis grid elasticity is a few per cent of the total error (Table 3: 3-8 %).
  const ErrorFieldStats s = MeasureErrorField(model, GridOfFlangePoses(), 10, 10);
  std::printf("elasticity on the grid: mean %.3f max %.3f mm\n", s.position_error_mm.mean,
              s.position_error_mm.max);
  const ErrorFieldStats all =
      MeasureErrorField(RobotErrorModel(RobotErrorOptions{}, 1), GridOfFlangePoses(), 10, 10);
  const double share = s.position_error_mm.mean / all.position_error_mm.mean;
  std::printf("elasticity share of the mean position error (seed 1): %.1f %%\n", 100 * share);
  EXPECT_GT(s.position_error_mm.max, 0.02);
  EXPECT_LT(s.position_error_mm.max, 0.1);
  EXPECT_LT(share, 0.15);
}

TEST(RobotErrorModel, DeterministicForASeed) {
  const RobotErrorModel a(RobotErrorOptions{}, 42);
  const RobotErrorModel b(RobotErrorOptions{}, 42);
  const RobotErrorModel c(RobotErrorOptions{}, 43);
  const robot::JointVector q = HomeJoints();
  EXPECT_TRUE(a.TrueBaseFromFlange(q).matrix() == b.TrueBaseFromFlange(q).matrix());
  EXPECT_FALSE(a.TrueBaseFromFlange(q).IsApprox(c.TrueBaseFromFlange(q), 1e-7, 1e-7));
  EXPECT_EQ(a.true_dh().a, b.true_dh().a);
}

TEST(RobotErrorModelBadInput, EveryBadFieldIsNamed) {
  RobotErrorOptions o;
  o.link_length_sigma_mm = -0.1;
  o.wrist_axis_tilt_sigma_deg = std::nan("");
  o.payload_kg = 12.0;
  o.max_speed_m_s = 0.0;
  o.vibration_decay_s = -1.0;
  const auto problems = o.Validate();
  ASSERT_EQ(problems.size(), 5u);
  EXPECT_NE(problems[0].find("link_length_sigma_mm"), std::string::npos);
  EXPECT_NE(problems[1].find("wrist_axis_tilt_sigma_deg"), std::string::npos);
  EXPECT_NE(problems[2].find("payload_kg"), std::string::npos);
  EXPECT_NE(problems[3].find("max_speed_m_s"), std::string::npos);
  EXPECT_NE(problems[4].find("vibration_decay_s"), std::string::npos);
  // The constructor's message carries every problem, in order (ThrowIfProblems).
  try {
    RobotErrorModel(o, 1);
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    std::string expected = "RobotErrorOptions: " + problems[0];
    for (std::size_t i = 1; i < problems.size(); ++i) expected += "; " + problems[i];
    EXPECT_EQ(std::string(e.what()), expected);
  }
  EXPECT_TRUE(RobotErrorOptions{}.Validate().empty());
}

}  // namespace
}  // namespace waymark::sim
