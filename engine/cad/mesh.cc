// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/cad/mesh.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::cad {
namespace {

constexpr std::uint16_t kLeafSize = 4;

// Möller–Trumbore; returns t or a negative value when missed.
double IntersectTriangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                         const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a;
  const Eigen::Vector3d e2 = c - a;
  const Eigen::Vector3d p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-300) return -1.0;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return -1.0;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) * inv;
  if (v < 0.0 || u + v > 1.0) return -1.0;
  return e2.dot(q) * inv;
}

// Slab test; entry distance or +inf when missed. inv_d may hold infinities (axis-parallel
// rays); a NaN from 0 * inf is dropped by the min/max order (the comparison is false).
inline double IntersectBox(const Eigen::Vector3d& o, const Eigen::Vector3d& inv_d,
                           const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double t_min,
                           double t_max) {
  double t0 = t_min;
  double t1 = t_max;
  for (int k = 0; k < 3; ++k) {
    const double a = (lo[k] - o[k]) * inv_d[k];
    const double b = (hi[k] - o[k]) * inv_d[k];
    const double near = a < b ? a : b;
    const double far = a < b ? b : a;
    t0 = near > t0 ? near : t0;
    t1 = far < t1 ? far : t1;
  }
  return t0 <= t1 ? t0 : std::numeric_limits<double>::infinity();
}

}  // namespace

Mesh::Mesh(std::vector<Eigen::Vector3d> vertices, std::vector<Triangle> triangles)
    : vertices_(std::move(vertices)), triangles_(std::move(triangles)) {
  Require(!triangles_.empty(), "a mesh needs at least one triangle");
  for (const auto& t : triangles_) {
    Require(t.a < vertices_.size() && t.b < vertices_.size() && t.c < vertices_.size(),
            "mesh triangle refers to a missing vertex");
  }
  Build();
}

void Mesh::Build() {
  normals_.resize(triangles_.size());
  std::vector<Eigen::Vector3d> centroids(triangles_.size());
  bounds_min_ = Eigen::Vector3d::Constant(1e300);
  bounds_max_ = Eigen::Vector3d::Constant(-1e300);
  for (std::size_t i = 0; i < triangles_.size(); ++i) {
    const auto& t = triangles_[i];
    const Eigen::Vector3d& a = vertices_[t.a];
    const Eigen::Vector3d& b = vertices_[t.b];
    const Eigen::Vector3d& c = vertices_[t.c];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    normals_[i] = n.norm() > 0.0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
    centroids[i] = (a + b + c) / 3.0;
    bounds_min_ = bounds_min_.cwiseMin(a).cwiseMin(b).cwiseMin(c);
    bounds_max_ = bounds_max_.cwiseMax(a).cwiseMax(b).cwiseMax(c);
  }
  order_.resize(triangles_.size());
  std::iota(order_.begin(), order_.end(), 0U);
  nodes_.clear();
  nodes_.reserve(2 * triangles_.size() / kLeafSize + 2);
  BuildNode(0, static_cast<std::uint32_t>(order_.size()), centroids);
}

std::uint32_t Mesh::BuildNode(std::uint32_t begin, std::uint32_t end,
                              std::vector<Eigen::Vector3d>& centroids) {
  const auto index = static_cast<std::uint32_t>(nodes_.size());
  nodes_.emplace_back();
  Node node;
  node.min = Eigen::Vector3d::Constant(1e300);
  node.max = Eigen::Vector3d::Constant(-1e300);
  Eigen::Vector3d cmin = node.min;
  Eigen::Vector3d cmax = node.max;
  for (std::uint32_t i = begin; i < end; ++i) {
    const auto& t = triangles_[order_[i]];
    for (const auto v : {t.a, t.b, t.c}) {
      node.min = node.min.cwiseMin(vertices_[v]);
      node.max = node.max.cwiseMax(vertices_[v]);
    }
    cmin = cmin.cwiseMin(centroids[order_[i]]);
    cmax = cmax.cwiseMax(centroids[order_[i]]);
  }
  if (end - begin <= kLeafSize) {
    node.first = begin;
    node.count = static_cast<std::uint16_t>(end - begin);
    nodes_[index] = node;
    return index;
  }
  // Binned surface-area heuristic over the centroid bounds; median split as the fallback.
  std::uint32_t mid = begin + (end - begin) / 2;
  int axis = 0;
  (cmax - cmin).maxCoeff(&axis);
  {
    constexpr int kBins = 16;
    const auto area = [](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
      const Eigen::Vector3d d = (hi - lo).cwiseMax(0.0);
      return d.x() * d.y() + d.y() * d.z() + d.z() * d.x();
    };
    double best_cost = std::numeric_limits<double>::infinity();
    int best_axis = -1;
    double best_split = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double extent = cmax[a] - cmin[a];
      if (!(extent > 0.0)) continue;
      std::array<Eigen::Vector3d, kBins> lo, hi;
      std::array<int, kBins> count{};
      lo.fill(Eigen::Vector3d::Constant(1e300));
      hi.fill(Eigen::Vector3d::Constant(-1e300));
      for (std::uint32_t i = begin; i < end; ++i) {
        const int b = std::min(
            kBins - 1, static_cast<int>((centroids[order_[i]][a] - cmin[a]) / extent * kBins));
        const auto& t = triangles_[order_[i]];
        for (const auto v : {t.a, t.b, t.c}) {
          lo[b] = lo[b].cwiseMin(vertices_[v]);
          hi[b] = hi[b].cwiseMax(vertices_[v]);
        }
        ++count[b];
      }
      for (int split = 1; split < kBins; ++split) {
        Eigen::Vector3d l0 = Eigen::Vector3d::Constant(1e300), l1 = -l0, r0 = l0, r1 = -l0;
        int nl = 0, nr = 0;
        for (int b = 0; b < split; ++b) {
          if (count[b] == 0) continue;
          l0 = l0.cwiseMin(lo[b]);
          l1 = l1.cwiseMax(hi[b]);
          nl += count[b];
        }
        for (int b = split; b < kBins; ++b) {
          if (count[b] == 0) continue;
          r0 = r0.cwiseMin(lo[b]);
          r1 = r1.cwiseMax(hi[b]);
          nr += count[b];
        }
        if (nl == 0 || nr == 0) continue;
        const double cost = nl * area(l0, l1) + nr * area(r0, r1);
        if (cost < best_cost) {
          best_cost = cost;
          best_axis = a;
          best_split = cmin[a] + extent * split / kBins;
        }
      }
    }
    if (best_axis >= 0) {
      const auto it =
          std::partition(order_.begin() + begin, order_.begin() + end,
                         [&](std::uint32_t tri) { return centroids[tri][best_axis] < best_split; });
      const auto m = static_cast<std::uint32_t>(it - order_.begin());
      if (m > begin && m < end) {
        mid = m;
        axis = -1;
      }
    }
  }
  if (axis >= 0) {
    std::nth_element(
        order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
        [&](std::uint32_t x, std::uint32_t y) { return centroids[x][axis] < centroids[y][axis]; });
  }
  BuildNode(begin, mid, centroids);  // left child is index + 1
  node.first = BuildNode(mid, end, centroids);
  node.count = 0;
  nodes_[index] = node;
  return index;
}

template <bool kAnyHit>
bool Mesh::Traverse(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                    double t_max, RayHit* hit) const {
  if (nodes_.empty()) return false;
  const Eigen::Vector3d inv_d = direction.cwiseInverse();
  std::array<std::uint32_t, 64> stack{};
  int top = 0;
  stack[top++] = 0;
  double best = t_max;
  bool found = false;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (!std::isfinite(IntersectBox(origin, inv_d, node.min, node.max, t_min, best))) continue;
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const std::uint32_t tri = order_[i];
        const auto& t = triangles_[tri];
        const double d =
            IntersectTriangle(origin, direction, vertices_[t.a], vertices_[t.b], vertices_[t.c]);
        if (d > t_min && d < best) {
          if constexpr (kAnyHit) return true;
          best = d;
          found = true;
          hit->t = d;
          hit->triangle = static_cast<int>(tri);
          hit->normal = normals_[tri];
        }
      }
      continue;
    }
    const auto self = static_cast<std::uint32_t>(&node - nodes_.data());
    if (top + 2 > static_cast<int>(stack.size())) continue;  // depth is ~log2(n): never here
    // Nearer child last (popped first), so the nearest hit shrinks `best` early.
    const Node& left = nodes_[self + 1];
    const Node& right = nodes_[node.first];
    const double tl = IntersectBox(origin, inv_d, left.min, left.max, t_min, best);
    const double tr = IntersectBox(origin, inv_d, right.min, right.max, t_min, best);
    if (tl <= tr) {
      if (std::isfinite(tr)) stack[top++] = node.first;
      if (std::isfinite(tl)) stack[top++] = self + 1;
    } else {
      if (std::isfinite(tl)) stack[top++] = self + 1;
      if (std::isfinite(tr)) stack[top++] = node.first;
    }
  }
  return found;
}

std::optional<RayHit> Mesh::Intersect(const Eigen::Vector3d& origin,
                                      const Eigen::Vector3d& direction, double t_min,
                                      double t_max) const {
  RayHit hit;
  if (Traverse<false>(origin, direction, t_min, t_max, &hit)) return hit;
  return std::nullopt;
}

bool Mesh::Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                    double t_max) const {
  return Traverse<true>(origin, direction, t_min, t_max, nullptr);
}

double Mesh::SurfaceArea() const {
  double area = 0.0;
  for (const auto& t : triangles_) {
    area += 0.5 * (vertices_[t.b] - vertices_[t.a]).cross(vertices_[t.c] - vertices_[t.a]).norm();
  }
  return area;
}

double Mesh::Volume() const {
  double volume = 0.0;
  for (const auto& t : triangles_) {
    volume += vertices_[t.a].dot(vertices_[t.b].cross(vertices_[t.c])) / 6.0;
  }
  return volume;
}

Mesh LoadMesh(const std::filesystem::path& path, double metres_per_unit,
              std::int64_t max_triangles) {
  Require(metres_per_unit > 0.0, "metres_per_unit must be > 0");
  Require(max_triangles > 0, "max_triangles must be > 0");
  if (!std::filesystem::is_regular_file(path)) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "mesh file '" + path.string() + "' does not exist or is not a file");
  }
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                           aiProcess_PreTransformVertices | aiProcess_DropNormals);
  if (scene == nullptr) {
    // The file is there (checked above): what assimp cannot parse is the file's content.
    ThrowBadInput("cannot read mesh file '" + path.string() + "': " + importer.GetErrorString() +
                  "; expected a triangle mesh (STL, OBJ or PLY) exported from the CAD program");
  }
  std::int64_t faces = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) faces += scene->mMeshes[m]->mNumFaces;
  if (faces > max_triangles) {
    ThrowBadInput("mesh file '" + path.string() + "' has " + std::to_string(faces) +
                  " faces, more than the limit of " + std::to_string(max_triangles) +
                  " triangles; decimate the mesh (or export it with a coarser tolerance)");
  }
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Triangle> triangles;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const auto base = static_cast<std::uint32_t>(vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        ThrowBadInput("mesh file '" + path.string() +
                      "' has a vertex with a coordinate that is not a finite number");
      }
      vertices.emplace_back(p.x * metres_per_unit, p.y * metres_per_unit, p.z * metres_per_unit);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      triangles.push_back(
          {base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
    }
  }
  if (triangles.empty()) {
    ThrowBadInput("mesh file '" + path.string() +
                  "' contains no triangles; expected the part's surface as a triangle mesh");
  }
  return Mesh(std::move(vertices), std::move(triangles));
}

std::string ToObj(const Mesh& mesh, const std::string& comment, double metres_per_unit) {
  std::string out = "# " + comment + "\n";
  char line[128];
  for (const auto& v : mesh.vertices()) {
    std::snprintf(line, sizeof(line), "v %.6f %.6f %.6f\n", v.x() / metres_per_unit,
                  v.y() / metres_per_unit, v.z() / metres_per_unit);
    out += line;
  }
  for (const auto& t : mesh.triangles()) {
    std::snprintf(line, sizeof(line), "f %u %u %u\n", t.a + 1, t.b + 1, t.c + 1);
    out += line;
  }
  return out;
}

// ---- Demo part -------------------------------------------------------------------------------

namespace {

using Polygon2 = std::vector<Eigen::Vector2d>;

// Offsets a convex counter-clockwise polygon outward by `delta` (negative: inward).
Polygon2 OffsetConvex(const Polygon2& poly, double delta) {
  const std::size_t n = poly.size();
  std::vector<Eigen::Vector2d> point(n);
  std::vector<Eigen::Vector2d> dir(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d d = (poly[(i + 1) % n] - poly[i]).normalized();
    const Eigen::Vector2d outward(d.y(), -d.x());
    point[i] = poly[i] + delta * outward;
    dir[i] = d;
  }
  Polygon2 out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t prev = (i + n - 1) % n;
    // Intersect line prev (point[prev] + s dir[prev]) with line i (point[i] + u dir[i]).
    Eigen::Matrix2d a;
    a << dir[prev], -dir[i];
    const Eigen::Vector2d su = a.inverse() * (point[i] - point[prev]);
    out[i] = point[prev] + su.x() * dir[prev];
  }
  return out;
}

// Point where the ray from the origin at `angle` leaves the convex polygon (origin inside).
Eigen::Vector2d RayExit(const Polygon2& poly, double angle) {
  const Eigen::Vector2d d(std::cos(angle), std::sin(angle));
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d e = poly[(i + 1) % poly.size()] - a;
    Eigen::Matrix2d m;
    m << d, -e;
    if (std::abs(m.determinant()) < 1e-15) continue;
    const Eigen::Vector2d tu = m.inverse() * a;
    if (tu.x() > 0.0 && tu.y() >= -1e-12 && tu.y() <= 1.0 + 1e-12) best = std::min(best, tu.x());
  }
  return best * d;
}

}  // namespace

DemoPartOptions DemoCadPartOptions() { return DemoPartOptions{}; }

DemoPartOptions DemoRealPartOptions() {
  DemoPartOptions o;
  o.edge_round_mm = 0.8;
  o.edge_round_segments = 4;
  o.outline_offset_mm = 0.05;
  o.hole_diameter_offset_mm = -0.03;
  return o;
}

Mesh MakeDemoPart(const DemoPartOptions& o) {
  Require(o.length_mm > 0 && o.width_mm > 0 && o.thickness_mm > 0, "demo part size must be > 0");
  Require(o.hole_segments >= 8, "hole_segments must be >= 8");
  const double r_hole = 0.5 * (o.hole_diameter_mm + o.hole_diameter_offset_mm);
  Require(r_hole > 0 && o.hole_chamfer_mm >= 0 && o.edge_round_mm >= 0 &&
              o.edge_round_mm < o.thickness_mm && o.hole_chamfer_mm < o.thickness_mm,
          "demo part hole/chamfer/rounding out of range");
  // Outline (mm), counter-clockwise, hole centre at the origin.
  const double x0 = -o.hole_x_mm;
  const double y0 = -o.hole_y_mm;
  const double x1 = x0 + o.length_mm;
  const double y1 = y0 + o.width_mm;
  const double c = o.corner_cut_mm;
  Polygon2 outline = {{x0, y0}, {x1, y0}, {x1, y1 - c}, {x1 - c, y1}, {x0, y1}};
  outline = OffsetConvex(outline, o.outline_offset_mm);
  for (const auto& p : outline)
    Require(p.norm() > r_hole + o.hole_chamfer_mm + 1.0,
            "the hole must lie well inside the outline");

  // Outer profile from the top face edge down to the bottom: (inset mm, z mm).
  std::vector<std::pair<double, double>> outer;
  if (o.edge_round_mm > 0.0) {
    const double rr = o.edge_round_mm;
    const int k = std::max(1, o.edge_round_segments);
    for (int i = 0; i <= k; ++i) {
      const double phi = 0.5 * kPi * i / k;
      outer.emplace_back(rr - rr * std::sin(phi), -rr + rr * std::cos(phi));
    }
  } else {
    outer.emplace_back(0.0, 0.0);
  }
  outer.emplace_back(0.0, -o.thickness_mm);
  // Hole profile from the top down: (radius mm, z mm).
  std::vector<std::pair<double, double>> hole;
  if (o.hole_chamfer_mm > 0.0) {
    hole.emplace_back(r_hole + o.hole_chamfer_mm, 0.0);
    hole.emplace_back(r_hole, -o.hole_chamfer_mm);
  } else {
    hole.emplace_back(r_hole, 0.0);
  }
  hole.emplace_back(r_hole, -o.thickness_mm);

  std::vector<Polygon2> rings;
  for (const auto& [inset, z] : outer) rings.push_back(OffsetConvex(outline, -inset));
  // Sample angles: uniform around the hole plus every ring corner, so that each band between
  // two angles lies on one polygon edge (exact planar faces).
  std::vector<double> angles;
  for (int i = 0; i < o.hole_segments; ++i) angles.push_back(2.0 * kPi * i / o.hole_segments);
  for (const auto& ring : rings) {
    for (const auto& p : ring) {
      double a = std::atan2(p.y(), p.x());
      if (a < 0) a += 2.0 * kPi;
      angles.push_back(a);
    }
  }
  std::sort(angles.begin(), angles.end());
  std::vector<double> unique_angles;
  for (const double a : angles) {
    if (unique_angles.empty() || a - unique_angles.back() > 1e-9) unique_angles.push_back(a);
  }
  if (2.0 * kPi - unique_angles.back() + unique_angles.front() < 1e-9) unique_angles.pop_back();
  const auto n = static_cast<std::uint32_t>(unique_angles.size());

  std::vector<Eigen::Vector3d> vertices;
  const auto mm = [](double x, double y, double z) {
    return Eigen::Vector3d(MFromMm(x), MFromMm(y), MFromMm(z));
  };
  std::vector<std::uint32_t> outer_start;
  for (std::size_t r = 0; r < rings.size(); ++r) {
    outer_start.push_back(static_cast<std::uint32_t>(vertices.size()));
    for (const double a : unique_angles) {
      const Eigen::Vector2d p = RayExit(rings[r], a);
      vertices.push_back(mm(p.x(), p.y(), outer[r].second));
    }
  }
  std::vector<std::uint32_t> hole_start;
  for (const auto& [radius, z] : hole) {
    hole_start.push_back(static_cast<std::uint32_t>(vertices.size()));
    for (const double a : unique_angles) {
      vertices.push_back(mm(radius * std::cos(a), radius * std::sin(a), z));
    }
  }
  // Top and bottom faces are cut radially into bands between the hole and the outline, so
  // that their triangles are not long slivers (which would make the BVH useless).
  const std::vector<double> fractions = {0.1, 0.25, 0.45, 0.7};
  const auto face_rings = [&](std::uint32_t hole_ring, std::uint32_t outer_ring) {
    std::vector<std::uint32_t> starts = {hole_ring};
    for (const double f : fractions) {
      starts.push_back(static_cast<std::uint32_t>(vertices.size()));
      for (std::uint32_t j = 0; j < n; ++j) {
        vertices.push_back((1.0 - f) * vertices[hole_ring + j] + f * vertices[outer_ring + j]);
      }
    }
    starts.push_back(outer_ring);
    return starts;
  };
  const std::vector<std::uint32_t> top = face_rings(hole_start.front(), outer_start.front());
  const std::vector<std::uint32_t> bottom = face_rings(hole_start.back(), outer_start.back());
  std::vector<Triangle> tris;
  const auto quad = [&](std::uint32_t p, std::uint32_t q, std::uint32_t r, std::uint32_t s) {
    tris.push_back({p, q, r});
    tris.push_back({p, r, s});
  };
  for (std::uint32_t j = 0; j < n; ++j) {
    const std::uint32_t k = (j + 1) % n;
    for (std::size_t b = 0; b + 1 < top.size(); ++b) {
      // Top face (+z), from the hole outwards.
      quad(top[b] + j, top[b + 1] + j, top[b + 1] + k, top[b] + k);
      // Bottom face (-z).
      quad(bottom[b] + j, bottom[b] + k, bottom[b + 1] + k, bottom[b + 1] + j);
    }
    // Outer bands, outward normals.
    for (std::size_t r = 0; r + 1 < outer_start.size(); ++r) {
      const std::uint32_t u = outer_start[r];
      const std::uint32_t l = outer_start[r + 1];
      quad(l + j, l + k, u + k, u + j);
    }
    // Hole bands, normals towards the hole axis.
    for (std::size_t r = 0; r + 1 < hole_start.size(); ++r) {
      const std::uint32_t u = hole_start[r];
      const std::uint32_t l = hole_start[r + 1];
      quad(l + j, u + j, u + k, l + k);
    }
  }
  return Mesh(std::move(vertices), std::move(tris));
}

}  // namespace waymark::cad
