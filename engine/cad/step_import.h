// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/cad internal: STEP files through Open CASCADE (OCCT), tessellated with a chordal and an
// angular tolerance. Only step_import.cc includes OCCT headers; cad_model.cc (ImportCadModel)
// welds, checks and names the result. Not for other modules (include cad_model.h).
//
// Units: the shape is transferred in OCCT's session unit (millimetres, set explicitly) and the
// triangles are returned in metres. The file's own unit is reported for messages.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/cad/mesh.h"

namespace waymark::cad::detail {

struct StepTriangles {
  std::vector<Eigen::Vector3d> vertices;  // metres, one copy per face (not welded)
  std::vector<Triangle> triangles;        // outward winding (reversed faces flipped)
  std::string file_unit;                  // the unit the file states, "MILLIMETRE", "INCH", ...
  double metres_per_file_unit = 0.001;    // that unit in metres (0.001 when not recognised)
  int faces = 0;                          // faces of the shape
  int faces_without_triangulation = 0;    // faces BRepMesh could not tessellate
  double shape_extent_m = 0.0;            // largest extent of the shape's bounding box, metres
  bool too_large_to_mesh = false;  // shape_extent_m > max_extent_m: not tessellated (no triangles)
};

// Reads and tessellates a STEP file. Throws BadInput naming the file when OCCT cannot read it,
// finds no shape or no face in it, or the tessellation has more than max_triangles triangles.
// A shape larger than max_extent_m is not tessellated (at a fine tolerance, a part read 1000
// times too large takes minutes): too_large_to_mesh says so and the caller refuses it.
StepTriangles ReadStepTriangles(const std::filesystem::path& path, double chordal_tolerance_mm,
                                double angular_tolerance_deg, std::int64_t max_triangles,
                                double max_extent_m);

// Metres per unit for a STEP length unit name ("MILLIMETRE", "METRE", "INCH", "FOOT", "MICRON",
// ...); 0 when unknown.
double MetresPerStepUnit(const std::string& name);

}  // namespace waymark::cad::detail
