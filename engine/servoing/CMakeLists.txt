# SPDX-License-Identifier: GPL-3.0-or-later
# engine/servoing: the extended visual servoing (thesis 4.5.2–4.5.3): PBVS to an offset (Eq.
# 88–92), the approach over support points, the target extrapolation (Eq. 93–95, robust, learned)
# and the live observer (cameras -> markers -> map). Every *.cc is part of the module and every
# *_test.cc a unit test.
file(GLOB WAYMARK_SERVOING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER WAYMARK_SERVOING_SOURCES EXCLUDE REGEX "_test\\.cc$")
file(GLOB WAYMARK_SERVOING_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
waymark_add_module(NAME servoing
  SOURCES ${WAYMARK_SERVOING_SOURCES}
  PUBLIC_DEPS waymark::mapping waymark::robot
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# Unit tests drive the simulated robot (tests may use sim; the module may not).
if(WAYMARK_SERVOING_TESTS)
  waymark_add_gtest(NAME servoing_test SOURCES ${WAYMARK_SERVOING_TESTS}
    DEPS waymark::servoing waymark::sim)
endif()
