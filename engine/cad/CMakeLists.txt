# SPDX-License-Identifier: GPL-3.0-or-later
# engine/cad: CAD meshes (loading through assimp, ray hits, the demo part), shared by the
# simulator, object detection and the GUI.
waymark_add_module(NAME cad
  SOURCES mesh.cc
  PUBLIC_DEPS waymark::geometry
  PRIVATE_DEPS assimp::assimp)
waymark_add_gtest(NAME cad_test SOURCES mesh_test.cc DEPS waymark::cad)
