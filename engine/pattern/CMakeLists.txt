# SPDX-License-Identifier: GPL-3.0-or-later
# engine/pattern: vector definitions of everything printed (calibration plates, markers, test
# targets), below the simulator, the calibration and the marker detectors so that all of them
# use one geometry. Every *.cc is part of the module and every *_test.cc a unit test.
file(GLOB WAYMARK_PATTERN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER WAYMARK_PATTERN_SOURCES EXCLUDE REGEX "_test\\.cc$")
file(GLOB WAYMARK_PATTERN_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
waymark_add_module(NAME pattern
  SOURCES ${WAYMARK_PATTERN_SOURCES}
  PUBLIC_DEPS waymark::core Eigen3::Eigen
  PRIVATE_DEPS opencv_core opencv_aruco)
waymark_add_gtest(NAME pattern_test SOURCES ${WAYMARK_PATTERN_TESTS} DEPS waymark::pattern)
target_link_libraries(waymark_pattern PRIVATE opencv_core opencv_objdetect)
# AprilTag: the tag36h11 bit table of libapriltag (baseline_markers.cc), so the simulator renders
# what the AprilTag detector (engine/markers) decodes.
target_link_libraries(waymark_pattern PRIVATE PkgConfig::APRILTAG)
