# SPDX-License-Identifier: GPL-3.0-or-later
# waymark-cli: every engine capability reachable headless. A subcommand is one file in
# commands/ that registers itself; adding a command means adding a file.
file(GLOB WAYMARK_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cc)
add_executable(waymark-cli main.cc command.cc args.cc cli_output.cc ${WAYMARK_CLI_COMMANDS})
target_link_libraries(waymark-cli PRIVATE waymark_app_common waymark::core waymark::geometry)
waymark_set_warnings(waymark-cli)
install(TARGETS waymark-cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
waymark_add_gtest(NAME cli_args_test SOURCES args.cc args_test.cc DEPS waymark::core)
target_link_libraries(waymark-cli PRIVATE waymark::store nlohmann_json::nlohmann_json)
target_link_libraries(waymark-cli PRIVATE waymark::sim opencv_core opencv_imgcodecs)
target_link_libraries(waymark-cli PRIVATE waymark_experiments)
target_link_libraries(waymark-cli PRIVATE waymark::markers waymark::calibration)
target_link_libraries(waymark-cli PRIVATE waymark::calibration waymark::workflows nlohmann_json::nlohmann_json)
target_link_libraries(waymark-cli PRIVATE waymark::detection waymark::cad)
