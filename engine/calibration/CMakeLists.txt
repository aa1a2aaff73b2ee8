# SPDX-License-Identifier: GPL-3.0-or-later
waymark_add_module(NAME calibration
  SOURCES camera_calibration.cc
  PUBLIC_DEPS waymark::camera
  PRIVATE_DEPS Ceres::ceres opencv_core opencv_calib3d)
waymark_add_gtest(NAME calibration_test
  SOURCES camera_calibration_test.cc
  DEPS waymark::calibration)
