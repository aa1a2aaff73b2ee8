# SPDX-License-Identifier: GPL-3.0-or-later
waymark_add_module(NAME calibration
  SOURCES camera_calibration.cc calibration_io.cc calibration_quality.cc hand_eye.cc plate.cc
          plate_detection.cc plate_description.cc board_detection.cc capture.cc
          stereo_perspective.cc kinematic_identification.cc
  PUBLIC_DEPS waymark::camera waymark::robot
  PRIVATE_DEPS Ceres::ceres opencv_core opencv_imgproc opencv_calib3d nlohmann_json::nlohmann_json)
# Chessboard and ChArUco boards (plate_description.cc, board_detection.cc).
target_link_libraries(waymark_calibration PRIVATE waymark::pattern opencv_aruco opencv_imgcodecs)
waymark_add_gtest(NAME calibration_test
  SOURCES camera_calibration_test.cc calibration_io_test.cc calibration_quality_test.cc
          hand_eye_test.cc plate_test.cc plate_detection_test.cc plate_description_test.cc
          capture_test.cc kinematic_identification_test.cc
  DEPS waymark::calibration waymark::sim opencv_core)
if(TARGET calibration_test)  # tests are not built with BUILD_TESTING=OFF
  target_compile_definitions(calibration_test PRIVATE
    WAYMARK_TEST_RESOURCES="${PROJECT_SOURCE_DIR}/resources")
endif()
