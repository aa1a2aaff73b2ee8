# SPDX-License-Identifier: GPL-3.0-or-later
# engine/workflows: the sessions the GUI and the CLI drive (calibration, hand-eye, maps, jobs),
# fully testable without Qt.
waymark_add_module(NAME workflows
  SOURCES hand_eye_poses.cc hand_eye_session.cc verdict.cc
          hand_eye_store.cc stereo_calibration_session.cc sim_capture.cc map_build_session.cc
          map_store.cc
  PUBLIC_DEPS waymark::calibration waymark::robot waymark::store waymark::sim waymark::mapping
              waymark::detection waymark::markers
  PRIVATE_DEPS opencv_core opencv_imgcodecs opencv_calib3d opencv_aruco)
# The simulated set-up chain (stereo, hand-eye, map, pick/place) the headless demo runs.
target_sources(waymark_workflows PRIVATE setup_chain.cc)
waymark_add_gtest(NAME workflows_test
  SOURCES hand_eye_poses_test.cc verdict_test.cc
          hand_eye_session_test.cc hand_eye_kinematics_test.cc sim_capture_test.cc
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
# MapBuildSession on small simulator renders (the demo part and FPM markers 5-8) and on
# synthetic observations; its own target so it does not slow workflows_test.
waymark_add_gtest(NAME map_build_session_test
  SOURCES map_build_session_test.cc
  DEPS waymark::workflows waymark::sim waymark::mapping)

# Maps into the store and back (issue 14: map_store.h); the tests build results with
# mapping::BuildMap on synthetic observations (engine/mapping/mapping_test_util.h).
waymark_add_gtest(NAME map_store_test
  SOURCES map_store_test.cc
  DEPS waymark::workflows waymark::mapping waymark::store)
