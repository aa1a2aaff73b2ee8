# SPDX-License-Identifier: GPL-3.0-or-later
# engine/pattern: vector definitions of everything printed (calibration plates, markers, test
# targets), below the simulator, the calibration and the marker detectors so that all of them
# use one geometry.
waymark_add_module(NAME pattern
  SOURCES planar_pattern.cc
  PUBLIC_DEPS waymark::core Eigen3::Eigen)
waymark_add_gtest(NAME pattern_test SOURCES planar_pattern_test.cc DEPS waymark::pattern)
