# SPDX-License-Identifier: GPL-3.0-or-later
# engine/sim: the digital twin (scene, renderer, simulated robot and platform, simulated camera
# pair, ground truth). Every *.cc here is part of the module and every *_test.cc a unit test,
# so files can be added without editing this list.
file(GLOB WAYMARK_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER WAYMARK_SIM_SOURCES EXCLUDE REGEX "_test\\.cc$")
file(GLOB WAYMARK_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
waymark_add_module(NAME sim
  SOURCES ${WAYMARK_SIM_SOURCES}
  PUBLIC_DEPS waymark::camera waymark::robot waymark::pattern waymark::cad
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs)
waymark_add_gtest(NAME sim_test SOURCES ${WAYMARK_SIM_TESTS} DEPS waymark::sim TIMEOUT 600)
if(TARGET sim_test)  # tests are not built with BUILD_TESTING=OFF
  # Tests compare generated files with the checked-in ones; __FILE__ can be relative under ccache.
  target_compile_definitions(sim_test PRIVATE WAYMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
