// SPDX-License-Identifier: GPL-3.0-or-later
// Model creation of shape-based 3D matching (thesis 4.3.1, Figures 42–44): views on a sphere inside
// the pose range, each rendered as a 3-channel normal image whose multi-channel gradient gives the
// view's edge points per pyramid level, and the view hierarchy built by merging similar
// neighbouring views level by level. Files and the cache: shape_model_io.cc.
#include "engine/detection/shape_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "engine/core/errors.h"
#include "engine/core/validation.h"
#include "engine/detection/normal_image_impl.h"

namespace waymark::detection {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
// The level-0 normal image is rendered at this many samples per pixel and axis and averaged, so
// edges get subpixel positions (a step lands within 1 / (2 kSupersampling) px).
constexpr int kSupersampling = 2;
// Both sides of an edge point are looked up this far along its normal (px at its level) to tell
// a sharp edge or the silhouette from the inside of one smooth surface.
constexpr double kSideOffsetPx = 1.5;
// Two views are neighbours when their directions are this many angular steps apart or less.
constexpr double kNeighbourSteps = 1.6;
constexpr std::size_t kMaxViews = 60000;  // larger samplings are refused (options too fine)
// Largest angle between neighbouring view directions (rad, 3°), whatever view_step_px gives.
constexpr double kMaxViewStepRad = 3.0 * kDegToRad;

// ---- mesh preparation ----------------------------------------------------------------------

// Smooth patches: faces joined across manifold edges whose face normals differ by less than
// min_face_angle_deg share a patch (a tessellated cylinder wall or a rounded edge is one patch).
// Labels are the smallest face index of the patch (deterministic).
// closed_outward: every edge has exactly two faces that traverse it in opposite directions and the
// enclosed volume is positive (back faces may then be culled).
std::vector<int> SmoothPatches(const cad::Mesh& mesh, const std::vector<Eigen::Vector3d>& normals,
                               double min_face_angle_deg, bool* closed_outward) {
  const auto& vertices = mesh.vertices();
  const auto& triangles = mesh.triangles();
  // Weld coincident vertices (STL files repeat them per face).
  constexpr double kWeldM = 1e-8;
  std::map<std::array<std::int64_t, 3>, int> weld;
  std::vector<int> welded(vertices.size());
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const std::array<std::int64_t, 3> key = {std::llround(vertices[i].x() / kWeldM),
                                             std::llround(vertices[i].y() / kWeldM),
                                             std::llround(vertices[i].z() / kWeldM)};
    welded[i] = weld.emplace(key, static_cast<int>(weld.size())).first->second;
  }
  std::unordered_map<std::uint64_t, std::vector<int>> edge_faces;
  std::unordered_map<std::uint64_t, int> edge_direction;  // +1 per a->b with a < b, -1 per b->a
  edge_faces.reserve(triangles.size() * 2);
  const auto edge_key = [](int a, int b) {
    if (a > b) std::swap(a, b);
    return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
  };
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const int ids[3] = {welded[triangles[t].a], welded[triangles[t].b], welded[triangles[t].c]};
    for (int i = 0; i < 3; ++i) {
      if (ids[i] == ids[(i + 1) % 3]) continue;
      const std::uint64_t key = edge_key(ids[i], ids[(i + 1) % 3]);
      edge_faces[key].push_back(static_cast<int>(t));
      edge_direction[key] += ids[i] < ids[(i + 1) % 3] ? 1 : -1;
    }
  }
  std::vector<int> parent(triangles.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  const auto find = [&parent](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  bool closed = true;
  for (const auto& [key, faces] : edge_faces)
    closed = closed && faces.size() == 2 && edge_direction[key] == 0;
  *closed_outward = closed && mesh.Volume() > 0.0;
  const double min_cos = std::cos(min_face_angle_deg * kDegToRad);
  for (const auto& [key, faces] : edge_faces) {
    if (faces.size() != 2) continue;  // boundary or non-manifold: always an edge
    const Eigen::Vector3d& n0 = normals[faces[0]];
    const Eigen::Vector3d& n1 = normals[faces[1]];
    if (n0.isZero() || n1.isZero() || n0.dot(n1) <= min_cos) continue;
    const int a = find(faces[0]);
    const int b = find(faces[1]);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  std::vector<int> patch(triangles.size());
  for (std::size_t i = 0; i < patch.size(); ++i) patch[i] = find(static_cast<int>(i));
  return patch;
}

struct PreparedMesh {
  const cad::Mesh* mesh = nullptr;
  std::vector<Eigen::Vector3d> face_normals;
  std::vector<int> patch;       // per face
  bool closed_outward = false;  // back faces may be culled
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();
  double radius_m = 0.0;  // largest vertex distance from the reference
};

PreparedMesh PrepareMesh(const cad::Mesh& mesh, double min_face_angle_deg) {
  PreparedMesh prepared;
  prepared.mesh = &mesh;
  prepared.face_normals = internal::FaceNormals(mesh);
  prepared.patch =
      SmoothPatches(mesh, prepared.face_normals, min_face_angle_deg, &prepared.closed_outward);
  const Eigen::Vector3d lo = mesh.BoundsMin();
  const Eigen::Vector3d hi = mesh.BoundsMax();
  prepared.reference = 0.5 * (lo + hi);
  for (const Eigen::Vector3d& v : mesh.vertices())
    prepared.radius_m = std::max(prepared.radius_m, (v - prepared.reference).norm());
  return prepared;
}

// ---- views ---------------------------------------------------------------------------------

// Camera looking at `reference` from longitude/latitude/distance, roll 0: the top view's frame
// (x_c = +x, y_c = -y, z_c = -z) carried by the shortest rotation from +z to the view direction.
Pose ViewPose(double longitude_deg, double latitude_deg, double distance_m,
              const Eigen::Vector3d& reference) {
  const double lon = longitude_deg * kDegToRad;
  const double lat = latitude_deg * kDegToRad;
  const Eigen::Vector3d u(std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon),
                          std::sin(lat));
  const Eigen::Matrix3d q =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), u).toRotationMatrix();
  Eigen::Matrix3d object_from_camera;
  object_from_camera.col(0) = q * Eigen::Vector3d::UnitX();
  object_from_camera.col(1) = -(q * Eigen::Vector3d::UnitY());
  object_from_camera.col(2) = -u;
  const Eigen::Matrix3d camera_from_object = object_from_camera.transpose();
  const Eigen::Vector3d position = reference + distance_m * u;
  return Pose(camera_from_object, -(camera_from_object * position));
}

struct Direction {
  double longitude_deg = 0.0, latitude_deg = 0.0;
  Eigen::Vector3d unit = Eigen::Vector3d::UnitZ();
};

// Rings of latitude from the top down, longitudes spaced step_rad along each ring.
std::vector<Direction> SampleDirections(const PoseRange& range, double step_rad) {
  std::vector<Direction> directions;
  const double lat_lo = range.latitude_min_deg * kDegToRad;
  const double lat_hi = range.latitude_max_deg * kDegToRad;
  const int rings =
      lat_hi - lat_lo < 1e-12 ? 1 : static_cast<int>(std::ceil((lat_hi - lat_lo) / step_rad)) + 1;
  const double lon_span = (range.longitude_max_deg - range.longitude_min_deg) * kDegToRad;
  const bool periodic = lon_span >= 2.0 * kPi - 1e-9;
  for (int r = 0; r < rings; ++r) {
    const double lat =
        rings == 1 ? 0.5 * (lat_lo + lat_hi) : lat_hi - (lat_hi - lat_lo) * r / (rings - 1);
    const double ring_cos = std::cos(lat);
    std::vector<double> longitudes;
    if (ring_cos < 1e-9) {
      longitudes.push_back(
          periodic ? 0.0 : 0.5 * (range.longitude_min_deg + range.longitude_max_deg) * kDegToRad);
    } else if (periodic) {
      const int n = std::max(1, static_cast<int>(std::ceil(2.0 * kPi * ring_cos / step_rad)));
      for (int i = 0; i < n; ++i)
        longitudes.push_back(range.longitude_min_deg * kDegToRad + 2.0 * kPi * i / n);
    } else {
      const double arc = lon_span * ring_cos;
      const int n = arc < 1e-12 ? 1 : static_cast<int>(std::ceil(arc / step_rad)) + 1;
      for (int i = 0; i < n; ++i) {
        longitudes.push_back(n == 1 ? 0.5 * (range.longitude_min_deg + range.longitude_max_deg) *
                                          kDegToRad
                                    : range.longitude_min_deg * kDegToRad + lon_span * i / (n - 1));
      }
    }
    for (const double lon : longitudes) {
      Direction d;
      d.longitude_deg = lon / kDegToRad;
      d.latitude_deg = lat / kDegToRad;
      d.unit = Eigen::Vector3d(std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon),
                               std::sin(lat));
      directions.push_back(d);
    }
  }
  return directions;
}

// Distances at the centres of equal log-distance bins no wider than log_step.
std::vector<double> SampleDistances(const PoseRange& range, double log_step) {
  const double span = std::log(range.distance_max_m / range.distance_min_m);
  const int n = std::max(1, static_cast<int>(std::ceil(span / log_step - 1e-9)));
  std::vector<double> distances;
  for (int i = 0; i < n; ++i)
    distances.push_back(range.distance_min_m * std::exp(span * (i + 0.5) / n));
  return distances;
}

// ---- edge points of one view -----------------------------------------------------------------

struct LevelImage {
  int width = 0, height = 0;
  double cx = 0.0, cy = 0.0;  // the reference point's projection, pixels of this level
  std::vector<Eigen::Vector3f> normals;
};

void Downsample(const LevelImage& fine, LevelImage& coarse) {
  coarse.width = fine.width / 2;
  coarse.height = fine.height / 2;
  coarse.cx = (fine.cx - 0.5) / 2.0;
  coarse.cy = (fine.cy - 0.5) / 2.0;
  coarse.normals.resize(static_cast<std::size_t>(coarse.width) * coarse.height);
  for (int y = 0; y < coarse.height; ++y) {
    const Eigen::Vector3f* r0 = &fine.normals[static_cast<std::size_t>(2 * y) * fine.width];
    const Eigen::Vector3f* r1 = r0 + fine.width;
    for (int x = 0; x < coarse.width; ++x) {
      coarse.normals[static_cast<std::size_t>(y) * coarse.width + x] =
          0.25f * (r0[2 * x] + r0[2 * x + 1] + r1[2 * x] + r1[2 * x + 1]);
    }
  }
}

// Everything the edge extraction needs to look at the supersampled render.
struct RenderedView {
  internal::FaceBuffer buffer;  // supersampled level 0
  const std::vector<int>* patch = nullptr;

  // Index into the supersampled buffer of a point at pyramid level `level` (pixel centres are at
  // integers at every level); -1 outside.
  std::ptrdiff_t Index(double level_x, double level_y, int level) const {
    const double scale = std::ldexp(1.0, level);
    const double x0 = scale * level_x + 0.5 * (scale - 1.0);
    const double y0 = scale * level_y + 0.5 * (scale - 1.0);
    const long xs = std::lround(kSupersampling * x0 + 0.5 * (kSupersampling - 1));
    const long ys = std::lround(kSupersampling * y0 + 0.5 * (kSupersampling - 1));
    if (xs < 0 || ys < 0 || xs >= buffer.width || ys >= buffer.height) return -1;
    return static_cast<std::ptrdiff_t>(ys) * buffer.width + xs;
  }
  int Face(std::ptrdiff_t index) const { return index < 0 ? -1 : buffer.FaceAt(index); }
  float InverseDepth(std::ptrdiff_t index) const {
    return index < 0 ? 0.0f : buffer.inverse_depth[index];
  }
};

// Buffers of one worker thread, reused from view to view (fresh multi-megabyte buffers per view
// cost more in page faults than the rendering itself).
struct Workspace {
  RenderedView view;
  std::vector<LevelImage> images;  // per pyramid level
  std::vector<std::uint8_t> changed;
  std::vector<float> amplitude, dir_x, dir_y;
};

float Bilinear(const std::vector<float>& image, int width, int height, double x, double y) {
  if (x < 0.0 || y < 0.0 || x > width - 1.0 || y > height - 1.0) return 0.0f;
  const int x0 = std::min(static_cast<int>(x), width - 2);
  const int y0 = std::min(static_cast<int>(y), height - 2);
  const float fx = static_cast<float>(x - x0);
  const float fy = static_cast<float>(y - y0);
  const float* r0 = &image[static_cast<std::size_t>(y0) * width + x0];
  const float* r1 = r0 + width;
  return (1.0f - fy) * ((1.0f - fx) * r0[0] + fx * r0[1]) + fy * ((1.0f - fx) * r1[0] + fx * r1[1]);
}

// Edge points of one pyramid level (thesis Figure 43): amplitude = square root of the largest
// eigenvalue of the 3-channel structure tensor of Sobel / 4 derivatives (a step between normals
// n1 and n2 has amplitude |n1 - n2|; the silhouette 1), direction = its eigenvector; non-maximum
// suppression along it with a parabolic subpixel peak; points between two places of one smooth
// patch dropped. Coordinates relative to the reference point's projection.
std::vector<ModelPoint> LevelEdges(const LevelImage& image, int level, double min_contrast,
                                   Workspace& ws) {
  const RenderedView& view = ws.view;
  const int w = image.width;
  const int h = image.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  // Active pixels: a 3x3 neighbourhood that is not constant (most of the image is one face or
  // background and has no gradient).
  std::vector<std::uint8_t>& changed = ws.changed;
  changed.assign(n, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      const bool right = x + 1 < w && image.normals[i] != image.normals[i + 1];
      const bool down = y + 1 < h && image.normals[i] != image.normals[i + w];
      if (right || down) changed[i] = 1;
    }
  }
  std::vector<float>& amplitude = ws.amplitude;
  std::vector<float>& dir_x = ws.dir_x;
  std::vector<float>& dir_y = ws.dir_y;
  amplitude.assign(n, 0.0f);
  dir_x.resize(n);
  dir_y.resize(n);
  for (int y = 1; y + 1 < h; ++y) {
    for (int x = 1; x + 1 < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      if (!(changed[i] | changed[i - 1] | changed[i - w] | changed[i - w - 1] | changed[i + 1] |
            changed[i + w] | changed[i - w + 1] | changed[i + w - 1]))
        continue;
      const Eigen::Vector3f* p = &image.normals[i];
      const Eigen::Vector3f gx =
          0.25f * ((p[-w + 1] + 2.0f * p[1] + p[w + 1]) - (p[-w - 1] + 2.0f * p[-1] + p[w - 1]));
      const Eigen::Vector3f gy =
          0.25f * ((p[w - 1] + 2.0f * p[w] + p[w + 1]) - (p[-w - 1] + 2.0f * p[-w] + p[-w + 1]));
      const float gxx = gx.squaredNorm();
      const float gyy = gy.squaredNorm();
      const float gxy = gx.dot(gy);
      const float half_diff = 0.5f * (gxx - gyy);
      const float root = std::sqrt(half_diff * half_diff + gxy * gxy);
      const float lambda = 0.5f * (gxx + gyy) + root;
      if (lambda <= 0.0f) continue;
      amplitude[i] = std::sqrt(lambda);
      const float angle = 0.5f * std::atan2(2.0f * gxy, gxx - gyy);
      dir_x[i] = std::cos(angle);
      dir_y[i] = std::sin(angle);
    }
  }
  std::vector<ModelPoint> points;
  const float threshold = static_cast<float>(min_contrast);
  for (int y = 1; y + 1 < h; ++y) {
    for (int x = 1; x + 1 < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      const float a = amplitude[i];
      if (a < threshold) continue;
      const double gx = dir_x[i];
      const double gy = dir_y[i];
      const float before = Bilinear(amplitude, w, h, x - gx, y - gy);
      const float after = Bilinear(amplitude, w, h, x + gx, y + gy);
      if (!(a > before && a >= after)) continue;
      const float curvature = before - 2.0f * a + after;
      double t = curvature < 0.0f ? 0.5 * (before - after) / curvature : 0.0;
      t = std::clamp(t, -0.5, 0.5);
      const double px = x + t * gx;
      const double py = y + t * gy;
      // Both sides: one smooth patch on both means a curved surface, not an edge.
      const std::ptrdiff_t minus =
          view.Index(px - kSideOffsetPx * gx, py - kSideOffsetPx * gy, level);
      const std::ptrdiff_t plus =
          view.Index(px + kSideOffsetPx * gx, py + kSideOffsetPx * gy, level);
      const int face_minus = view.Face(minus);
      const int face_plus = view.Face(plus);
      if (face_minus >= 0 && face_plus >= 0 &&
          (*view.patch)[face_minus] == (*view.patch)[face_plus])
        continue;
      // Normal points towards the farther side (the background for the silhouette).
      const double sign = view.InverseDepth(plus) <= view.InverseDepth(minus) ? 1.0 : -1.0;
      ModelPoint point;
      point.x = static_cast<float>(px - image.cx);
      point.y = static_cast<float>(py - image.cy);
      point.dx = static_cast<float>(sign * gx);
      point.dy = static_cast<float>(sign * gy);
      points.push_back(point);
    }
  }
  return points;
}

// Evenly thinned to at most max_points: greedy in raster order, a point is kept when no kept
// point is closer than the spacing, which grows until the count fits.
std::vector<ModelPoint> Thin(const std::vector<ModelPoint>& points, int max_points) {
  if (static_cast<int>(points.size()) <= max_points) return points;
  float min_x = points[0].x, min_y = points[0].y, max_x = min_x, max_y = min_y;
  for (const ModelPoint& p : points) {
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y);
    max_y = std::max(max_y, p.y);
  }
  double spacing = std::max(1.0, static_cast<double>(points.size()) / max_points);
  for (;;) {
    const int gw = static_cast<int>((max_x - min_x) / spacing) + 1;
    const int gh = static_cast<int>((max_y - min_y) / spacing) + 1;
    std::vector<std::vector<int>> grid(static_cast<std::size_t>(gw) * gh);
    std::vector<ModelPoint> kept;
    const double spacing2 = spacing * spacing;
    for (const ModelPoint& p : points) {
      const int gx = static_cast<int>((p.x - min_x) / spacing);
      const int gy = static_cast<int>((p.y - min_y) / spacing);
      bool near = false;
      for (int yy = std::max(0, gy - 1); yy <= std::min(gh - 1, gy + 1) && !near; ++yy) {
        for (int xx = std::max(0, gx - 1); xx <= std::min(gw - 1, gx + 1) && !near; ++xx) {
          for (const int k : grid[static_cast<std::size_t>(yy) * gw + xx]) {
            const double ddx = kept[k].x - p.x;
            const double ddy = kept[k].y - p.y;
            if (ddx * ddx + ddy * ddy < spacing2) {
              near = true;
              break;
            }
          }
        }
      }
      if (near) continue;
      grid[static_cast<std::size_t>(gy) * gw + gx].push_back(static_cast<int>(kept.size()));
      kept.push_back(p);
    }
    if (static_cast<int>(kept.size()) <= max_points) return kept;
    spacing *= 1.1;
  }
}

struct ViewEdges {
  std::vector<std::vector<ModelPoint>> levels;  // thinned, per level
  std::vector<std::vector<ModelPoint>> dense;   // all points per level (for view similarity)
};

ViewEdges ExtractViewEdges(const PreparedMesh& prepared, const Pose& camera_from_object,
                           const Intrinsics& intrinsics, const ShapeModelOptions& options,
                           Workspace& ws) {
  const int levels = options.pyramid_levels;
  // Region of interest: the projected mesh with a margin, the reference point (on the optical
  // axis) at an integer pixel, sides a multiple of 2^(levels-1). Every vertex is in front of the
  // camera (the nearest distance exceeds the mesh's radius about the reference point).
  double u_min = 0.0, u_max = 0.0, v_min = 0.0, v_max = 0.0;
  for (const Eigen::Vector3d& vertex : prepared.mesh->vertices()) {
    const Eigen::Vector3d p = camera_from_object * vertex;
    const double x = p.x() / p.z();
    const double y = p.y() / p.z();
    const double u = intrinsics.fx * x + intrinsics.skew * y;
    const double v = intrinsics.fy * y;
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
  }
  const int block = 1 << (levels - 1);
  const double margin = 3.0 * block + 4.0;
  const auto round_up = [block](double value) {
    return static_cast<int>(std::ceil(value / block)) * block;
  };
  const int cx0 = static_cast<int>(std::ceil(-u_min + margin));
  const int cy0 = static_cast<int>(std::ceil(-v_min + margin));
  const int width0 = round_up(cx0 + u_max + margin);
  const int height0 = round_up(cy0 + v_max + margin);

  RenderedView& view = ws.view;
  view.patch = &prepared.patch;
  constexpr int s = kSupersampling;
  const internal::Pinhole pinhole{s * intrinsics.fx,
                                  s * intrinsics.fy,
                                  s * cx0 + 0.5 * (s - 1),
                                  s * cy0 + 0.5 * (s - 1),
                                  s * intrinsics.skew,
                                  s * width0,
                                  s * height0};
  internal::RasterizeFaces(*prepared.mesh, camera_from_object, pinhole, prepared.closed_outward,
                           &view.buffer);
  const std::vector<Eigen::Vector3f> normals =
      internal::CameraFacingNormals(*prepared.mesh, prepared.face_normals, camera_from_object);

  ws.images.resize(levels);
  LevelImage& image = ws.images[0];
  image.width = width0;
  image.height = height0;
  image.cx = cx0;
  image.cy = cy0;
  image.normals.resize(static_cast<std::size_t>(width0) * height0);
  const float weight = 1.0f / (s * s);
  for (int y = 0; y < height0; ++y) {
    for (int x = 0; x < width0; ++x) {
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (int sy = 0; sy < s; ++sy) {
        const std::size_t row = static_cast<std::size_t>(s * y + sy) * view.buffer.width;
        for (int sx = 0; sx < s; ++sx) {
          const int face = view.buffer.FaceAt(row + s * x + sx);
          if (face >= 0) sum += normals[face];
        }
      }
      image.normals[static_cast<std::size_t>(y) * width0 + x] = weight * sum;
    }
  }

  ViewEdges edges;
  edges.levels.resize(levels);
  edges.dense.resize(levels);
  for (int level = 0; level < levels; ++level) {
    if (level > 0) Downsample(ws.images[level - 1], ws.images[level]);
    std::vector<ModelPoint> points = LevelEdges(ws.images[level], level, options.min_contrast, ws);
    if (static_cast<int>(points.size()) < options.min_points_per_level) continue;
    edges.levels[level] = Thin(points, options.max_points_per_view);
    if (level > 0) edges.dense[level] = std::move(points);
  }
  return edges;
}

// ---- view similarity and hierarchy -----------------------------------------------------------

// Directions of one view's dense points on a pixel grid, for the polarity-free score
// mean |cos| between another view's points and the nearest of them (3x3 tolerance).
class DirectionGrid {
 public:
  DirectionGrid(int x0, int y0, int width, int height)
      : x0_(x0),
        y0_(y0),
        width_(width),
        height_(height),
        dir_(static_cast<std::size_t>(width) * height, Eigen::Vector2f::Zero()) {}

  void Fill(const std::vector<ModelPoint>& points) {
    for (const std::size_t i : touched_) dir_[i] = Eigen::Vector2f::Zero();
    touched_.clear();
    for (const ModelPoint& p : points) {
      const int x = static_cast<int>(std::lround(p.x)) - x0_;
      const int y = static_cast<int>(std::lround(p.y)) - y0_;
      if (x < 0 || y < 0 || x >= width_ || y >= height_) continue;
      const std::size_t i = static_cast<std::size_t>(y) * width_ + x;
      dir_[i] = Eigen::Vector2f(p.dx, p.dy);
      touched_.push_back(i);
    }
  }

  double Score(const std::vector<ModelPoint>& points) const {
    if (points.empty()) return 0.0;
    double sum = 0.0;
    for (const ModelPoint& p : points) {
      const int x = static_cast<int>(std::lround(p.x)) - x0_;
      const int y = static_cast<int>(std::lround(p.y)) - y0_;
      float best = 0.0f;
      for (int yy = std::max(0, y - 1); yy <= std::min(height_ - 1, y + 1); ++yy) {
        for (int xx = std::max(0, x - 1); xx <= std::min(width_ - 1, x + 1); ++xx) {
          const Eigen::Vector2f& d = dir_[static_cast<std::size_t>(yy) * width_ + xx];
          best = std::max(best, std::abs(d.x() * p.dx + d.y() * p.dy));
        }
      }
      sum += best;
    }
    return sum / points.size();
  }

 private:
  int x0_, y0_, width_, height_;
  std::vector<Eigen::Vector2f> dir_;
  std::vector<std::size_t> touched_;
};

DirectionGrid MakeGrid(const std::vector<ViewEdges>& edges, int level) {
  float min_x = 0.0f, min_y = 0.0f, max_x = 0.0f, max_y = 0.0f;
  for (const ViewEdges& e : edges) {
    for (const ModelPoint& p : e.dense[level]) {
      min_x = std::min(min_x, p.x);
      max_x = std::max(max_x, p.x);
      min_y = std::min(min_y, p.y);
      max_y = std::max(max_y, p.y);
    }
  }
  const int x0 = static_cast<int>(std::floor(min_x)) - 2;
  const int y0 = static_cast<int>(std::floor(min_y)) - 2;
  return DirectionGrid(x0, y0, static_cast<int>(std::ceil(max_x)) - x0 + 3,
                       static_cast<int>(std::ceil(max_y)) - y0 + 3);
}

struct Sampling {
  std::vector<Direction> directions;
  std::vector<double> distances;
  double step_rad = 0.0;
};

// Leaf-view neighbours: directions within kNeighbourSteps steps at one distance, or the same
// direction at the next distance.
std::vector<std::vector<int>> LeafNeighbours(const Sampling& sampling) {
  const int nd = static_cast<int>(sampling.directions.size());
  const int nz = static_cast<int>(sampling.distances.size());
  std::vector<std::vector<int>> direction_neighbours(nd);
  const double min_cos = std::cos(kNeighbourSteps * sampling.step_rad);
  for (int i = 0; i < nd; ++i) {
    for (int j = i + 1; j < nd; ++j) {
      if (sampling.directions[i].unit.dot(sampling.directions[j].unit) >= min_cos) {
        direction_neighbours[i].push_back(j);
        direction_neighbours[j].push_back(i);
      }
    }
  }
  std::vector<std::vector<int>> neighbours(static_cast<std::size_t>(nd) * nz);
  for (int z = 0; z < nz; ++z) {
    for (int i = 0; i < nd; ++i) {
      std::vector<int>& list = neighbours[static_cast<std::size_t>(z) * nd + i];
      for (const int j : direction_neighbours[i]) list.push_back(z * nd + j);
      if (z > 0) list.push_back((z - 1) * nd + i);
      if (z + 1 < nz) list.push_back((z + 1) * nd + i);
      std::sort(list.begin(), list.end());
    }
  }
  return neighbours;
}

// Merges the views of hierarchy level `level - 1` (nodes; each stands for the leaf source[node])
// into clusters at `level`: seeds in order; a cluster grows through neighbours whose similarity
// to the seed at this pyramid level is at least merge_similarity (thesis 4.3.1: merged until the
// highest similarity is below T_merge; the coarser level relaxes the constraint by itself).
struct Clustering {
  std::vector<int> cluster_of;            // per node
  std::vector<std::vector<int>> members;  // per cluster, nodes in order
};

Clustering MergeLevel(const std::vector<int>& source_leaf,
                      const std::vector<std::vector<int>>& neighbours,
                      const std::vector<ViewEdges>& edges, int level, double merge_similarity,
                      DirectionGrid& seed_grid, DirectionGrid& other_grid,
                      const CancellationToken& cancel) {
  const int n = static_cast<int>(source_leaf.size());
  Clustering result;
  result.cluster_of.assign(n, -1);
  std::vector<int> tried(n, -1);  // seed that last rejected the node
  for (int seed = 0; seed < n; ++seed) {
    if (result.cluster_of[seed] >= 0) continue;
    cancel.ThrowIfCancelled();
    const int cluster = static_cast<int>(result.members.size());
    result.members.push_back({seed});
    result.cluster_of[seed] = cluster;
    const ViewEdges& seed_edges = edges[source_leaf[seed]];
    seed_grid.Fill(seed_edges.dense[level]);
    std::vector<int> queue = {seed};
    for (std::size_t q = 0; q < queue.size(); ++q) {
      for (const int other : neighbours[queue[q]]) {
        if (result.cluster_of[other] >= 0 || tried[other] == seed) continue;
        tried[other] = seed;
        const ViewEdges& other_edges = edges[source_leaf[other]];
        other_grid.Fill(other_edges.dense[level]);
        const double similarity = std::min(seed_grid.Score(other_edges.levels[level]),
                                           other_grid.Score(seed_edges.levels[level]));
        if (similarity < merge_similarity) continue;
        result.cluster_of[other] = cluster;
        result.members[cluster].push_back(other);
        queue.push_back(other);
      }
    }
    std::sort(result.members[cluster].begin(), result.members[cluster].end());
  }
  return result;
}

}  // namespace

// ---- options -----------------------------------------------------------------------------------

std::vector<std::string> PoseRange::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(longitude_min_deg >= -180.0 && longitude_min_deg <= 180.0, "longitude_min_deg",
        longitude_min_deg, "must be in [-180, 180]");
  check(longitude_max_deg >= -180.0 && longitude_max_deg <= 180.0, "longitude_max_deg",
        longitude_max_deg, "must be in [-180, 180]");
  check(longitude_max_deg >= longitude_min_deg, "longitude_max_deg", longitude_max_deg,
        "must be >= longitude_min_deg");
  check(latitude_min_deg > -90.0 && latitude_min_deg <= 90.0, "latitude_min_deg", latitude_min_deg,
        "must be in (-90, 90]");
  check(latitude_max_deg > -90.0 && latitude_max_deg <= 90.0, "latitude_max_deg", latitude_max_deg,
        "must be in (-90, 90]");
  check(latitude_max_deg >= latitude_min_deg, "latitude_max_deg", latitude_max_deg,
        "must be >= latitude_min_deg");
  check(distance_min_m > 0.0 && std::isfinite(distance_min_m), "distance_min_m", distance_min_m,
        "must be > 0");
  check(distance_max_m >= distance_min_m && std::isfinite(distance_max_m), "distance_max_m",
        distance_max_m, "must be >= distance_min_m");
  check(roll_min_deg >= -180.0 && roll_min_deg <= 180.0, "roll_min_deg", roll_min_deg,
        "must be in [-180, 180]");
  check(roll_max_deg >= -180.0 && roll_max_deg <= 180.0, "roll_max_deg", roll_max_deg,
        "must be in [-180, 180]");
  check(roll_max_deg >= roll_min_deg, "roll_max_deg", roll_max_deg, "must be >= roll_min_deg");
  return problems;
}

PoseRange DemoPartPoseRange() {
  PoseRange range;
  range.longitude_min_deg = -180.0;
  range.longitude_max_deg = 180.0;
  range.latitude_min_deg = 60.0;
  range.latitude_max_deg = 90.0;
  range.distance_min_m = 0.42;
  range.distance_max_m = 0.50;
  range.roll_min_deg = -180.0;
  range.roll_max_deg = 180.0;
  return range;
}

std::vector<std::string> ShapeModelOptions::Validate() const {
  std::vector<std::string> problems;
  for (const std::string& problem : range.Validate()) problems.push_back("range." + problem);
  const ProblemCollector check{problems};
  check(pyramid_levels >= 1 && pyramid_levels <= 6, "pyramid_levels", pyramid_levels,
        "must be in [1, 6]");
  check(min_face_angle_deg >= 0.0 && min_face_angle_deg < 180.0, "min_face_angle_deg",
        min_face_angle_deg, "must be in [0, 180)");
  check(min_contrast > 0.0 && min_contrast <= 2.0, "min_contrast", min_contrast,
        "must be in (0, 2]");
  check(min_points_per_level >= 3, "min_points_per_level", min_points_per_level, "must be >= 3");
  check(view_step_px >= 0.5 && view_step_px <= 100.0, "view_step_px", view_step_px,
        "must be in [0.5, 100]");
  check(distance_step_px >= 0.5 && distance_step_px <= 1000.0, "distance_step_px", distance_step_px,
        "must be in [0.5, 1000]");
  check(merge_similarity > 0.0 && merge_similarity <= 1.0, "merge_similarity", merge_similarity,
        "must be in (0, 1]");
  check(max_points_per_view >= min_points_per_level, "max_points_per_view", max_points_per_view,
        "must be >= min_points_per_level");
  return problems;
}

std::size_t ShapeModel::PointCount() const {
  std::size_t count = 0;
  for (const ShapeView& view : views)
    for (const auto& level : view.levels) count += level.size();
  return count;
}

// ---- model creation ----------------------------------------------------------------------------

ShapeModel CreateShapeModel(const cad::Mesh& mesh, const std::string& cad_fingerprint,
                            const CameraModel& camera, const ShapeModelOptions& options,
                            ProgressSink& progress, const CancellationToken& cancel) {
  const auto start = std::chrono::steady_clock::now();
  ThrowIfProblems("shape model options", options.Validate());
  if (mesh.empty())
    ThrowBadInput("shape model: the CAD mesh has no triangles; import a part first");
  if (camera.width() <= 0 || camera.height() <= 0)
    ThrowBadInput("shape model: the camera has no image size; calibrate the camera first");

  const PreparedMesh prepared = PrepareMesh(mesh, options.min_face_angle_deg);
  if (!(prepared.radius_m > 0.0)) ThrowBadInput("shape model: the CAD mesh has no extent");
  if (options.range.distance_min_m <= 1.05 * prepared.radius_m) {
    ThrowBadInput("shape model: range.distance_min_m (" +
                  std::to_string(options.range.distance_min_m) +
                  " m) must exceed the part's radius (" + std::to_string(prepared.radius_m) +
                  " m) around its centre; check the pose range and the CAD unit");
  }
  const Intrinsics& k = camera.intrinsics();
  // Projected radius at the nearest distance: a view step of view_step_px / R rad moves the
  // outline by about view_step_px.
  const double radius_px = std::max(k.fx, k.fy) * prepared.radius_m / options.range.distance_min_m;
  Sampling sampling;
  // At most kMaxViewStepRad: at small image sizes (640 x 512: R ≈ 75 px) view_step_px alone
  // would space the views 6° apart, the nearest view's outline 3–4 px off the part, and the
  // level-0 score of the true part below min_score at many placements.
  sampling.step_rad = std::min(kMaxViewStepRad, options.view_step_px / radius_px);
  sampling.directions = SampleDirections(options.range, sampling.step_rad);
  sampling.distances = SampleDistances(options.range, options.distance_step_px / radius_px);
  const std::size_t view_count = sampling.directions.size() * sampling.distances.size();
  if (view_count > kMaxViews) {
    ThrowBadInput("shape model: the pose range needs " + std::to_string(view_count) +
                  " views (at most " + std::to_string(kMaxViews) +
                  "); raise view_step_px or distance_step_px, or narrow the pose range");
  }

  ShapeModel model;
  model.key = ShapeModelKey(cad_fingerprint, camera, options);
  model.cad_fingerprint = cad_fingerprint;
  model.camera = camera;
  model.options = options;
  model.reference_object_m = prepared.reference;
  model.views.resize(view_count);
  const int nd = static_cast<int>(sampling.directions.size());
  for (std::size_t i = 0; i < view_count; ++i) {
    const Direction& d = sampling.directions[i % nd];
    ShapeView& view = model.views[i];
    view.longitude_deg = d.longitude_deg;
    view.latitude_deg = d.latitude_deg;
    view.distance_m = sampling.distances[i / nd];
    view.camera_from_object =
        ViewPose(view.longitude_deg, view.latitude_deg, view.distance_m, prepared.reference);
  }

  // Leaf views in parallel; each thread writes only its own slots, so the result does not depend
  // on the thread count.
  std::vector<ViewEdges> edges(view_count);
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::atomic<bool> stop{false};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  const auto worker = [&] {
    Workspace workspace;
    for (;;) {
      if (stop.load() || cancel.IsCancelled()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= view_count) return;
      try {
        edges[i] =
            ExtractViewEdges(prepared, model.views[i].camera_from_object, k, options, workspace);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        stop = true;
        return;
      }
      const std::size_t finished = done.fetch_add(1) + 1;
      if (finished % 16 == 0 || finished == view_count) {
        progress.Report(0.9 * static_cast<double>(finished) / view_count,
                        "view " + std::to_string(finished) + " of " + std::to_string(view_count));
      }
    }
  };
  const unsigned thread_count = std::max(
      1u, std::min(std::thread::hardware_concurrency(), static_cast<unsigned>(view_count)));
  std::vector<std::thread> threads;
  for (unsigned t = 1; t < thread_count; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& thread : threads) thread.join();
  if (failure) std::rethrow_exception(failure);
  cancel.ThrowIfCancelled();

  // Hierarchy levels: the pyramid levels every leaf view has enough points on.
  int hierarchy_levels = options.pyramid_levels;
  for (std::size_t i = 0; i < view_count; ++i) {
    int usable = 0;
    while (usable < options.pyramid_levels && !edges[i].levels[usable].empty()) ++usable;
    if (usable == 0) {
      ThrowBadInput("shape model: view " + std::to_string(i) + " (longitude " +
                    std::to_string(model.views[i].longitude_deg) + "°, latitude " +
                    std::to_string(model.views[i].latitude_deg) + "°) has fewer than " +
                    std::to_string(options.min_points_per_level) +
                    " edge points at full resolution; lower min_contrast or check the CAD model");
    }
    hierarchy_levels = std::min(hierarchy_levels, usable);
  }
  for (std::size_t i = 0; i < view_count; ++i) {
    edges[i].levels.resize(options.pyramid_levels);
    for (int level = hierarchy_levels; level < options.pyramid_levels; ++level) {
      edges[i].levels[level].clear();
      edges[i].dense[level].clear();
    }
    model.views[i].levels = edges[i].levels;
  }

  // Merge level by level (thesis Figure 44).
  std::vector<int> nodes(view_count);  // views of the current hierarchy level
  std::vector<int> source_leaf(view_count);
  for (std::size_t i = 0; i < view_count; ++i) nodes[i] = source_leaf[i] = static_cast<int>(i);
  std::vector<std::vector<int>> neighbours = LeafNeighbours(sampling);
  for (int level = 1; level < hierarchy_levels; ++level) {
    progress.Report(0.9 + 0.1 * (level - 1) / hierarchy_levels,
                    "merging views, level " + std::to_string(level));
    DirectionGrid seed_grid = MakeGrid(edges, level);
    DirectionGrid other_grid = MakeGrid(edges, level);
    const Clustering clustering =
        MergeLevel(source_leaf, neighbours, edges, level, options.merge_similarity, seed_grid,
                   other_grid, cancel);
    std::vector<int> next_nodes, next_source;
    for (const std::vector<int>& members : clustering.members) {
      const int seed_view = nodes[members.front()];
      const int leaf = source_leaf[members.front()];
      ShapeView parent;
      parent.camera_from_object = model.views[seed_view].camera_from_object;
      parent.longitude_deg = model.views[seed_view].longitude_deg;
      parent.latitude_deg = model.views[seed_view].latitude_deg;
      parent.distance_m = model.views[seed_view].distance_m;
      parent.levels.resize(options.pyramid_levels);
      for (int l = level; l < hierarchy_levels; ++l) parent.levels[l] = edges[leaf].levels[l];
      parent.hierarchy_level = level;
      const int parent_index = static_cast<int>(model.views.size());
      for (const int member : members) {
        parent.children.push_back(nodes[member]);
        model.views[nodes[member]].parent = parent_index;
      }
      model.views.push_back(std::move(parent));
      next_nodes.push_back(parent_index);
      next_source.push_back(leaf);
    }
    std::vector<std::vector<int>> next_neighbours(clustering.members.size());
    for (std::size_t node = 0; node < nodes.size(); ++node) {
      const int a = clustering.cluster_of[node];
      for (const int other : neighbours[node]) {
        const int b = clustering.cluster_of[other];
        if (a != b) next_neighbours[a].push_back(b);
      }
    }
    for (std::vector<int>& list : next_neighbours) {
      std::sort(list.begin(), list.end());
      list.erase(std::unique(list.begin(), list.end()), list.end());
    }
    nodes = std::move(next_nodes);
    source_leaf = std::move(next_source);
    neighbours = std::move(next_neighbours);
  }
  model.roots = nodes;
  model.build_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress.Report(1.0, "done");
  return model;
}

}  // namespace waymark::detection
