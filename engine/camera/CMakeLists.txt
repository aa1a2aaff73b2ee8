# SPDX-License-Identifier: GPL-3.0-or-later
waymark_add_module(NAME camera
  SOURCES camera_model.cc stereo_rig.cc image_io.cc
  PUBLIC_DEPS waymark::geometry
  PRIVATE_DEPS opencv_core opencv_imgcodecs)
waymark_add_gtest(NAME camera_test
  SOURCES camera_model_test.cc stereo_rig_test.cc image_io_test.cc
  DEPS waymark::camera)
