// SPDX-License-Identifier: GPL-3.0-or-later
// The hand-eye experiment at small size (projected marks, few poses, 3 × 3 or 4 × 4 grid): the
// drift study (thesis 5.7.3, Table 36) against ground truth, and its bad options.

#include "tests/experiments/handeye_experiment.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace waymark::experiments {
namespace {

HandEyeExperimentOptions Small(bool perfect, int grid) {
  HandEyeExperimentOptions o;
  o.study = HandEyeStudy::kDrift;
  o.images = ObservationMode::kProjected;
  o.perfect_robot = {perfect};
  o.seeds = {2};
  o.width_px = 2560;  // full resolution: projected marks cost nothing to "render"
  o.height_px = 2048;
  o.drift_calibration_poses = 10;
  o.drift_rows = grid;
  o.drift_cols = grid;
  return o;
}

const char* kKeys[6] = {"x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg"};

TEST(HandEyeExperimentDrift, PerfectRobotSeesTheStaticPlateInOnePlace) {
  const ExperimentReport report = RunHandEyeExperiment(Small(true, 3));
  const nlohmann::json j = nlohmann::json::parse(report.json);
  const nlohmann::json& row = j.at("drift").at(0);
  ASSERT_EQ(row.at("calibration_status"), "ok") << report.markdown;
  EXPECT_EQ(row.at("grid").at("points_used"), 9);
  EXPECT_NE(std::string(row.at("observed_object")).find("calibration plate"), std::string::npos);
  EXPECT_NE(report.markdown.find("Observed object: the calibration plate"), std::string::npos);
  // Plate pose noise at 0.05 px: stereo depth 0.05 mm per mark (450 mm, 114 mm baseline,
  // 2500 px focal length), so the plate's tilt (alpha, beta) scatters by about 0.02° and its
  // position by about 0.01 mm; nine samples span about three sigma. The hand-eye from 10 poses
  // adds a constant offset of a few 0.01 mm. Bounds: 0.1 mm and 0.1°.
  for (int k = 0; k < 6; ++k) {
    const double bound = 0.1;
    EXPECT_LT(double(row.at("measured").at(kKeys[k]).at("range")), bound) << kKeys[k];
    EXPECT_LT(std::abs(double(row.at("mean_minus_truth_mm_deg").at(k))), bound) << kKeys[k];
    // Without robot errors the robot's share is zero.
    EXPECT_LT(double(row.at("robot_share").at(kKeys[k]).at("range")), 1e-6) << kKeys[k];
  }
}

TEST(HandEyeExperimentDrift, DefaultRobotDriftsNearlyLinearly) {
  const ExperimentReport report = RunHandEyeExperiment(Small(false, 4));
  const nlohmann::json j = nlohmann::json::parse(report.json);
  const nlohmann::json& row = j.at("drift").at(0);
  ASSERT_EQ(row.at("calibration_status"), "ok") << report.markdown;
  EXPECT_EQ(row.at("grid").at("points_used"), 16);
  // The robot's error moves the static plate in the base frame by tenths of a millimetre over a
  // 60 mm grid (seed 2; about 2 mm over the thesis-size grid), far above the 0.01 mm noise.
  double largest = 0.0;
  for (int k = 0; k < 3; ++k) {
    largest = std::max(largest, double(row.at("robot_share").at(kKeys[k]).at("range")));
  }
  EXPECT_GT(largest, 0.1);
  // Near-linear (thesis 5.7.3): an affine fit over the grid leaves a small part of the range.
  // The robot's share is noise-free, so this is the model's own linearity.
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(double(row.at("robot_share").at(kKeys[k]).at("nonlinearity")), 0.25) << kKeys[k];
  }
}

TEST(HandEyeExperimentBadInput, EveryBadOptionIsNamed) {
  HandEyeExperimentOptions o;
  o.drift_rows = 1;
  o.seeds = {};
  o.drift_spacing_m = 0.0;
  try {
    RunHandEyeExperiment(o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("drift_rows"), std::string::npos) << m;
    EXPECT_NE(m.find("seeds"), std::string::npos) << m;
    EXPECT_NE(m.find("drift_spacing_m"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace waymark::experiments
