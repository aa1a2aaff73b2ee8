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
          hand_eye_session_test.cc sim_capture_test.cc
  DEPS waymark::workflows)
# StereoCalibrationSession on small simulator-rendered views.
waymark_add_gtest(NAME stereo_calibration_session_test
  SOURCES stereo_calibration_session_test.cc
  DEPS waymark::workflows waymark::sim waymark::store opencv_core)
# Jobs (issue 15): pick, place and pick-place through servoing::Approach, logged in the store; the
# simulated two-station cell they run in (also used by the CLI, the demo and the experiments).
target_sources(waymark_workflows PRIVATE job_session.cc sim_job_cell.cc sim_job.cc job_inputs.cc)
target_link_libraries(waymark_workflows PUBLIC waymark::servoing waymark::mapping waymark::markers)
waymark_add_gtest(NAME job_session_test SOURCES job_session_test.cc
  DEPS waymark::workflows waymark::sim waymark::store)
# Maps into the store and back (issue 14: map_store.h); the tests build results with
# mapping::BuildMap on synthetic observations (engine/mapping/mapping_test_util.h).
target_sources(waymark_workflows PRIVATE map_store.cc)
target_link_libraries(waymark_workflows PUBLIC waymark::mapping)
waymark_add_gtest(NAME map_store_test
  SOURCES map_store_test.cc
  DEPS waymark::workflows waymark::mapping waymark::store)
