# SPDX-License-Identifier: GPL-3.0-or-later
# engine/workflows: the sessions the GUI and the CLI drive (calibration, hand-eye, maps, jobs),
# fully testable without Qt.
waymark_add_module(NAME workflows
  SOURCES hand_eye_poses.cc hand_eye_session.cc verdict.cc
          hand_eye_store.cc stereo_calibration_session.cc sim_capture.cc
  PUBLIC_DEPS waymark::calibration waymark::robot waymark::store waymark::sim
  PRIVATE_DEPS opencv_core opencv_imgcodecs opencv_calib3d opencv_aruco)
waymark_add_gtest(NAME workflows_test
  SOURCES hand_eye_poses_test.cc verdict_test.cc
          hand_eye_session_test.cc hand_eye_kinematics_test.cc sim_capture_test.cc
  DEPS waymark::workflows)
# StereoCalibrationSession on small simulator-rendered views.
waymark_add_gtest(NAME stereo_calibration_session_test
  SOURCES stereo_calibration_session_test.cc
  DEPS waymark::workflows waymark::sim waymark::store opencv_core)
