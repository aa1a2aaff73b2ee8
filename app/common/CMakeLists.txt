# SPDX-License-Identifier: GPL-3.0-or-later
# Helpers shared by both executables (no Qt): locating resources, the demo workstation (its
# summary read from the demo scenario) and the one place where the demo cell's devices are built.
add_library(waymark_app_common STATIC resources.cc demo_workstation.cc demo_devices.cc)
target_include_directories(waymark_app_common PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(waymark_app_common PRIVATE
  WAYMARK_SOURCE_RESOURCES_DIR="${PROJECT_SOURCE_DIR}/resources"
  WAYMARK_INSTALL_RESOURCES_SUBDIR="${CMAKE_INSTALL_DATADIR}/waymark")
target_link_libraries(waymark_app_common PUBLIC waymark::core waymark::geometry waymark::camera
                      waymark::cad PRIVATE waymark::sim nlohmann_json::nlohmann_json)
waymark_set_warnings(waymark_app_common)
waymark_add_gtest(NAME app_common_test SOURCES demo_workstation_test.cc
                  DEPS waymark_app_common)
