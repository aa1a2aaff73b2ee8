# SPDX-License-Identifier: GPL-3.0-or-later
# GUI tests (QtTest) on a real X server: Qt's offscreen platform cannot host QOpenGLWidget, and
# Debian's VTK renders only through X. run-with-display starts Xvfb when no DISPLAY is set.
set(CMAKE_AUTOMOC ON)

# waymark_add_gui_test(NAME name SOURCES ... DEPS ... [LABELS ...] [ENVIRONMENT ...])
function(waymark_add_gui_test)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;LABELS;ENVIRONMENT" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE Qt6::Test ${ARG_DEPS})
  waymark_set_warnings(${ARG_NAME})
  add_test(NAME gui.${ARG_NAME}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-with-display $<TARGET_FILE:${ARG_NAME}>)
  set_tests_properties(gui.${ARG_NAME} PROPERTIES
    LABELS "gui;${ARG_LABELS}" TIMEOUT 300
    ENVIRONMENT "QT_QPA_PLATFORM=xcb;WAYMARK_ARTIFACTS_DIR=${PROJECT_BINARY_DIR}/artifacts;${ARG_ENVIRONMENT}")
endfunction()

waymark_add_gui_test(NAME main_window_test SOURCES main_window_test.cc gui_test_support.h
                     DEPS waymark_gui)
waymark_add_gui_test(NAME view3d_test SOURCES view3d_test.cc gui_test_support.h DEPS waymark_gui)
waymark_add_gui_test(NAME camera_view_test SOURCES camera_view_test.cc gui_test_support.h
                     DEPS waymark_gui)
waymark_add_gui_test(NAME translation_test SOURCES translation_test.cc gui_test_support.h
                     DEPS waymark_gui)
# Measured targets of issue 8 (3D view fps, 5 MP camera view); logs "MEASURED ..." lines.
waymark_add_gui_test(NAME gui_performance_test SOURCES gui_performance_test.cc
                     gui_test_support.h DEPS waymark_gui LABELS perf)
# The 3D view again at device pixel ratio 2 (HiDPI): VTK must render at device resolution.
add_test(NAME gui.view3d_test_hidpi
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-with-display $<TARGET_FILE:view3d_test>)
set_tests_properties(gui.view3d_test_hidpi PROPERTIES
  LABELS "gui" TIMEOUT 300
  ENVIRONMENT "QT_QPA_PLATFORM=xcb;QT_SCALE_FACTOR=2;WAYMARK_ARTIFACTS_DIR=${PROJECT_BINARY_DIR}/artifacts")

# No widgets/ or app/gui/ file includes engine/sim or engine/store/sqlite_store.h: the demo
# cell's devices are built in app/common/demo_devices.cc only (issue 12). The self-test plants
# violations in a scratch tree and expects the check to find them.
add_test(NAME gui.no_sim_or_sqlite_includes
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_gui_includes.cmake)
add_test(NAME gui.no_sim_or_sqlite_includes_self_test
         COMMAND ${CMAKE_COMMAND} -DSELF_TEST=ON
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/include_check_self_test
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_gui_includes.cmake)
set_tests_properties(gui.no_sim_or_sqlite_includes gui.no_sim_or_sqlite_includes_self_test
                     PROPERTIES LABELS "gui;unit")

# What the demo renders, what it describes and what its 3D view shows agree (one layout source:
# resources/demo/scenario.json). A GoogleTest: it renders and detects, no display needed.
waymark_add_gtest(NAME demo_layout_test SOURCES demo_layout_test.cc
                  DEPS waymark_gui waymark_app_common waymark::sim waymark::markers TIMEOUT 600)
