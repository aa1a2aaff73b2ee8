# SPDX-License-Identifier: GPL-3.0-or-later
# Qt6 widgets: image views with overlays, view3d/ (VTK host), wizard pages, job panel, history
# browser, charts. They reach the engine through workflows/ sessions and value types only.
set(CMAKE_AUTOMOC ON)
add_library(waymark_widgets STATIC about_dialog.cc about_dialog.h)
add_library(waymark::widgets ALIAS waymark_widgets)
target_include_directories(waymark_widgets PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(waymark_widgets PUBLIC Qt6::Widgets PRIVATE waymark::core)
waymark_set_warnings(waymark_widgets)
