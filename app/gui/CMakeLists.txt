# SPDX-License-Identifier: GPL-3.0-or-later
# waymark: the Qt6 desktop application. MainWindow only wires widgets to engine sessions.
set(CMAKE_AUTOMOC ON)
add_library(waymark_gui STATIC main_window.cc main_window.h demo_cell_scene.cc demo_cell_scene.h)
target_include_directories(waymark_gui PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(waymark_gui PUBLIC Qt6::Widgets waymark::widgets waymark_app_common
                      waymark::core waymark::geometry waymark::robot waymark::cad waymark::pattern)
waymark_set_warnings(waymark_gui)

add_executable(waymark main.cc)
target_link_libraries(waymark PRIVATE waymark_gui)
waymark_set_warnings(waymark)
install(TARGETS waymark RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
