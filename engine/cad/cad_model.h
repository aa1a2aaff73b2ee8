// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/cad: a CAD model as the technician brings it (thesis 4.3): the triangle mesh in the
// object frame (OCS), where it came from, its units, and the distinctive feature SBM-ECT
// triangulates (a circular hole: axis and radius, found from the geometry, confirmable by the
// user).
//
// Import: STL, OBJ and PLY through assimp; STEP (.step/.stp) through Open CASCADE, tessellated
// with a stated chordal tolerance. Units come from the file where it says (STEP always does),
// otherwise from CadImportOptions::metres_per_unit. A model whose largest extent is above 2 m or
// below 2 mm is refused with a message that suggests the unit; empty, non-manifold, degenerate or
// huge (over max_triangles) files are refused with a clear message (BadInput), never a crash.
//
// Frames and units: vertices in OCS, metres (the file's own origin and axes are the OCS).

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/cad/mesh.h"

namespace waymark::cad {

struct CadImportOptions {
  // Metres per file unit for formats that do not say (STL, OBJ, PLY); nullopt: millimetres,
  // the CAD default. Ignored for STEP, whose header states its unit.
  std::optional<double> metres_per_unit;
  double chordal_tolerance_mm = 0.01;      // STEP tessellation: max distance mesh <-> surface, mm
  double angular_tolerance_deg = 5.0;      // STEP tessellation: max angle between facet normals
  std::int64_t max_triangles = 2'000'000;  // larger models are refused
  double min_extent_m = 0.002;             // a part smaller than this is refused (unit hint)
  double max_extent_m = 2.0;               // a part larger than this is refused (unit hint)

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// A circular hole (or boss) of the part: the SBM-ECT feature (thesis 4.3.3).
struct HoleFeature {
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();  // centre of the hole's rim circle, OCS
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();     // unit axis, pointing out of the face
  double radius_m = 0.0;                               // rim radius (where the edge is seen)
  double depth_m = 0.0;                                // along -axis until it ends or exits
  double fit_rms_m = 0.0;                              // circle fit residual of the rim vertices
  bool confirmed = false;                              // the user confirmed it as the feature
};

struct CadModel {
  Mesh mesh;                       // OCS, metres
  std::string name;                // file stem, or the given name
  std::string source_path;         // the file it was imported from (empty for generated models)
  std::string format;              // "step", "stl", "obj", "ply", "generated"
  double metres_per_unit = 0.001;  // the unit the file was read in
  std::string fingerprint;         // MeshFingerprint(mesh): cache key of shape models
  std::vector<HoleFeature> holes;  // FindCircularHoles, largest rim first
  int feature_hole = -1;           // index into holes of the SBM-ECT feature; -1: none
};

// Imports a CAD file (format from the extension, case-insensitive), checks it (CheckMesh) and
// finds its circular holes. Throws BadInput naming the file and what is wrong; EnvironmentError
// (kFileSystem) when the file cannot be read.
CadModel ImportCadModel(const std::filesystem::path& path, const CadImportOptions& options = {});
// A CadModel of a mesh made in code (the demo part): checked, fingerprinted, holes found.
CadModel ModelFromMesh(Mesh mesh, const std::string& name);

struct MeshCheck {
  std::int64_t triangles = 0;
  std::int64_t degenerate_triangles = 0;  // zero area (or repeated vertices)
  std::int64_t boundary_edges = 0;        // edges with one triangle (open mesh)
  std::int64_t non_manifold_edges = 0;    // edges shared by more than two triangles
  double largest_extent_m = 0.0;
  std::vector<std::string> problems;  // plain sentences; empty: the mesh is usable
};
MeshCheck CheckMesh(const Mesh& mesh, const CadImportOptions& options = {});

// Stable hex digest of the mesh's vertices and triangles (same mesh -> same string).
std::string MeshFingerprint(const Mesh& mesh);

// Circular holes from the geometry: closed rings of feature edges whose vertices lie on a circle
// (fit RMS below 1 % of the radius) with a cylindrical wall behind them.
std::vector<HoleFeature> FindCircularHoles(const Mesh& mesh);

}  // namespace waymark::cad
