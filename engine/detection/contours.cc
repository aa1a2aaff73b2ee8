// SPDX-License-Identifier: GPL-3.0-or-later
// Visible contours of a CAD mesh (thesis 4.3.1: the projected model edges that SBM matches and
// its Levenberg–Marquardt refinement fits): the edge graph is built once; per pose the
// silhouette edges are found from the camera centre in OCS, every contour edge is sampled in 3D,
// samples hidden by the mesh itself are removed with a ray towards the camera, and the rest are
// projected through the full lens model (raw pixels).
#include "engine/detection/contours.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <map>
#include <unordered_map>

#include "engine/core/errors.h"
#include "engine/core/validation.h"

namespace waymark::detection {
namespace {

constexpr double kWeldGridM = 1e-7;  // vertices closer than ~0.1 µm are one vertex
constexpr int kMaxSamplesPerEdge = 20000;
constexpr double kFallbackStepM = 1e-4;  // sampling of an edge whose end does not project

struct GridKey {
  std::int64_t x, y, z;
  bool operator==(const GridKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct GridKeyHash {
  std::size_t operator()(const GridKey& k) const {
    std::size_t h = static_cast<std::size_t>(k.x) * 73856093u;
    h ^= static_cast<std::size_t>(k.y) * 19349663u;
    h ^= static_cast<std::size_t>(k.z) * 83492791u;
    return h;
  }
};

// The mesh with vertices at the same position merged and the triangles that collapse dropped.
cad::Mesh Weld(const cad::Mesh& mesh) {
  Require(!mesh.empty(), "ContourProjector needs a mesh with at least one triangle");
  std::unordered_map<GridKey, std::uint32_t, GridKeyHash> index;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::uint32_t> remap(mesh.vertices().size());
  for (std::size_t i = 0; i < mesh.vertices().size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices()[i];
    const GridKey key{std::llround(v.x() / kWeldGridM), std::llround(v.y() / kWeldGridM),
                      std::llround(v.z() / kWeldGridM)};
    const auto [it, inserted] = index.emplace(key, static_cast<std::uint32_t>(vertices.size()));
    if (inserted) vertices.push_back(v);
    remap[i] = it->second;
  }
  std::vector<cad::Triangle> triangles;
  triangles.reserve(mesh.triangles().size());
  for (const cad::Triangle& t : mesh.triangles()) {
    const cad::Triangle w{remap[t.a], remap[t.b], remap[t.c]};
    if (w.a == w.b || w.b == w.c || w.a == w.c) continue;
    triangles.push_back(w);
  }
  Require(!triangles.empty(), "ContourProjector: every triangle of the mesh is degenerate");
  return cad::Mesh(std::move(vertices), std::move(triangles));
}

Eigen::Vector2d Perpendicular(const Eigen::Vector2d& v) { return {-v.y(), v.x()}; }

}  // namespace

std::vector<std::string> ContourOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(std::isfinite(feature_angle_deg) && feature_angle_deg > 0.0 && feature_angle_deg < 180.0,
        "feature_angle_deg", feature_angle_deg, "must be in (0, 180)");
  check(std::isfinite(sample_step_px) && sample_step_px >= 0.05 && sample_step_px <= 1000.0,
        "sample_step_px", sample_step_px, "must be in [0.05, 1000]");
  check(std::isfinite(occlusion_epsilon_m) && occlusion_epsilon_m > 0.0 &&
            occlusion_epsilon_m <= 1e-2,
        "occlusion_epsilon_m", occlusion_epsilon_m, "must be in (0, 0.01]");
  return problems;
}

ContourProjector::ContourProjector(const cad::Mesh& mesh, const ContourOptions& options)
    : mesh_(Weld(mesh)), options_(options) {
  ThrowIfProblems("contour options", options_.Validate());
  const auto& v = mesh_.vertices();
  const auto& tris = mesh_.triangles();
  normals_.resize(tris.size());
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const Eigen::Vector3d n = (v[tris[i].b] - v[tris[i].a]).cross(v[tris[i].c] - v[tris[i].a]);
    normals_[i] = n.norm() > 1e-300 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::Zero();
  }
  // Edge graph: each undirected vertex pair once, with its (first two) adjacent triangles.
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edge_of;
  std::vector<int> face_count;
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const std::uint32_t corners[3] = {tris[i].a, tris[i].b, tris[i].c};
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = corners[k];
      const std::uint32_t b = corners[(k + 1) % 3];
      const auto key = std::minmax(a, b);
      const auto [it, inserted] = edge_of.emplace(key, static_cast<int>(edges_.size()));
      if (inserted) {
        Edge e;
        e.a = static_cast<int>(key.first);
        e.b = static_cast<int>(key.second);
        e.left = static_cast<int>(i);
        edges_.push_back(e);
        face_count.push_back(1);
      } else {
        Edge& e = edges_[it->second];
        if (face_count[it->second] == 1) e.right = static_cast<int>(i);
        ++face_count[it->second];
      }
    }
  }
  const double cos_threshold = std::cos(options_.feature_angle_deg * M_PI / 180.0);
  for (std::size_t i = 0; i < edges_.size(); ++i) {
    Edge& e = edges_[i];
    if (e.right < 0 || face_count[i] > 2) {  // boundary or non-manifold: always an edge
      e.feature = true;
      continue;
    }
    const Eigen::Vector3d& nl = normals_[e.left];
    const Eigen::Vector3d& nr = normals_[e.right];
    if (nl.isZero() || nr.isZero()) continue;
    e.feature = nl.dot(nr) < cos_threshold;  // dihedral angle above the threshold
  }
  // Deviation lines: the planes of the mesh (triangles with the same normal and offset,
  // quantised), and for each sharp convex edge the pair of its two planes.
  const auto plane_key = [&](int t) {
    const Eigen::Vector3d& n = normals_[t];
    const double offset = n.dot(v[tris[t].a]);
    return std::array<long, 4>{std::lround(n.x() * 200.0), std::lround(n.y() * 200.0),
                               std::lround(n.z() * 200.0), std::lround(offset * 2e4)};
  };
  std::map<std::array<long, 4>, int> plane_of;
  std::vector<double> plane_area;
  std::vector<int> triangle_plane(tris.size(), -1);
  for (std::size_t i = 0; i < tris.size(); ++i) {
    if (normals_[i].isZero()) continue;
    const auto [it, inserted] =
        plane_of.emplace(plane_key(static_cast<int>(i)), static_cast<int>(plane_area.size()));
    if (inserted) plane_area.push_back(0.0);
    triangle_plane[i] = it->second;
    plane_area[it->second] +=
        0.5 * (v[tris[i].b] - v[tris[i].a]).cross(v[tris[i].c] - v[tris[i].a]).norm();
  }
  const double cos_sharp = std::cos(60.0 * M_PI / 180.0);
  for (std::size_t i = 0; i < edges_.size(); ++i) {
    Edge& e = edges_[i];
    if (!e.feature || e.right < 0 || face_count[i] > 2) continue;
    const Eigen::Vector3d& nl = normals_[e.left];
    const Eigen::Vector3d& nr = normals_[e.right];
    if (nl.isZero() || nr.isZero() || nl.dot(nr) > cos_sharp) continue;
    // Convex: the right triangle's far corner lies behind the left triangle's plane.
    const auto& tr = tris[e.right];
    const Eigen::Vector3d centroid = (v[tr.a] + v[tr.b] + v[tr.c]) / 3.0;
    if (nl.dot(centroid - v[e.a]) >= 0.0) continue;
    if ((nl + nr).norm() < 1e-9) continue;
    const int pl = triangle_plane[e.left];
    const int pr = triangle_plane[e.right];
    e.deviation_line = std::min(pl, pr) * static_cast<int>(plane_area.size()) + std::max(pl, pr);
    e.face_normal_a = nl;
    e.face_normal_b = nr;
  }
}

std::vector<std::pair<int, ContourKind>> ContourProjector::ContourEdges(
    const Eigen::Vector3d& centre_in_object) const {
  const auto& v = mesh_.vertices();
  const auto& tris = mesh_.triangles();
  const auto facing = [&](int t) { return normals_[t].dot(centre_in_object - v[tris[t].a]) > 0.0; };
  std::vector<std::pair<int, ContourKind>> result;
  for (std::size_t i = 0; i < edges_.size(); ++i) {
    const Edge& e = edges_[i];
    if (e.right < 0) {
      result.emplace_back(static_cast<int>(i), ContourKind::kFeature);
      continue;
    }
    const bool fl = facing(e.left);
    const bool fr = facing(e.right);
    // Both faces turned away: behind the surface (hidden for a closed mesh).
    if (!fl && !fr) continue;
    if (fl != fr) {
      result.emplace_back(static_cast<int>(i), ContourKind::kSilhouette);
    } else if (e.feature) {
      result.emplace_back(static_cast<int>(i), ContourKind::kFeature);
    }
  }
  return result;
}

bool ContourProjector::Visible(const Eigen::Vector3d& p_object,
                               const Eigen::Vector3d& centre_in_object) const {
  if (!options_.remove_hidden) return true;
  Eigen::Vector3d direction = centre_in_object - p_object;
  const double distance = direction.norm();
  if (!(distance > 2.0 * options_.occlusion_epsilon_m)) return false;
  direction /= distance;
  // The ray starts on the edge, so both adjacent faces are hit at t = 0 (or, for a concave
  // silhouette, the ray runs into the material and hits something further on): starting the
  // visibility interval at epsilon excludes exactly the faces the edge lies on.
  return !mesh_.Occluded(p_object, direction, options_.occlusion_epsilon_m,
                         distance - options_.occlusion_epsilon_m);
}

namespace {

struct EdgeSample {
  bool visible = false;
  ContourSample sample;
};

}  // namespace

std::vector<ContourSample> ContourProjector::Samples(const CameraModel& camera,
                                                     const Pose& camera_from_object,
                                                     double spacing_px) const {
  const double step = spacing_px > 0.0 ? spacing_px : options_.sample_step_px;
  const Eigen::Isometry3d& t_co = camera_from_object.isometry();
  const Eigen::Matrix3d r_co = t_co.linear();
  const Eigen::Vector3d centre = camera_from_object.inverse().translation();
  const auto& v = mesh_.vertices();
  std::vector<ContourSample> samples;
  for (const auto& [edge_index, kind] : ContourEdges(centre)) {
    const Edge& e = edges_[edge_index];
    const Eigen::Vector3d& a = v[e.a];
    const Eigen::Vector3d& b = v[e.b];
    const auto pa = camera.Project(t_co * a);
    const auto pb = camera.Project(t_co * b);
    double length_px;
    if (pa && pb) {
      length_px = (*pa - *pb).norm();
    } else {
      length_px = step * (b - a).norm() / kFallbackStepM;
    }
    const int n = std::clamp(static_cast<int>(std::ceil(length_px / step)), 1, kMaxSamplesPerEdge);
    const Eigen::Vector3d tangent_camera = r_co * (b - a);
    for (int i = 0; i < n; ++i) {
      const double t = (i + 0.5) / n;  // segment midpoints: shared vertices give no duplicates
      const Eigen::Vector3d p = a + t * (b - a);
      const Eigen::Vector3d p_c = t_co * p;
      const auto pixel = camera.Project(p_c);
      if (!pixel || !camera.Contains(*pixel)) continue;
      const Eigen::Vector2d tangent_px = camera.ProjectionJacobian(p_c) * tangent_camera;
      if (!(tangent_px.norm() > 1e-9)) continue;  // edge seen end-on
      if (!Visible(p, centre)) continue;
      ContourSample s;
      s.point_object_m = p;
      s.pixel = *pixel;
      s.normal = Perpendicular(tangent_px.normalized());
      s.kind = kind;
      s.edge = edge_index;
      s.deviation_line = e.deviation_line;
      s.face_normal_a = e.face_normal_a;
      s.face_normal_b = e.face_normal_b;
      samples.push_back(s);
    }
  }
  return samples;
}

std::vector<ContourPolyline> ContourProjector::Project(const CameraModel& camera,
                                                       const Pose& camera_from_object) const {
  const double step = options_.sample_step_px;
  const Eigen::Isometry3d& t_co = camera_from_object.isometry();
  const Eigen::Vector3d centre = camera_from_object.inverse().translation();
  const auto& v = mesh_.vertices();
  // Visible runs of each contour edge; a run that reaches an end of its edge remembers the
  // vertex so that runs of chained edges can be joined.
  struct Run {
    ContourKind kind;
    std::vector<Eigen::Vector2d> points;
    int start_vertex = -1;  // vertex at points.front(), or -1 when the run starts mid-edge
    int end_vertex = -1;
  };
  std::vector<Run> runs;
  constexpr double kEndInset = 1e-4;  // end samples just inside the edge (not on the vertex)
  for (const auto& [edge_index, kind] : ContourEdges(centre)) {
    const Edge& e = edges_[edge_index];
    const Eigen::Vector3d& a = v[e.a];
    const Eigen::Vector3d& b = v[e.b];
    const auto pa = camera.Project(t_co * a);
    const auto pb = camera.Project(t_co * b);
    const double length_px =
        (pa && pb) ? (*pa - *pb).norm() : step * (b - a).norm() / kFallbackStepM;
    const int n = std::clamp(static_cast<int>(std::ceil(length_px / step)), 1, kMaxSamplesPerEdge);
    Run current{kind, {}, -1, -1};
    const auto flush = [&](int end_vertex) {
      if (current.points.size() >= 2) {
        current.end_vertex = end_vertex;
        runs.push_back(current);
      }
      current = Run{kind, {}, -1, -1};
    };
    for (int i = 0; i <= n; ++i) {
      const double t = std::clamp(static_cast<double>(i) / n, kEndInset, 1.0 - kEndInset);
      const Eigen::Vector3d p = a + t * (b - a);
      const auto pixel = camera.Project(t_co * p);
      const bool visible = pixel && camera.Contains(*pixel) && Visible(p, centre);
      if (!visible) {
        flush(-1);
        continue;
      }
      if (current.points.empty()) current.start_vertex = (i == 0) ? e.a : -1;
      current.points.push_back(*pixel);
    }
    flush(e.b);
  }
  // Join runs that meet at a vertex shared by exactly two run ends of the same kind.
  std::unordered_map<int, std::vector<std::pair<int, bool>>> ends;  // vertex -> (run, at_end)
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (runs[i].start_vertex >= 0) ends[runs[i].start_vertex].emplace_back(int(i), false);
    if (runs[i].end_vertex >= 0) ends[runs[i].end_vertex].emplace_back(int(i), true);
  }
  std::vector<bool> used(runs.size(), false);
  const auto next_run = [&](int vertex, int from_run, ContourKind kind) -> std::pair<int, bool> {
    if (vertex < 0) return {-1, false};
    const auto it = ends.find(vertex);
    if (it == ends.end() || it->second.size() != 2) return {-1, false};
    for (const auto& [run, at_end] : it->second) {
      if (run != from_run && !used[run] && runs[run].kind == kind) return {run, at_end};
    }
    return {-1, false};
  };
  std::vector<ContourPolyline> polylines;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (used[i]) continue;
    used[i] = true;
    const ContourKind kind = runs[i].kind;
    std::deque<Eigen::Vector2d> chain(runs[i].points.begin(), runs[i].points.end());
    // Grows the chain at its back (from the run's end) or its front (from its start) through the
    // runs that meet at shared vertices; a run entered at its end is walked in reverse.
    const auto extend = [&](int vertex, bool at_back) {
      int run = static_cast<int>(i);
      while (true) {
        const auto [next, at_end] = next_run(vertex, run, kind);
        if (next < 0) return;
        used[next] = true;
        const auto& pts = runs[next].points;
        const auto where = at_back ? chain.end() : chain.begin();
        if (at_end == at_back) {
          chain.insert(where, pts.rbegin(), pts.rend());
        } else {
          chain.insert(where, pts.begin(), pts.end());
        }
        vertex = at_end ? runs[next].start_vertex : runs[next].end_vertex;
        run = next;
      }
    };
    extend(runs[i].end_vertex, true);
    extend(runs[i].start_vertex, false);
    ContourPolyline polyline;
    polyline.kind = kind;
    polyline.points_px.assign(chain.begin(), chain.end());
    polylines.push_back(std::move(polyline));
  }
  return polylines;
}

}  // namespace waymark::detection
