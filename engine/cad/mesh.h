// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/cad: triangle meshes of CAD parts, used by the simulator (drawn), object detection
// (matched) and the GUI (shown). Loading (STL/OBJ/PLY through assimp), ray intersection with a
// bounding-volume hierarchy, and the thesis's demo part (section 5.4): an
// asymmetric rectangular block with a Ø7 mm chamfered through-hole at its origin, as the CAD
// model and as the "real part" that differs from it (rounded top edges not in the CAD, a
// dimensional tolerance), the thesis's main source of detection outliers.
//
// Frame and units: vertices in the part's object frame (OCS), metres. The demo part's origin is
// the centre of the hole on the top face; +z points out of the top face.

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace waymark::cad {

struct Triangle {
  std::uint32_t a = 0;
  std::uint32_t b = 0;
  std::uint32_t c = 0;
};

struct RayHit {
  double t = 0.0;                                    // distance along the (unit) ray, metres
  int triangle = -1;                                 // index of the triangle hit
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit geometric normal (winding order)
};

class Mesh {
 public:
  Mesh() = default;
  Mesh(std::vector<Eigen::Vector3d> vertices, std::vector<Triangle> triangles);

  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }
  const std::vector<Triangle>& triangles() const { return triangles_; }
  bool empty() const { return triangles_.empty(); }
  Eigen::Vector3d BoundsMin() const { return bounds_min_; }
  Eigen::Vector3d BoundsMax() const { return bounds_max_; }

  // Nearest hit with t in (t_min, t_max) of the ray origin + t * direction (direction unit, in
  // the mesh frame).
  std::optional<RayHit> Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                  double t_min, double t_max) const;
  // Whether anything is hit with t in (t_min, t_max) (shadow rays; stops at the first hit).
  bool Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                double t_max) const;

  // Sum of triangle areas (m^2) and enclosed volume (m^3, for a closed outward-wound mesh).
  double SurfaceArea() const;
  double Volume() const;

 private:
  struct Node {
    Eigen::Vector3d min = Eigen::Vector3d::Zero();
    Eigen::Vector3d max = Eigen::Vector3d::Zero();
    std::uint32_t first = 0;  // leaf: first triangle index in order_; inner: right child
    std::uint16_t count = 0;  // leaf: number of triangles; 0 for inner nodes
  };
  void Build();
  std::uint32_t BuildNode(std::uint32_t begin, std::uint32_t end,
                          std::vector<Eigen::Vector3d>& centroids);
  template <bool kAnyHit>
  bool Traverse(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                double t_max, RayHit* hit) const;

  std::vector<Eigen::Vector3d> vertices_;
  std::vector<Triangle> triangles_;
  std::vector<Eigen::Vector3d> normals_;  // per triangle
  std::vector<std::uint32_t> order_;      // triangle indices in BVH leaf order
  std::vector<Node> nodes_;
  Eigen::Vector3d bounds_min_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d bounds_max_ = Eigen::Vector3d::Zero();
};

// Loads a triangle mesh through assimp (STL, OBJ, PLY, ...). File units are converted to metres
// with metres_per_unit (CAD files are usually in mm: 0.001). Throws EnvironmentError
// (kFileSystem) when the file does not exist, and BadInput (a std::invalid_argument) when assimp
// cannot parse it, it holds no triangles, a coordinate is not finite or it has more than
// max_triangles triangles (checked before the mesh is built). cad_model.h's ImportCadModel adds
// the checks a CAD part needs (closed, manifold, plausible size).
Mesh LoadMesh(const std::filesystem::path& path, double metres_per_unit = 0.001,
              std::int64_t max_triangles = std::numeric_limits<std::int64_t>::max());

// Wavefront OBJ text of a mesh (vertices scaled by 1 / metres_per_unit), deterministic so that
// generated resource files can be compared byte for byte.
std::string ToObj(const Mesh& mesh, const std::string& comment, double metres_per_unit = 0.001);

// The demo part of thesis section 5.4. Dimensions in mm; the outline is a rectangle with one
// corner cut off (asymmetric), the hole off-centre at the origin.
struct DemoPartOptions {
  double length_mm = 100.0;       // along x
  double width_mm = 60.0;         // along y
  double thickness_mm = 20.0;     // along z (top face at z = 0, bottom at -thickness)
  double hole_x_mm = 30.0;        // hole centre from the outline's -x edge, mm
  double hole_y_mm = 20.0;        // hole centre from the outline's -y edge, mm
  double corner_cut_mm = 20.0;    // 45° cut of the (+x, +y) corner, mm along each edge
  double hole_diameter_mm = 7.0;  // Ø of the through-hole, mm
  double hole_chamfer_mm = 1.0;   // 45° chamfer of the hole at the top face (in the CAD)
  int hole_segments = 64;         // polygon segments of the hole circle
  // Real-part deviations (0 for the CAD model):
  double edge_round_mm = 0.0;            // radius of the rounded top outline edges, mm
  int edge_round_segments = 4;           // segments of the rounding arc
  double outline_offset_mm = 0.0;        // outline grows by this (dimensional tolerance), mm
  double hole_diameter_offset_mm = 0.0;  // hole Ø deviation, mm
};

// First-line comments of the shipped OBJ files (resources/demo/), so they compare byte for byte.
inline constexpr const char* kDemoCadComment =
    "Waymark demo part (thesis 5.4), CAD model, mm; generated by `waymark-cli sim demo-part`";
inline constexpr const char* kDemoRealComment =
    "Waymark demo part (thesis 5.4), real part (rounded edges, tolerances), mm; generated by "
    "`waymark-cli sim demo-part`";

DemoPartOptions DemoCadPartOptions();
// The "real part": rounded top edges (0.8 mm), outline +0.05 mm, hole Ø -0.03 mm.
DemoPartOptions DemoRealPartOptions();
Mesh MakeDemoPart(const DemoPartOptions& options);

}  // namespace waymark::cad
