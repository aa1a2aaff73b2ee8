# SPDX-License-Identifier: GPL-3.0-or-later
# engine/cad: CAD meshes (loading through assimp, ray hits, the demo part), shared by the
# simulator, object detection and the GUI.
waymark_add_module(NAME cad
  SOURCES mesh.cc
  PUBLIC_DEPS waymark::geometry
  PRIVATE_DEPS assimp::assimp)
waymark_add_gtest(NAME cad_test SOURCES mesh_test.cc DEPS waymark::cad)
if(TARGET cad_test)  # tests are not built with BUILD_TESTING=OFF
  # The test reads resources/ from the source tree; __FILE__ can be relative under ccache.
  target_compile_definitions(cad_test PRIVATE WAYMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
