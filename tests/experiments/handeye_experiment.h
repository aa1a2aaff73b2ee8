// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Experiment `handeye` (thesis 5.7.2): the automatic hand-eye calibration on the simulator with
// a perfect and with the default (erroneous) robot, for several pose counts. Reports the thesis's
// Table 34 (X = flange_from_camera) and Table 35 (chain errors, Eq. 87) figures, and what the
// thesis could not measure: the true error of X against ground truth.

#include <string>
#include <vector>

namespace waymark::experiments {

struct HandEyeExperimentOptions {
  std::vector<int> pose_counts = {10, 20, 60};
  std::vector<bool> perfect_robot = {true, false};
  int width_px = 2560;
  int height_px = 2048;
  std::uint64_t seed = 1;
};

struct ExperimentReport {
  std::string json;      // rows of the table, mm and degrees
  std::string markdown;  // the same table for the terminal
};

ExperimentReport RunHandEyeExperiment(const HandEyeExperimentOptions& options);

}  // namespace waymark::experiments
