# SPDX-License-Identifier: GPL-3.0-or-later
# engine/detection: the object found from its CAD model (thesis 4.3): visible-contour projection,
# edge-based pose refinement, shape-based 3D matching (SBM: model views, search), and the stereo
# methods SBM-SOT, SBM-ECT and the joint stereo refinement. Every *.cc is part of the module and
# every *_test.cc a unit test, so stages can be added without editing this list.
file(GLOB WAYMARK_DETECTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER WAYMARK_DETECTION_SOURCES EXCLUDE REGEX "_test\\.cc$")
file(GLOB WAYMARK_DETECTION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
waymark_add_module(NAME detection
  SOURCES ${WAYMARK_DETECTION_SOURCES}
  PUBLIC_DEPS waymark::camera waymark::cad
  PRIVATE_DEPS opencv_core opencv_imgproc Ceres::ceres)
# Unit tests render their images with the simulator (tests may use sim; the module may not).
waymark_add_gtest(NAME detection_test SOURCES ${WAYMARK_DETECTION_TESTS}
  DEPS waymark::detection waymark::sim opencv_core opencv_imgproc)
if(TARGET detection_test)
  target_compile_definitions(detection_test PRIVATE WAYMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
