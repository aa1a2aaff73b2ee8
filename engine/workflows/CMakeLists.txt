# SPDX-License-Identifier: GPL-3.0-or-later
# engine/workflows: the sessions the GUI and the CLI drive (calibration, hand-eye, maps, jobs),
# fully testable without Qt.
waymark_add_module(NAME workflows
  SOURCES hand_eye_poses.cc hand_eye_session.cc verdict.cc
          stereo_calibration_session.cc
  PUBLIC_DEPS waymark::calibration waymark::robot
              waymark::store
  PRIVATE_DEPS opencv_core opencv_imgcodecs opencv_calib3d opencv_aruco)
waymark_add_gtest(NAME workflows_test
  SOURCES hand_eye_poses_test.cc verdict_test.cc
  DEPS waymark::workflows)
# StereoCalibrationSession on small simulator-rendered views.
waymark_add_gtest(NAME stereo_calibration_session_test
  SOURCES stereo_calibration_session_test.cc
  DEPS waymark::workflows waymark::sim waymark::store opencv_core)
# Simulated capture directories (sim_capture.h): the stereo planner and the simulated devices.
target_sources(waymark_workflows PRIVATE sim_capture.cc)
target_link_libraries(waymark_workflows PUBLIC waymark::sim)
if(TARGET workflows_test)
  target_sources(workflows_test PRIVATE sim_capture_test.cc)
endif()
