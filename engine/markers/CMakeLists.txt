# SPDX-License-Identifier: GPL-3.0-or-later
# engine/markers: detectors of the 3D markers (ARTM-M/B, QRCM, FPM, AprilTag and ArUco
# baselines), stereo marker poses and marker sheets. Every *.cc is part of the module and every
# *_test.cc a unit test, so detectors can be added without editing this list.
file(GLOB WAYMARK_MARKERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER WAYMARK_MARKERS_SOURCES EXCLUDE REGEX "_test\\.cc$")
file(GLOB WAYMARK_MARKERS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
waymark_add_module(NAME markers
  SOURCES ${WAYMARK_MARKERS_SOURCES}
  PUBLIC_DEPS waymark::camera waymark::pattern
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_calib3d)
waymark_add_gtest(NAME markers_test SOURCES ${WAYMARK_MARKERS_TESTS} DEPS waymark::markers)
# Baseline detectors: OpenCV ArUco and AprilTag 3 (libapriltag).
target_link_libraries(waymark_markers PRIVATE opencv_aruco PkgConfig::APRILTAG)
# QRCM: QR decoding with ZBar (Debian's OpenCV objdetect has no QUIRC decoder).
pkg_check_modules(ZBAR REQUIRED IMPORTED_TARGET zbar)
target_link_libraries(waymark_markers PRIVATE PkgConfig::ZBAR)
