# SPDX-License-Identifier: GPL-3.0-or-later
# view3d: the 3D cell view. The only place in the project that includes or links VTK (the
# explicit component list of cmake/WaymarkDependencies.cmake, never VTK's Qt5 modules).
add_library(waymark_view3d STATIC
  scene_snapshots.h
  scene_adapter.h scene_adapter.cc scene_adapters.h
  table_adapter.cc robot_adapter.cc frustum_adapter.cc marker_adapter.cc part_adapter.cc
  tcp_path_adapter.cc frames_adapter.cc
  cell_scene.h cell_scene.cc
  view3d_widget.h view3d_widget.cc)
add_library(waymark::view3d ALIAS waymark_view3d)
set_target_properties(waymark_view3d PROPERTIES AUTOMOC ON)
target_include_directories(waymark_view3d PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(waymark_view3d
  PUBLIC Qt6::Widgets Qt6::OpenGL Qt6::OpenGLWidgets waymark::geometry
  PRIVATE waymark::core ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS waymark_view3d MODULES ${VTK_LIBRARIES})
waymark_set_warnings(waymark_view3d)
