# SPDX-License-Identifier: GPL-3.0-or-later
# engine/mapping: marker-to-object maps (thesis 4.2, 5.6): per-view means and the Eq. 51–52
# relations, the joint Ceres estimate of every relation, supervision proposals per view, and the
# object pose from any subset of the markers (Eq. 53) with its consistency check. Every *.cc is
# part of the module and every *_test.cc a unit test.
file(GLOB WAYMARK_MAPPING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER WAYMARK_MAPPING_SOURCES EXCLUDE REGEX "_test\\.cc$")
file(GLOB WAYMARK_MAPPING_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
waymark_add_module(NAME mapping
  SOURCES ${WAYMARK_MAPPING_SOURCES}
  PUBLIC_DEPS waymark::markers waymark::detection
  PRIVATE_DEPS Ceres::ceres)
# Unit tests: synthetic observations, and one test on simulator renders (tests may use sim; the
# module may not).
waymark_add_gtest(NAME mapping_test SOURCES ${WAYMARK_MAPPING_TESTS}
  DEPS waymark::mapping waymark::sim)
