# SPDX-License-Identifier: GPL-3.0-or-later
# Integration tests on the simulator: engine modules against rendered images and ground truth.
waymark_add_gtest(NAME plate_detection_sim_test
  SOURCES plate_detection_sim_test.cc
  DEPS waymark::calibration waymark::sim
  LABELS integration TIMEOUT 600)
waymark_add_gtest(NAME hand_eye_session_sim_test
  SOURCES hand_eye_session_sim_test.cc
  DEPS waymark::workflows waymark::sim waymark_experiments opencv_core opencv_imgcodecs
  LABELS integration TIMEOUT 900)
waymark_add_gtest(NAME marker_detection_sim_test
  SOURCES fpm_detection_sim_test.cc baseline_markers_sim_test.cc
  DEPS waymark::markers waymark::sim
  LABELS integration TIMEOUT 600)
waymark_add_gtest(NAME marker_sim_test
  SOURCES marker_sim_test.cc
  DEPS waymark::markers waymark::sim
  LABELS integration TIMEOUT 600)
# Scenario kinds apriltag / aruco / qrcm rendered by the camera pair and read by MakeDetector.
waymark_add_gtest(NAME marker_scenario_sim_test
  SOURCES marker_scenario_sim_test.cc
  DEPS waymark::markers waymark::sim
  LABELS integration TIMEOUT 600)
waymark_add_gtest(NAME plate_boards_sim_test
  SOURCES plate_boards_sim_test.cc
  DEPS waymark::calibration waymark::sim
  LABELS integration TIMEOUT 600)
waymark_add_gtest(NAME stereo_accuracy_experiment_test
  SOURCES stereo_accuracy_experiment_test.cc
  DEPS waymark_experiments nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 600)
waymark_add_gtest(NAME handeye_experiment_test
  SOURCES handeye_experiment_test.cc
  DEPS waymark_experiments nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 300)
