# SPDX-License-Identifier: GPL-3.0-or-later
# engine/cad: CAD meshes (loading through assimp, ray hits, the demo part) and CAD models (STEP
# through Open CASCADE, checks, fingerprint, circular holes), shared by the simulator, object
# detection and the GUI.
# Open CASCADE (Debian 12: libocct-*-dev, 7.6) stays private: only step_import.cc includes it.
# Only the modelling and data-exchange toolkits are linked, none of the visualisation ones
# (TKService/TKOpenGl bring X11 and OpenGL).
find_package(OpenCASCADE REQUIRED CONFIG)
waymark_add_module(NAME cad
  SOURCES mesh.cc cad_model.cc step_import.cc
  PUBLIC_DEPS waymark::geometry
  PRIVATE_DEPS assimp::assimp TKSTEP TKXSBase TKMesh TKTopAlgo TKBRep TKMath TKernel)
target_include_directories(waymark_cad SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
waymark_add_gtest(NAME cad_test SOURCES mesh_test.cc cad_model_test.cc step_test_util.cc
  DEPS waymark::cad)
if(TARGET cad_test)  # tests are not built with BUILD_TESTING=OFF
  # The test reads resources/ from the source tree; __FILE__ can be relative under ccache.
  target_compile_definitions(cad_test PRIVATE WAYMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The test writes its STEP parts with OCCT's modelling algorithms (step_test_util.cc).
  target_include_directories(cad_test SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
  target_link_libraries(cad_test PRIVATE TKSTEP TKXSBase TKPrim TKBO TKFillet TKTopAlgo TKBRep
                        TKG3d TKMath TKernel)
endif()
