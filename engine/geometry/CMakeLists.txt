# SPDX-License-Identifier: GPL-3.0-or-later
waymark_add_module(NAME geometry
  SOURCES frame.cc pose.cc rotation.cc pose_stats.cc rigid_fit.cc statistics.cc line_fit.cc
  PUBLIC_DEPS waymark::core Eigen3::Eigen)
waymark_add_gtest(NAME geometry_test
  SOURCES frame_test.cc pose_test.cc rotation_test.cc pose_stats_test.cc rigid_fit_test.cc
          statistics_test.cc line_fit_test.cc
  DEPS waymark::geometry)
