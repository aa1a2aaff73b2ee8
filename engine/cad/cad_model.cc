// SPDX-License-Identifier: GPL-3.0-or-later
// CAD models: import (STL/OBJ/PLY through LoadMesh and assimp, STEP through step_import.cc),
// the checks a part on a table must pass, the fingerprint that keys shape-model caches and the
// circular holes SBM-ECT triangulates (thesis 4.3.3).

#include "engine/cad/cad_model.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "engine/cad/step_import.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::cad {
namespace {

// ---- Units and messages ----------------------------------------------------------------------

// A unit the --unit option (and metres_per_unit) can name.
struct NamedUnit {
  const char* option;  // the --unit value
  const char* plural;  // for messages
  double metres;       // metres per unit
};
constexpr std::array<NamedUnit, 4> kUnits = {{{"um", "micrometres", 1e-6},
                                              {"mm", "millimetres", 1e-3},
                                              {"inch", "inches", 0.0254},
                                              {"m", "metres", 1.0}}};

// How the file's numbers became metres, for the size message.
struct UnitContext {
  bool stated_by_file = false;  // STEP: the file says; otherwise an option (or the mm default)
  std::string name;             // "millimetres", or the STEP file's unit name
  double metres_per_unit = 0.001;
};

std::string UnitName(double metres_per_unit) {
  for (const NamedUnit& u : kUnits) {
    if (std::abs(u.metres / metres_per_unit - 1.0) < 1e-9) return u.plural;
  }
  return "units of " + Fixed(metres_per_unit, 9) + " m";
}

UnitContext OptionUnit(const CadImportOptions& options) {
  const double m = options.metres_per_unit.value_or(0.001);
  return {false, UnitName(m), m};
}

std::string MmText(double metres) {
  const double mm = MmFromM(metres);
  return Fixed(mm, mm >= 100.0 ? 1 : (mm >= 1.0 ? 3 : 5));
}

// "; if the file is in micrometres, pass --unit um" for the unit that makes the size plausible
// (the one nearest to a 100 mm part when several do), or a plain hint when none does.
std::string UnitHint(double extent_m, const CadImportOptions& options, const UnitContext& unit) {
  if (unit.stated_by_file) {
    return "; the STEP file states its unit (" + unit.name +
           "): check the model's unit in the CAD program and export it again";
  }
  const double in_file_units = extent_m / unit.metres_per_unit;
  const NamedUnit* best = nullptr;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const NamedUnit& u : kUnits) {
    if (std::abs(u.metres / unit.metres_per_unit - 1.0) < 1e-9) continue;
    const double e = in_file_units * u.metres;
    if (e < options.min_extent_m || e > options.max_extent_m) continue;
    const double distance = std::abs(std::log(e / 0.1));
    if (distance < best_distance) {
      best_distance = distance;
      best = &u;
    }
  }
  if (best == nullptr) return "; check the model and its unit (--unit mm|m|inch|um)";
  return "; if the file is in " + std::string(best->plural) + ", pass --unit " + best->option +
         " (CadImportOptions::metres_per_unit = " +
         Fixed(best->metres, best->metres < 1e-3 ? 6 : 4) + ")";
}

// A part larger than max_extent_m or smaller than min_extent_m, with the unit hint.
std::optional<std::string> SizeProblem(double extent, const CadImportOptions& options,
                                       const UnitContext& unit) {
  if (extent > options.max_extent_m) {
    return "the part is " + MmText(extent) + " mm long (largest extent, read in " + unit.name +
           "), more than the " + MmText(options.max_extent_m) + " mm a part on a table can be" +
           UnitHint(extent, options, unit);
  }
  if (extent < options.min_extent_m) {
    return "the part is " + MmText(extent) + " mm long (largest extent, read in " + unit.name +
           "), less than the " + MmText(options.min_extent_m) + " mm a part to detect must be" +
           UnitHint(extent, options, unit);
  }
  return std::nullopt;
}

// ---- Topology helpers ------------------------------------------------------------------------

// Vertex ids by exact position: files that repeat a vertex per face (STL) share edges by position.
std::vector<std::uint32_t> PositionIds(const Mesh& mesh, std::vector<std::uint32_t>* first_vertex) {
  struct KeyHash {
    std::size_t operator()(const std::array<std::uint64_t, 3>& k) const {
      std::uint64_t h = 1469598103934665603ULL;
      for (const std::uint64_t v : k) h = (h ^ v) * 1099511628211ULL;
      return static_cast<std::size_t>(h);
    }
  };
  const auto bits = [](double v) {
    if (v == 0.0) v = 0.0;  // -0 and +0 are one position
    std::uint64_t b = 0;
    std::memcpy(&b, &v, sizeof(b));
    return b;
  };
  std::unordered_map<std::array<std::uint64_t, 3>, std::uint32_t, KeyHash> ids;
  ids.reserve(mesh.vertices().size());
  std::vector<std::uint32_t> out(mesh.vertices().size());
  if (first_vertex != nullptr) first_vertex->clear();
  for (std::size_t i = 0; i < mesh.vertices().size(); ++i) {
    const Eigen::Vector3d& p = mesh.vertices()[i];
    const auto [it, inserted] = ids.try_emplace({bits(p.x()), bits(p.y()), bits(p.z())},
                                                static_cast<std::uint32_t>(ids.size()));
    if (inserted && first_vertex != nullptr) first_vertex->push_back(static_cast<std::uint32_t>(i));
    out[i] = it->second;
  }
  return out;
}

// Zero area (collinear within double precision) or a repeated vertex.
bool IsDegenerate(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double longest2 =
      std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  if (!(longest2 > 0.0)) return true;
  return (b - a).cross(c - a).norm() <= 1e-10 * longest2;
}

std::uint64_t EdgeKey(std::uint32_t u, std::uint32_t v) {
  return u < v ? (std::uint64_t{u} << 32) | v : (std::uint64_t{v} << 32) | u;
}

// Undirected edges (by position id) with the triangles on them, sorted by key.
struct EdgeUse {
  std::uint64_t key = 0;
  std::uint32_t triangle = 0;
};
std::vector<EdgeUse> SortedEdgeUses(const Mesh& mesh, const std::vector<std::uint32_t>& ids,
                                    const std::vector<bool>& skip) {
  std::vector<EdgeUse> uses;
  uses.reserve(3 * mesh.triangles().size());
  for (std::size_t t = 0; t < mesh.triangles().size(); ++t) {
    if (skip[t]) continue;
    const Triangle& tri = mesh.triangles()[t];
    const std::uint32_t a = ids[tri.a], b = ids[tri.b], c = ids[tri.c];
    const auto ti = static_cast<std::uint32_t>(t);
    uses.push_back({EdgeKey(a, b), ti});
    uses.push_back({EdgeKey(b, c), ti});
    uses.push_back({EdgeKey(c, a), ti});
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return x.key != y.key ? x.key < y.key : x.triangle < y.triangle;
  });
  return uses;
}

// Welds vertices closer than `tolerance` (STEP: every face has its own copy of its boundary
// nodes) and drops the triangles that become degenerate.
Mesh WeldStepTriangles(const detail::StepTriangles& step, double tolerance) {
  struct CellHash {
    std::size_t operator()(const std::array<std::int64_t, 3>& k) const {
      std::uint64_t h = 1469598103934665603ULL;
      for (const std::int64_t v : k) h = (h ^ static_cast<std::uint64_t>(v)) * 1099511628211ULL;
      return static_cast<std::size_t>(h);
    }
  };
  std::unordered_map<std::array<std::int64_t, 3>, std::vector<std::uint32_t>, CellHash> cells;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::uint32_t> remap(step.vertices.size());
  const double cell = 2.0 * tolerance;
  for (std::size_t i = 0; i < step.vertices.size(); ++i) {
    const Eigen::Vector3d& p = step.vertices[i];
    const std::array<std::int64_t, 3> c = {static_cast<std::int64_t>(std::floor(p.x() / cell)),
                                           static_cast<std::int64_t>(std::floor(p.y() / cell)),
                                           static_cast<std::int64_t>(std::floor(p.z() / cell))};
    std::int64_t found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx) {
      for (int dy = -1; dy <= 1 && found < 0; ++dy) {
        for (int dz = -1; dz <= 1 && found < 0; ++dz) {
          const auto it = cells.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == cells.end()) continue;
          for (const std::uint32_t v : it->second) {
            if ((vertices[v] - p).norm() <= tolerance) {
              found = v;
              break;
            }
          }
        }
      }
    }
    if (found < 0) {
      found = static_cast<std::int64_t>(vertices.size());
      vertices.push_back(p);
      cells[c].push_back(static_cast<std::uint32_t>(found));
    }
    remap[i] = static_cast<std::uint32_t>(found);
  }
  std::vector<Triangle> triangles;
  triangles.reserve(step.triangles.size());
  for (const Triangle& t : step.triangles) {
    const Triangle w{remap[t.a], remap[t.b], remap[t.c]};
    if (w.a == w.b || w.b == w.c || w.c == w.a) continue;
    if (IsDegenerate(vertices[w.a], vertices[w.b], vertices[w.c])) continue;
    triangles.push_back(w);
  }
  if (triangles.empty()) return Mesh();
  return Mesh(std::move(vertices), std::move(triangles));
}

MeshCheck CheckMeshIn(const Mesh& mesh, const CadImportOptions& options, const UnitContext& unit) {
  MeshCheck check;
  check.triangles = static_cast<std::int64_t>(mesh.triangles().size());
  if (mesh.empty()) {
    check.problems.push_back("the mesh has no triangles; expected the part's closed surface");
    return check;
  }
  for (const Eigen::Vector3d& v : mesh.vertices()) {
    if (!v.allFinite()) {
      check.problems.push_back("a vertex has a coordinate that is not a finite number");
      return check;
    }
  }
  if (check.triangles > options.max_triangles) {
    check.problems.push_back("the mesh has " + std::to_string(check.triangles) +
                             " triangles, more than the limit of " +
                             std::to_string(options.max_triangles) +
                             " (max_triangles); decimate it or export it with a coarser tolerance");
  }
  const std::vector<std::uint32_t> ids = PositionIds(mesh, nullptr);
  std::vector<bool> skip(mesh.triangles().size(), false);
  for (std::size_t t = 0; t < mesh.triangles().size(); ++t) {
    const Triangle& tri = mesh.triangles()[t];
    const auto& v = mesh.vertices();
    const bool repeated =
        ids[tri.a] == ids[tri.b] || ids[tri.b] == ids[tri.c] || ids[tri.c] == ids[tri.a];
    skip[t] = repeated;  // its "edges" would pair with themselves
    if (repeated || IsDegenerate(v[tri.a], v[tri.b], v[tri.c])) ++check.degenerate_triangles;
  }
  const std::vector<EdgeUse> uses = SortedEdgeUses(mesh, ids, skip);
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    if (j - i == 1) ++check.boundary_edges;
    if (j - i > 2) ++check.non_manifold_edges;
    i = j;
  }
  check.largest_extent_m = (mesh.BoundsMax() - mesh.BoundsMin()).maxCoeff();

  if (check.degenerate_triangles > 0) {
    check.problems.push_back(std::to_string(check.degenerate_triangles) + " of " +
                             std::to_string(check.triangles) +
                             " triangles are degenerate (zero area or a repeated vertex); "
                             "repair the mesh or export it again from the CAD program");
  }
  if (check.boundary_edges > 0) {
    check.problems.push_back(
        "the surface is not closed: " + std::to_string(check.boundary_edges) +
        " edges belong to one triangle only; expected a closed (watertight) solid");
  }
  if (check.non_manifold_edges > 0) {
    check.problems.push_back(
        std::to_string(check.non_manifold_edges) +
        " edges are shared by more than two triangles (non-manifold); expected one solid "
        "whose every edge joins exactly two faces");
  }
  if (auto problem = SizeProblem(check.largest_extent_m, options, unit)) {
    check.problems.push_back(*std::move(problem));
  }
  return check;
}

// ---- Circular holes --------------------------------------------------------------------------

constexpr double kFeatureAngleDeg = 30.0;    // dihedral angle that separates surface regions
constexpr double kMaxWallAngleDeg = 60.0;    // wall generatrix vs the axis (a 45° chamfer passes)
constexpr double kCircleRmsFraction = 0.01;  // rim circle fit RMS below 1 % of the radius
constexpr std::size_t kMinRimVertices = 6;

struct UnionFind {
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0U); }
  std::uint32_t Find(std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void Unite(std::uint32_t a, std::uint32_t b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  std::vector<std::uint32_t> parent;
};

// One edge between two surface regions (or a region and nothing: an open boundary).
struct RegionEdge {
  std::uint64_t pair = 0;      // (low region << 32) | high region; high = kNone for a boundary
  std::uint32_t u = 0, v = 0;  // position ids
  std::uint32_t tri_low = 0;   // its triangle in the low region
  std::int64_t tri_high = -1;  // its triangle in the high region (-1: none)
};
constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

struct Circle {
  Eigen::Vector3d centre;
  Eigen::Vector3d normal;  // unit, sign arbitrary
  double radius = 0.0;
  double rms = 0.0;  // radial and out-of-plane residuals together
};

std::optional<Circle> FitCircle(const std::vector<Eigen::Vector3d>& points) {
  const auto n = static_cast<double>(points.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d normal = eig.eigenvectors().col(0);
  const Eigen::Vector3d e1 = eig.eigenvectors().col(2);
  const Eigen::Vector3d e2 = normal.cross(e1);
  // Kasa fit in the plane: x^2 + y^2 + D x + E y + F = 0.
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  for (const auto& p : points) {
    const double x = (p - mean).dot(e1), y = (p - mean).dot(e2);
    const Eigen::Vector3d row(x, y, 1.0);
    ata += row * row.transpose();
    atb -= row * (x * x + y * y);
  }
  const Eigen::Vector3d def = ata.ldlt().solve(atb);
  const double cx = -0.5 * def[0], cy = -0.5 * def[1];
  const double r2 = cx * cx + cy * cy - def[2];
  if (!(r2 > 0.0) || !def.allFinite()) return std::nullopt;
  Circle c;
  c.radius = std::sqrt(r2);
  c.centre = mean + cx * e1 + cy * e2;
  c.normal = normal;
  double sum = 0.0;
  std::vector<double> angles;
  for (const auto& p : points) {
    const Eigen::Vector3d d = p - c.centre;
    const double h = d.dot(normal);
    const Eigen::Vector3d in_plane = d - h * normal;
    sum += std::pow(in_plane.norm() - c.radius, 2) + h * h;
    angles.push_back(std::atan2(in_plane.dot(e2), in_plane.dot(e1)));
  }
  c.rms = std::sqrt(sum / n);
  // The rim goes all round: no gap of the polar angles above 60°.
  std::sort(angles.begin(), angles.end());
  double gap = angles.front() + 2.0 * kPi - angles.back();
  for (std::size_t i = 1; i < angles.size(); ++i) gap = std::max(gap, angles[i] - angles[i - 1]);
  if (gap > RadFromDeg(60.0)) return std::nullopt;
  return c;
}

// A hole rim and whether it lies on a flat face perpendicular to the axis (an entry rim).
struct DetectedHole {
  HoleFeature hole;
  bool entry = false;
  std::uint32_t wall_region = 0;
};

class HoleFinder {
 public:
  explicit HoleFinder(const Mesh& mesh) : mesh_(mesh) {}

  std::vector<DetectedHole> Find() {
    if (mesh_.empty()) return {};
    ids_ = PositionIds(mesh_, &first_vertex_);
    const std::size_t nt = mesh_.triangles().size();
    // Outward normals; a mesh wound inwards (negative volume) is read the other way round.
    const double sign = mesh_.Volume() < 0.0 ? -1.0 : 1.0;
    normals_.resize(nt);
    std::vector<bool> skip(nt, false);
    for (std::size_t t = 0; t < nt; ++t) {
      const Triangle& tri = mesh_.triangles()[t];
      const Eigen::Vector3d& a = mesh_.vertices()[tri.a];
      const Eigen::Vector3d& b = mesh_.vertices()[tri.b];
      const Eigen::Vector3d& c = mesh_.vertices()[tri.c];
      skip[t] = ids_[tri.a] == ids_[tri.b] || ids_[tri.b] == ids_[tri.c] ||
                ids_[tri.c] == ids_[tri.a] || IsDegenerate(a, b, c);
      normals_[t] = skip[t] ? Eigen::Vector3d::Zero()
                            : Eigen::Vector3d(sign * (b - a).cross(c - a).normalized());
    }
    const std::vector<EdgeUse> uses = SortedEdgeUses(mesh_, ids_, skip);
    // Regions: triangles joined across manifold edges below the feature angle.
    const double cos_feature = std::cos(RadFromDeg(kFeatureAngleDeg));
    UnionFind regions(nt);
    for (std::size_t i = 0; i < uses.size();) {
      std::size_t j = i;
      while (j < uses.size() && uses[j].key == uses[i].key) ++j;
      if (j - i == 2 &&
          normals_[uses[i].triangle].dot(normals_[uses[i + 1].triangle]) > cos_feature) {
        regions.Unite(uses[i].triangle, uses[i + 1].triangle);
      }
      i = j;
    }
    region_.resize(nt);
    for (std::size_t t = 0; t < nt; ++t) region_[t] = regions.Find(static_cast<std::uint32_t>(t));
    // Edges between regions, grouped by the pair of regions.
    std::vector<RegionEdge> edges;
    for (std::size_t i = 0; i < uses.size();) {
      std::size_t j = i;
      while (j < uses.size() && uses[j].key == uses[i].key) ++j;
      const auto u = static_cast<std::uint32_t>(uses[i].key >> 32);
      const auto v = static_cast<std::uint32_t>(uses[i].key & 0xffffffffU);
      if (j - i == 1) {
        edges.push_back(
            {(std::uint64_t{region_[uses[i].triangle]} << 32) | kNone, u, v, uses[i].triangle, -1});
      } else if (j - i == 2) {
        std::uint32_t t0 = uses[i].triangle, t1 = uses[i + 1].triangle;
        if (region_[t0] != region_[t1]) {
          if (region_[t0] > region_[t1]) std::swap(t0, t1);
          edges.push_back({(std::uint64_t{region_[t0]} << 32) | region_[t1], u, v, t0, t1});
        }
      }
      i = j;
    }
    std::sort(edges.begin(), edges.end(),
              [](const RegionEdge& a, const RegionEdge& b) { return a.pair < b.pair; });
    std::vector<DetectedHole> holes;
    for (std::size_t i = 0; i < edges.size();) {
      std::size_t j = i;
      while (j < edges.size() && edges[j].pair == edges[i].pair) ++j;
      if ((edges[i].pair & 0xffffffffU) != kNone) {
        for (const auto& loop : Loops(edges, i, j)) {
          if (auto hole = Classify(edges, loop)) holes.push_back(*hole);
        }
      }
      i = j;
    }
    SetDepths(holes);
    return holes;
  }

 private:
  const Eigen::Vector3d& Position(std::uint32_t id) const {
    return mesh_.vertices()[first_vertex_[id]];
  }

  // Closed loops (as edge indices) of the edges [begin, end) of one region pair.
  std::vector<std::vector<std::size_t>> Loops(const std::vector<RegionEdge>& edges,
                                              std::size_t begin, std::size_t end) const {
    std::unordered_map<std::uint32_t, std::vector<std::size_t>> at;
    for (std::size_t e = begin; e < end; ++e) {
      at[edges[e].u].push_back(e);
      at[edges[e].v].push_back(e);
    }
    std::vector<bool> used(end - begin, false);
    std::vector<std::vector<std::size_t>> loops;
    for (std::size_t start = begin; start < end; ++start) {
      if (used[start - begin]) continue;
      std::vector<std::size_t> loop = {start};
      used[start - begin] = true;
      const std::uint32_t first = edges[start].u;
      std::uint32_t previous = first;
      std::uint32_t current = edges[start].v;
      bool closed = false;
      while (loop.size() <= end - begin) {
        if (current == first) {
          closed = true;
          break;
        }
        // Next unused edge at `current`; where several meet, the straightest continuation.
        const Eigen::Vector3d incoming = (Position(current) - Position(previous)).normalized();
        std::int64_t best = -1;
        double best_cos = -2.0;
        for (const std::size_t e : at[current]) {
          if (used[e - begin]) continue;
          const std::uint32_t other = edges[e].u == current ? edges[e].v : edges[e].u;
          const double cos = incoming.dot((Position(other) - Position(current)).normalized());
          if (cos > best_cos) {
            best_cos = cos;
            best = static_cast<std::int64_t>(e);
          }
        }
        if (best < 0) break;
        used[static_cast<std::size_t>(best) - begin] = true;
        loop.push_back(static_cast<std::size_t>(best));
        previous = current;
        current = edges[best].u == current ? edges[best].v : edges[best].u;
      }
      if (closed && loop.size() >= kMinRimVertices) loops.push_back(std::move(loop));
    }
    return loops;
  }

  // The triangle's vertex that is not on the edge (u, v).
  const Eigen::Vector3d& ThirdVertex(std::uint32_t triangle, const RegionEdge& edge) const {
    const Triangle& t = mesh_.triangles()[triangle];
    for (const std::uint32_t v : {t.a, t.b, t.c}) {
      if (ids_[v] != edge.u && ids_[v] != edge.v) return mesh_.vertices()[v];
    }
    return mesh_.vertices()[t.a];  // not reached: the triangle is not degenerate
  }

  // The band of triangles along the rim on one side is a wall of revolution going down (-axis)
  // from the rim, facing the axis (a hole, not a boss). Returns its mean generatrix angle.
  std::optional<double> WallAngle(const std::vector<RegionEdge>& edges,
                                  const std::vector<std::size_t>& loop, bool low_side,
                                  const Circle& circle, const Eigen::Vector3d& axis) const {
    const double slack = 0.02 * circle.radius;
    int valid = 0;
    double sum = 0.0;
    for (const std::size_t e : loop) {
      const auto tri = low_side ? edges[e].tri_low : static_cast<std::uint32_t>(edges[e].tri_high);
      const Eigen::Vector3d d = ThirdVertex(tri, edges[e]) - circle.centre;
      const double h = d.dot(axis);
      const Eigen::Vector3d radial = d - h * axis;
      if (h > slack) return std::nullopt;  // the wall rises above the rim
      const Triangle& t = mesh_.triangles()[tri];
      const Eigen::Vector3d centroid =
          (mesh_.vertices()[t.a] + mesh_.vertices()[t.b] + mesh_.vertices()[t.c]) / 3.0 -
          circle.centre;
      const Eigen::Vector3d out = (centroid - centroid.dot(axis) * axis).normalized();
      if (normals_[tri].dot(out) > -0.3) return std::nullopt;  // not facing the axis
      if (-h < slack) continue;                                // on the rim itself
      const double angle = std::atan2(std::abs(radial.norm() - circle.radius), -h);
      if (angle > RadFromDeg(kMaxWallAngleDeg)) return std::nullopt;
      sum += angle;
      ++valid;
    }
    if (valid < 3) return std::nullopt;
    return sum / valid;
  }

  // The band on the other side is the face the hole opens in: facing +axis, outside the rim.
  // Returns whether that face is flat and perpendicular to the axis.
  std::optional<bool> OpeningFace(const std::vector<RegionEdge>& edges,
                                  const std::vector<std::size_t>& loop, bool low_side,
                                  const Circle& circle, const Eigen::Vector3d& axis) const {
    const double slack = 0.02 * circle.radius;
    const double cos_flat = std::cos(RadFromDeg(5.0));
    bool flat = true;
    for (const std::size_t e : loop) {
      if (!low_side && edges[e].tri_high < 0) return std::nullopt;
      const auto tri = low_side ? edges[e].tri_low : static_cast<std::uint32_t>(edges[e].tri_high);
      const double facing = normals_[tri].dot(axis);
      if (facing < 0.5) return std::nullopt;
      flat = flat && facing > cos_flat;
      const Eigen::Vector3d d = ThirdVertex(tri, edges[e]) - circle.centre;
      const double h = d.dot(axis);
      if (h < -slack || (d - h * axis).norm() < circle.radius - slack) return std::nullopt;
    }
    return flat;
  }

  std::optional<DetectedHole> Classify(const std::vector<RegionEdge>& edges,
                                       const std::vector<std::size_t>& loop) const {
    std::vector<std::uint32_t> ids;
    for (const std::size_t e : loop) ids.insert(ids.end(), {edges[e].u, edges[e].v});
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    std::vector<Eigen::Vector3d> points;
    for (const std::uint32_t id : ids) points.push_back(Position(id));
    const auto circle = FitCircle(points);
    if (!circle || circle->rms > kCircleRmsFraction * circle->radius) return std::nullopt;
    std::optional<DetectedHole> best;
    double best_angle = std::numeric_limits<double>::infinity();
    for (const double s : {1.0, -1.0}) {
      const Eigen::Vector3d axis = s * circle->normal;
      for (const bool wall_low : {true, false}) {
        if (!wall_low && edges[loop.front()].tri_high < 0) continue;
        const auto angle = WallAngle(edges, loop, wall_low, *circle, axis);
        if (!angle || *angle >= best_angle) continue;
        const auto flat = OpeningFace(edges, loop, !wall_low, *circle, axis);
        if (!flat) continue;
        DetectedHole hole;
        hole.hole.centre_m = circle->centre;
        hole.hole.axis = axis;
        hole.hole.radius_m = circle->radius;
        hole.hole.fit_rms_m = circle->rms;
        hole.entry = *flat;
        const std::uint32_t wall_tri =
            wall_low ? edges[loop.front()].tri_low
                     : static_cast<std::uint32_t>(edges[loop.front()].tri_high);
        hole.wall_region = region_[wall_tri];
        best = hole;
        best_angle = *angle;
      }
    }
    return best;
  }

  // Depth along -axis to the far end of the walls of all rims on the same axis line.
  void SetDepths(std::vector<DetectedHole>& holes) const {
    std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> region_vertices;
    for (const auto& h : holes) region_vertices.try_emplace(h.wall_region);
    for (std::size_t t = 0; t < mesh_.triangles().size(); ++t) {
      const auto it = region_vertices.find(region_[t]);
      if (it == region_vertices.end()) continue;
      const Triangle& tri = mesh_.triangles()[t];
      it->second.insert(it->second.end(), {tri.a, tri.b, tri.c});
    }
    for (auto& h : holes) {
      const Eigen::Vector3d& c = h.hole.centre_m;
      const Eigen::Vector3d& a = h.hole.axis;
      double depth = 0.0;
      for (const auto& other : holes) {
        const Eigen::Vector3d d = other.hole.centre_m - c;
        if (std::abs(other.hole.axis.dot(a)) < std::cos(RadFromDeg(1.0)) ||
            (d - d.dot(a) * a).norm() > 0.02 * h.hole.radius_m) {
          continue;
        }
        for (const std::uint32_t v : region_vertices.at(other.wall_region)) {
          depth = std::max(depth, -(mesh_.vertices()[v] - c).dot(a));
        }
      }
      h.hole.depth_m = depth;
    }
  }

  const Mesh& mesh_;
  std::vector<std::uint32_t> ids_;           // position id per vertex
  std::vector<std::uint32_t> first_vertex_;  // a vertex per position id
  std::vector<Eigen::Vector3d> normals_;     // outward unit normal per triangle (0: degenerate)
  std::vector<std::uint32_t> region_;        // surface region per triangle
};

// Largest rim first; equal radii (to 0.1 µm): the rim facing +z first, then the higher one.
std::vector<DetectedHole> SortedHoles(std::vector<DetectedHole> holes) {
  std::sort(holes.begin(), holes.end(), [](const DetectedHole& x, const DetectedHole& y) {
    const HoleFeature& a = x.hole;
    const HoleFeature& b = y.hole;
    if (std::abs(a.radius_m - b.radius_m) > 1e-7) return a.radius_m > b.radius_m;
    if (std::abs(a.axis.z() - b.axis.z()) > 1e-9) return a.axis.z() > b.axis.z();
    if (std::abs(a.centre_m.z() - b.centre_m.z()) > 1e-9) return a.centre_m.z() > b.centre_m.z();
    if (std::abs(a.centre_m.x() - b.centre_m.x()) > 1e-9) return a.centre_m.x() < b.centre_m.x();
    return a.centre_m.y() < b.centre_m.y();
  });
  return holes;
}

// The SBM-ECT feature: the largest rim that lies on a flat face (the entry face, where the
// hole's edge is seen against the face around it; for a chamfered hole that is the chamfer's
// outer rim). The order of SortedHoles breaks ties towards the +z (top) face. No such rim: the
// largest rim of all; no hole: -1.
int ChooseFeature(const std::vector<DetectedHole>& sorted) {
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (sorted[i].entry) return static_cast<int>(i);
  }
  return sorted.empty() ? -1 : 0;
}

void Describe(CadModel& model) {
  model.fingerprint = MeshFingerprint(model.mesh);
  const std::vector<DetectedHole> holes = SortedHoles(HoleFinder(model.mesh).Find());
  model.holes.clear();
  for (const auto& h : holes) model.holes.push_back(h.hole);
  model.feature_hole = ChooseFeature(holes);
}

std::string Lower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

}  // namespace

std::vector<std::string> CadImportOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  if (metres_per_unit) {
    check(std::isfinite(*metres_per_unit) && *metres_per_unit > 0.0, "metres_per_unit",
          *metres_per_unit, "must be > 0 (0.001 for mm, 1 for m, 0.0254 for inch, 1e-6 for um)");
  }
  check(chordal_tolerance_mm >= 0.001 && chordal_tolerance_mm <= 1.0, "chordal_tolerance_mm",
        chordal_tolerance_mm, "must be in [0.001, 1] mm");
  // Facets of a tessellated cylinder must stay below the 30° feature angle of the hole finder.
  check(angular_tolerance_deg >= 0.5 && angular_tolerance_deg <= 20.0, "angular_tolerance_deg",
        angular_tolerance_deg, "must be in [0.5, 20] degrees");
  check(max_triangles >= 1, "max_triangles", static_cast<double>(max_triangles), "must be >= 1");
  check(min_extent_m > 0.0, "min_extent_m", min_extent_m, "must be > 0");
  check(max_extent_m > min_extent_m, "max_extent_m", max_extent_m, "must be > min_extent_m");
  return problems;
}

MeshCheck CheckMesh(const Mesh& mesh, const CadImportOptions& options) {
  return CheckMeshIn(mesh, options, OptionUnit(options));
}

std::string MeshFingerprint(const Mesh& mesh) {
  // 64-bit FNV-1a over the counts, every vertex coordinate's IEEE bits (-0 as +0) and every
  // triangle's indices, byte by byte in little-endian order (the same on every platform).
  std::uint64_t h = 1469598103934665603ULL;
  const auto feed = [&h](std::uint64_t value, int bytes) {
    for (int i = 0; i < bytes; ++i) {
      h ^= (value >> (8 * i)) & 0xffU;
      h *= 1099511628211ULL;
    }
  };
  feed(mesh.vertices().size(), 8);
  feed(mesh.triangles().size(), 8);
  for (const Eigen::Vector3d& v : mesh.vertices()) {
    for (int k = 0; k < 3; ++k) {
      double x = v[k];
      if (x == 0.0) x = 0.0;
      std::uint64_t bits = 0;
      std::memcpy(&bits, &x, sizeof(bits));
      feed(bits, 8);
    }
  }
  for (const Triangle& t : mesh.triangles()) {
    feed(t.a, 4);
    feed(t.b, 4);
    feed(t.c, 4);
  }
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(h));
  return text;
}

std::vector<HoleFeature> FindCircularHoles(const Mesh& mesh) {
  std::vector<HoleFeature> out;
  for (const auto& h : SortedHoles(HoleFinder(mesh).Find())) out.push_back(h.hole);
  return out;
}

CadModel ModelFromMesh(Mesh mesh, const std::string& name) {
  const CadImportOptions options;
  ThrowIfProblems("CAD model '" + name + "'", CheckMesh(mesh, options).problems);
  CadModel model;
  model.mesh = std::move(mesh);
  model.name = name;
  model.format = "generated";
  model.metres_per_unit = 1.0;  // made in code, in metres: no file unit
  Describe(model);
  return model;
}

CadModel ImportCadModel(const std::filesystem::path& path, const CadImportOptions& options) {
  ThrowIfProblems("CAD import options", options.Validate());
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "CAD file '" + path.string() + "' does not exist or is not a file");
  }
  if (!std::ifstream(path, std::ios::binary).good()) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "CAD file '" + path.string() + "' cannot be opened for reading");
  }
  const std::string extension = Lower(path.extension().string());
  const bool step = extension == ".step" || extension == ".stp";
  const bool assimp = extension == ".stl" || extension == ".obj" || extension == ".ply";
  if (!step && !assimp) {
    ThrowBadInput("CAD file '" + path.string() + "': unknown file type '" + extension +
                  "'; expected .step, .stp, .stl, .obj or .ply");
  }
  if (std::filesystem::file_size(path, error) == 0 && !error) {
    ThrowBadInput("CAD file '" + path.string() +
                  "' is empty (0 bytes); expected the part exported from the CAD program as "
                  "STEP, STL, OBJ or PLY");
  }
  CadModel model;
  model.name = path.stem().string();
  model.source_path = path.string();
  model.format = step ? "step" : extension.substr(1);
  UnitContext unit;
  if (step) {
    const detail::StepTriangles triangles =
        detail::ReadStepTriangles(path, options.chordal_tolerance_mm, options.angular_tolerance_deg,
                                  options.max_triangles, options.max_extent_m);
    unit = {true, triangles.file_unit, triangles.metres_per_file_unit};
    if (triangles.too_large_to_mesh) {
      ThrowBadInput("CAD file '" + path.string() + "': " +
                    SizeProblem(triangles.shape_extent_m, options, unit).value_or("too large"));
    }
    if (triangles.faces_without_triangulation > 0) {
      ThrowBadInput("STEP file '" + path.string() +
                    "': " + std::to_string(triangles.faces_without_triangulation) + " of " +
                    std::to_string(triangles.faces) +
                    " faces could not be tessellated; check the faces in the CAD program");
    }
    // Boundary nodes of neighbouring faces are computed apart: weld well below the tolerance.
    const double weld_m = std::min(1e-7, 0.01 * MFromMm(options.chordal_tolerance_mm));
    model.mesh = WeldStepTriangles(triangles, weld_m);
    model.metres_per_unit = triangles.metres_per_file_unit;
  } else {
    unit = OptionUnit(options);
    model.metres_per_unit = unit.metres_per_unit;
    model.mesh = LoadMesh(path, unit.metres_per_unit, options.max_triangles);
  }
  ThrowIfProblems("CAD file '" + path.string() + "'",
                  CheckMeshIn(model.mesh, options, unit).problems);
  Describe(model);
  return model;
}

}  // namespace waymark::cad
