// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/renderer.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "engine/core/errors.h"
#include "engine/core/random.h"

namespace waymark::sim {
namespace {

constexpr std::uint64_t kMissKey = ~0ULL;
constexpr int kGridStepPx = 8;     // spacing of the undistortion lookup grid
constexpr int kRowsPerBlock = 16;  // rows per work item of a thread

struct Sample {
  float radiance = 0.0f;
  float depth = 0.0f;  // 0: no hit
  std::uint64_t key = kMissKey;
};

struct PlaneInCamera {
  Eigen::Vector3d normal;                  // camera frame
  Eigen::Vector3d origin;                  // camera frame
  Eigen::Matrix<double, 2, 3> to_local_r;  // first two rows of plane_from_camera rotation
  Eigen::Vector2d to_local_t;
  const pattern::PlanarPattern* pattern;
  // Bounds of the pattern's extent in undistorted normalized coordinates (x/z, y/z); rays
  // outside cannot hit it. Valid only when the extent lies in front of the camera.
  bool has_bounds = false;
  Eigen::Vector2d lo = Eigen::Vector2d::Zero();
  Eigen::Vector2d hi = Eigen::Vector2d::Zero();
};

// Bounds in normalized coordinates of the perspective image of the convex hull of `points`
// (camera frame); false when a point is not in front of the camera (no bounds then).
bool NormalizedBounds(const std::vector<Eigen::Vector3d>& points, Eigen::Vector2d& lo,
                      Eigen::Vector2d& hi) {
  lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  hi = -lo;
  for (const auto& p : points) {
    if (!(p.z() > 1e-6)) return false;
    const Eigen::Vector2d n = p.head<2>() / p.z();
    lo = lo.cwiseMin(n);
    hi = hi.cwiseMax(n);
  }
  const Eigen::Vector2d margin = 1e-9 * (hi - lo).cwiseAbs() + Eigen::Vector2d::Constant(1e-12);
  lo -= margin;
  hi += margin;
  return true;
}

struct PartInCamera {
  Eigen::Matrix3d object_from_camera_r;
  Eigen::Vector3d object_from_camera_t;
  Eigen::Matrix3d camera_from_object_r;
  const cad::Mesh* mesh;
  double reflectance;
  std::vector<Eigen::Vector3d> box_corners;  // the mesh's bounding box, camera frame
  bool has_bounds = false;                   // normalized-coordinate bounds of the box
  Eigen::Vector2d lo = Eigen::Vector2d::Zero();
  Eigen::Vector2d hi = Eigen::Vector2d::Zero();
};

struct LightInCamera {
  LightKind kind;
  Eigen::Vector3d direction;  // towards the light (directional)
  Eigen::Vector3d position;   // point light
  double intensity;
  // Directional lights: per part, the bounds of its box projected along the light onto two
  // axes perpendicular to it; a point outside them is not shadowed by that part.
  Eigen::Vector3d axis_a = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_b = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector4d> part_bounds;  // (min a, max a, min b, max b) per part
};

// Everything one camera pose needs, precomputed once per image.
class View {
 public:
  View(const Scene& scene, const RenderOptions& options, const CameraModel& camera,
       const Pose& world_from_camera)
      : camera_(camera), options_(options), ambient_(scene.ambient) {
    const Intrinsics& k = camera.intrinsics();
    fx_ = k.fx;
    fy_ = k.fy;
    cx_ = k.cx;
    cy_ = k.cy;
    skew_ = k.skew;
    d_ = camera.distortion();
    const Pose camera_from_world = world_from_camera.inverse();
    for (const auto& plane : scene.planes) {
      const Pose camera_from_plane = camera_from_world * plane.world_from_plane;
      const Pose plane_from_camera = camera_from_plane.inverse();
      PlaneInCamera p;
      p.normal = camera_from_plane.rotation().col(2);
      p.origin = camera_from_plane.translation();
      p.to_local_r = plane_from_camera.rotation().topRows<2>();
      p.to_local_t = plane_from_camera.translation().head<2>();
      p.pattern = &plane.pattern;
      const Eigen::Vector2d& a = plane.pattern.extent_min();
      const Eigen::Vector2d& b = plane.pattern.extent_max();
      std::vector<Eigen::Vector3d> corners;
      for (const Eigen::Vector2d& c :
           {a, Eigen::Vector2d(b.x(), a.y()), b, Eigen::Vector2d(a.x(), b.y())}) {
        corners.push_back(camera_from_plane * Eigen::Vector3d(c.x(), c.y(), 0.0));
      }
      p.has_bounds = NormalizedBounds(corners, p.lo, p.hi);
      // Only the visible (+z) side is drawn: the camera must be in front of the plane.
      if (p.normal.dot(p.origin) < 0.0) planes_.push_back(p);
    }
    for (const auto& part : scene.parts) {
      const Pose camera_from_object = camera_from_world * part.world_from_object;
      const Pose object_from_camera = camera_from_object.inverse();
      PartInCamera pc{object_from_camera.rotation(),
                      object_from_camera.translation(),
                      camera_from_object.rotation(),
                      part.real_mesh.get(),
                      part.reflectance,
                      {},
                      false,
                      {},
                      {}};
      const Eigen::Vector3d lo = part.real_mesh->BoundsMin();
      const Eigen::Vector3d hi = part.real_mesh->BoundsMax();
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(),
                                     (c & 4) ? hi.z() : lo.z());
        pc.box_corners.push_back(camera_from_object * corner);
      }
      pc.has_bounds = NormalizedBounds(pc.box_corners, pc.lo, pc.hi);
      parts_.push_back(std::move(pc));
    }
    for (const auto& light : scene.lights) {
      LightInCamera l;
      l.kind = light.kind;
      l.direction = camera_from_world.rotation() * light.direction.normalized();
      l.position = camera_from_world * light.position_m;
      l.intensity = light.intensity;
      if (l.kind == LightKind::kDirectional) {
        const Eigen::Vector3d helper =
            std::abs(l.direction.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
        l.axis_a = l.direction.cross(helper).normalized();
        l.axis_b = l.direction.cross(l.axis_a);
        for (const auto& part : parts_) {
          Eigen::Vector4d b(1e300, -1e300, 1e300, -1e300);
          for (const auto& c : part.box_corners) {
            const double pa = l.axis_a.dot(c);
            const double pb = l.axis_b.dot(c);
            b = Eigen::Vector4d(std::min(b[0], pa), std::max(b[1], pa), std::min(b[2], pb),
                                std::max(b[3], pb));
          }
          const double m = 1e-9;
          l.part_bounds.push_back(b + Eigen::Vector4d(-m, m, -m, m));
        }
      }
      lights_.push_back(l);
    }
    BuildGrid();
    min_feature_px_ = MinFeaturePx(scene, camera_from_world);
  }

  // Smallest image size (px) of any pattern shape or part in front of the camera, estimated at
  // its farthest extent with foreshortening; parts count with a quarter of their smallest box
  // side (holes, steps). The coarse corner lattice is used only when this is comfortably large.
  double min_feature_px() const { return min_feature_px_; }

  // The undistorted viewing direction (x, y, 1) of a distorted pixel; false outside the region
  // where the lens model is invertible.
  bool Ray(double u, double v, Eigen::Vector3d& dir) const {
    const double gx = (u + 0.5) / kGridStepPx + 1.0;
    const double gy = (v + 0.5) / kGridStepPx + 1.0;
    const int ix = std::clamp(static_cast<int>(gx), 0, grid_w_ - 2);
    const int iy = std::clamp(static_cast<int>(gy), 0, grid_h_ - 2);
    const double ax = gx - ix;
    const double ay = gy - iy;
    const std::size_t i00 = static_cast<std::size_t>(iy) * grid_w_ + ix;
    const std::size_t i10 = i00 + 1;
    const std::size_t i01 = i00 + grid_w_;
    const std::size_t i11 = i01 + 1;
    if (!valid_[i00] || !valid_[i10] || !valid_[i01] || !valid_[i11]) return false;
    Eigen::Vector2d n = (1 - ax) * (1 - ay) * grid_[i00] + ax * (1 - ay) * grid_[i10] +
                        (1 - ax) * ay * grid_[i01] + ax * ay * grid_[i11];
    // One Newton step on Distort(n) = target refines the interpolated guess (~1e-3 px off) to
    // ~1e-8 px.
    const double yd = (v - cy_) / fy_;
    const double xd = (u - cx_ - skew_ * yd) / fx_;
    for (int it = 0; it < 1; ++it) {
      const double x = n.x();
      const double y = n.y();
      const double r2 = x * x + y * y;
      const double radial = 1.0 + r2 * (d_.k1 + r2 * (d_.k2 + r2 * d_.k3));
      const double dradial = d_.k1 + r2 * (2.0 * d_.k2 + 3.0 * r2 * d_.k3);
      const double ex = x * radial + 2.0 * d_.p1 * x * y + d_.p2 * (r2 + 2.0 * x * x) - xd;
      const double ey = y * radial + d_.p1 * (r2 + 2.0 * y * y) + 2.0 * d_.p2 * x * y - yd;
      const double j00 = radial + 2.0 * x * x * dradial + 2.0 * d_.p1 * y + 6.0 * d_.p2 * x;
      const double j01 = 2.0 * x * y * dradial + 2.0 * d_.p1 * x + 2.0 * d_.p2 * y;
      const double j11 = radial + 2.0 * y * y * dradial + 6.0 * d_.p1 * y + 2.0 * d_.p2 * x;
      const double det = j00 * j11 - j01 * j01;
      n.x() -= (j11 * ex - j01 * ey) / det;
      n.y() -= (-j01 * ex + j00 * ey) / det;
    }
    dir = Eigen::Vector3d(n.x(), n.y(), 1.0);
    return true;
  }

  Sample Trace(double u, double v) const {
    Sample s;
    Eigen::Vector3d dir;
    if (!Ray(u, v, dir)) return s;
    double best_t = std::numeric_limits<double>::infinity();
    double reflectance = 0.0;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    std::uint64_t key = kMissKey;
    for (std::size_t i = 0; i < planes_.size(); ++i) {
      const PlaneInCamera& p = planes_[i];
      if (p.has_bounds &&
          (dir.x() < p.lo.x() || dir.x() > p.hi.x() || dir.y() < p.lo.y() || dir.y() > p.hi.y())) {
        continue;
      }
      const double denom = p.normal.dot(dir);
      if (denom >= 0.0) continue;
      const double t = p.normal.dot(p.origin) / denom;
      if (!(t > 0.0 && t < best_t)) continue;
      const Eigen::Vector2d local = p.to_local_r * (t * dir) + p.to_local_t;
      int region = -1;
      const auto r = p.pattern->Evaluate(local, region);
      if (!r) continue;
      best_t = t;
      reflectance = *r;
      normal = p.normal;
      key = (static_cast<std::uint64_t>(i + 1) << 40) | static_cast<std::uint32_t>(region + 1);
    }
    for (std::size_t i = 0; i < parts_.size(); ++i) {
      const PartInCamera& part = parts_[i];
      if (part.has_bounds && (dir.x() < part.lo.x() || dir.x() > part.hi.x() ||
                              dir.y() < part.lo.y() || dir.y() > part.hi.y())) {
        continue;
      }
      const Eigen::Vector3d d_obj = part.object_from_camera_r * dir;
      const auto hit = part.mesh->Intersect(part.object_from_camera_t, d_obj, 1e-9, best_t);
      if (!hit) continue;
      best_t = hit->t;
      reflectance = part.reflectance;
      normal = part.camera_from_object_r * hit->normal;
      if (normal.dot(dir) > 0.0) normal = -normal;  // two-sided
      // Region: the face plane (normal quantised), so coplanar triangles agree.
      const auto q = [](double x) {
        return static_cast<std::uint64_t>(std::llround(x * 4096.0) + 8192) & 0x3FFF;
      };
      key = (static_cast<std::uint64_t>(planes_.size() + i + 1) << 40) |
            (q(hit->normal.x()) << 28) | (q(hit->normal.y()) << 14) | q(hit->normal.z());
    }
    if (key == kMissKey) return s;
    const Eigen::Vector3d point = best_t * dir;
    double irradiance = ambient_;
    std::uint64_t lit = 0;
    for (std::size_t li = 0; li < lights_.size(); ++li) {
      const LightInCamera& light = lights_[li];
      Eigen::Vector3d l;
      double e = light.intensity;
      double max_t = std::numeric_limits<double>::infinity();
      if (light.kind == LightKind::kDirectional) {
        l = light.direction;
      } else {
        const Eigen::Vector3d to_light = light.position - point;
        max_t = to_light.norm();
        l = to_light / max_t;
        e /= max_t * max_t;
      }
      const double cos_theta = normal.dot(l);
      if (cos_theta <= 0.0) continue;
      if (options_.shadows && Shadowed(point + 1e-7 * normal, l, max_t, light)) continue;
      irradiance += e * cos_theta;
      lit |= 1ULL << (li & 15);
    }
    s.radiance = static_cast<float>(reflectance * irradiance);
    s.depth = static_cast<float>(best_t);
    s.key = key ^ (lit << 48);
    return s;
  }

  int width() const { return camera_.width(); }
  int height() const { return camera_.height(); }

 private:
  bool Shadowed(const Eigen::Vector3d& point, const Eigen::Vector3d& l, double max_t,
                const LightInCamera& light) const {
    for (std::size_t i = 0; i < parts_.size(); ++i) {
      const PartInCamera& part = parts_[i];
      if (light.kind == LightKind::kDirectional) {
        const Eigen::Vector4d& b = light.part_bounds[i];
        const double pa = light.axis_a.dot(point);
        const double pb = light.axis_b.dot(point);
        if (pa < b[0] || pa > b[1] || pb < b[2] || pb > b[3]) continue;
      }
      const Eigen::Vector3d o = part.object_from_camera_r * point + part.object_from_camera_t;
      if (part.mesh->Occluded(o, part.object_from_camera_r * l, 1e-7, max_t)) return true;
    }
    return false;
  }

  double MinFeaturePx(const Scene& scene, const Pose& camera_from_world) const {
    double best = std::numeric_limits<double>::infinity();
    const auto image_size = [&](double size_m, const std::vector<Eigen::Vector3d>& extent,
                                double cos_factor) {
      double far_z = 0.0;
      for (const auto& p : extent) {
        if (p.z() <= 0.0) return;  // partly behind the camera: ignore (cannot be resolved)
        far_z = std::max(far_z, p.z());
      }
      best = std::min(best, fx_ * size_m * cos_factor / far_z);
    };
    for (const auto& plane : scene.planes) {
      const double size = plane.pattern.MinFeatureSizeM();
      if (!std::isfinite(size)) continue;
      const Pose camera_from_plane = camera_from_world * plane.world_from_plane;
      const Eigen::Vector2d& a = plane.pattern.extent_min();
      const Eigen::Vector2d& b = plane.pattern.extent_max();
      std::vector<Eigen::Vector3d> corners;
      double cos_factor = 1.0;
      for (const Eigen::Vector2d& c :
           {a, Eigen::Vector2d(b.x(), a.y()), b, Eigen::Vector2d(a.x(), b.y())}) {
        const Eigen::Vector3d p = camera_from_plane * Eigen::Vector3d(c.x(), c.y(), 0.0);
        corners.push_back(p);
        cos_factor =
            std::min(cos_factor, std::abs(camera_from_plane.rotation().col(2).dot(p.normalized())));
      }
      image_size(size, corners, cos_factor);
    }
    for (const auto& part : parts_) {
      Eigen::Vector3d lo = part.mesh->BoundsMin(), hi = part.mesh->BoundsMax();
      image_size(0.25 * (hi - lo).minCoeff(), part.box_corners, 1.0);
    }
    return best;
  }

  void BuildGrid() {
    // Nodes at u = (ix - 1) * step - 0.5, covering one step beyond the image on each side.
    grid_w_ = camera_.width() / kGridStepPx + 3;
    grid_h_ = camera_.height() / kGridStepPx + 3;
    grid_.resize(static_cast<std::size_t>(grid_w_) * grid_h_);
    valid_.resize(grid_.size());
    for (int iy = 0; iy < grid_h_; ++iy) {
      for (int ix = 0; ix < grid_w_; ++ix) {
        const Eigen::Vector2d pixel((ix - 1) * kGridStepPx - 0.5, (iy - 1) * kGridStepPx - 0.5);
        const UndistortResult r = camera_.Undistort(camera_.NormalizedFromPixel(pixel));
        const std::size_t i = static_cast<std::size_t>(iy) * grid_w_ + ix;
        grid_[i] = r.normalized;
        valid_[i] = r.converged ? 1 : 0;
      }
    }
  }

  const CameraModel& camera_;
  const RenderOptions& options_;
  double ambient_;
  double fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0, skew_ = 0;
  Distortion d_;
  std::vector<PlaneInCamera> planes_;
  std::vector<PartInCamera> parts_;
  std::vector<LightInCamera> lights_;
  int grid_w_ = 0;
  int grid_h_ = 0;
  std::vector<Eigen::Vector2d> grid_;
  std::vector<unsigned char> valid_;
  double min_feature_px_ = 0.0;
};

// Runs body(block) for row blocks [0, blocks) on `threads` threads.
template <typename F>
void ParallelBlocks(int blocks, int threads, F&& body) {
  std::atomic<int> next{0};
  const auto worker = [&] {
    for (int b = next++; b < blocks; b = next++) body(b);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(threads, blocks); ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
}

struct Refined {
  float radiance = 0.0f;
  float depth = 0.0f;
  int samples = 0;
};

// Integral over one pixel of a pixel whose corners disagree. The pixel is cut into n scanlines
// across the edge direction (estimated from the corner radiances), placed at the midpoints of n
// strata (exact for coverage that varies linearly across the lines, as a straight edge's does).
// Along each scanline, n + 1 samples bound n segments; a segment whose ends hit different
// regions is split at the transition found by bisection, so coverage along a line is exact to
// 2^-kBisections of a segment. Segments within one region use the trapezoid rule.
Refined RefinePixel(const View& view, int x, int y, const Sample* const corners[4], int n) {
  constexpr int kBisections = 7;
  const double gx =
      (corners[1]->radiance + corners[3]->radiance) - (corners[0]->radiance + corners[2]->radiance);
  const double gy =
      (corners[2]->radiance + corners[3]->radiance) - (corners[0]->radiance + corners[1]->radiance);
  // Scanlines along u when the radiance changes mostly along u (a near-vertical edge).
  const bool along_u = std::abs(gx) >= std::abs(gy);
  const auto trace = [&](double along, double across) {
    return along_u ? view.Trace(x - 0.5 + along, y - 0.5 + across)
                   : view.Trace(x - 0.5 + across, y - 0.5 + along);
  };
  Refined out;
  double total = 0.0;
  double depth_sum = 0.0;
  int depth_count = 0;
  std::array<Sample, 17> line;  // n <= 16 (RenderOptions)
  for (int k = 0; k < n; ++k) {
    const double across = (k + 0.5) / n;
    for (int i = 0; i <= n; ++i)
      line[static_cast<std::size_t>(i)] = trace(static_cast<double>(i) / n, across);
    out.samples += n + 1;
    double line_sum = 0.0;
    for (int i = 0; i < n; ++i) {
      const Sample& a = line[static_cast<std::size_t>(i)];
      const Sample& b = line[static_cast<std::size_t>(i) + 1];
      if (a.depth > 0.0f) {
        depth_sum += a.depth;
        ++depth_count;
      }
      if (a.key == b.key) {
        line_sum += 0.5 * (a.radiance + b.radiance) / n;
        continue;
      }
      double lo = static_cast<double>(i) / n;
      double hi = static_cast<double>(i + 1) / n;
      for (int it = 0; it < kBisections; ++it) {
        const double mid = 0.5 * (lo + hi);
        const Sample m = trace(mid, across);
        if (m.key == a.key)
          lo = mid;
        else
          hi = mid;
      }
      out.samples += kBisections;
      const double t = 0.5 * (lo + hi);
      line_sum += a.radiance * (t - static_cast<double>(i) / n) +
                  b.radiance * (static_cast<double>(i + 1) / n - t);
    }
    total += line_sum;
  }
  out.radiance = static_cast<float>(total / n);
  out.depth = depth_count > 0 ? static_cast<float>(depth_sum / depth_count) : 0.0f;
  return out;
}

}  // namespace

Renderer::Renderer(const Scene& scene, const RenderOptions& options)
    : scene_(scene), options_(options) {
  Require(options.edge_samples_per_axis >= 2 && options.edge_samples_per_axis <= 16,
          "render.edge_samples_per_axis must be in [2, 16], got " +
              std::to_string(options.edge_samples_per_axis));
  Require(options.coarse_step_px == 1 || options.coarse_step_px == 2,
          "render.coarse_step_px must be 1 or 2, got " + std::to_string(options.coarse_step_px));
  const int hw = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  threads_ = options.threads > 0 ? options.threads : hw;
}

RadianceImage Renderer::RenderRadiance(const CameraModel& camera, const Pose& world_from_camera,
                                       RenderStats* stats) const {
  const View view(scene_, options_, camera, world_from_camera);
  const int w = camera.width();
  const int h = camera.height();
  RadianceImage image;
  image.width = w;
  image.height = h;
  image.radiance.assign(static_cast<std::size_t>(w) * h, 0.0f);
  image.depth_m.assign(image.radiance.size(), 0.0f);
  const int n = options_.edge_samples_per_axis;
  const float agreement = static_cast<float>(options_.agreement);
  std::atomic<std::int64_t> refined{0};
  std::atomic<std::int64_t> samples{0};
  const int blocks = (h + kRowsPerBlock - 1) / kRowsPerBlock;
  // Interpolating inside 2 x 2 cells can miss a feature that fits between their corners: use
  // the coarse lattice only when the smallest feature spans at least 4 px.
  constexpr double kCoarseMinFeaturePx = 4.0;
  const int step = view.min_feature_px() >= kCoarseMinFeaturePx ? options_.coarse_step_px : 1;
  const auto agrees = [agreement](const Sample& a, const Sample& b, const Sample& c,
                                  const Sample& d) {
    if (a.key != b.key || a.key != c.key || a.key != d.key) return false;
    const float lo = std::min(std::min(a.radiance, b.radiance), std::min(c.radiance, d.radiance));
    const float hi = std::max(std::max(a.radiance, b.radiance), std::max(c.radiance, d.radiance));
    return hi - lo <= agreement;
  };
  ParallelBlocks(blocks, threads_, [&](int block) {
    const int y0 = block * kRowsPerBlock;
    const int y1 = std::min(h, y0 + kRowsPerBlock);
    const int rows = y1 - y0 + 1;  // corner rows of this block
    const int cols = w + 1;
    // Corner samples of the block: corner (x, y) is the pixel corner (x - 0.5, y - 0.5).
    // Per-thread scratch reused across blocks and images (allocation and zeroing of a fresh
    // buffer per block cost more than the tracing of uniform regions).
    thread_local std::vector<Sample> grid;
    thread_local std::vector<unsigned char> done;
    grid.resize(static_cast<std::size_t>(rows) * cols);
    done.assign(grid.size(), 0);
    const auto at = [&](int x, int ry) -> Sample& {
      return grid[static_cast<std::size_t>(ry) * cols + x];
    };
    std::int64_t local_samples = 0;
    const auto trace = [&](int x, int ry) {
      const std::size_t i = static_cast<std::size_t>(ry) * cols + x;
      if (done[i]) return;
      grid[i] = view.Trace(x - 0.5, y0 + ry - 0.5);
      done[i] = 1;
      ++local_samples;
    };
    // Coarse lattice every `step` corners (plus the last row/column); a coarse cell whose four
    // corners agree gets its inner corners by interpolation, any other cell traces them all.
    std::vector<int> xs, ys;
    for (int x = 0; x < cols - 1; x += step) xs.push_back(x);
    xs.push_back(cols - 1);
    for (int ry = 0; ry < rows - 1; ry += step) ys.push_back(ry);
    ys.push_back(rows - 1);
    for (const int ry : ys) {
      for (const int x : xs) trace(x, ry);
    }
    const std::size_t ncx = xs.size() - 1;
    const std::size_t ncy = ys.size() - 1;
    std::vector<unsigned char> cell_agrees(ncx * ncy, 1);
    for (std::size_t cy = 0; cy < ncy; ++cy) {
      for (std::size_t cx = 0; cx < ncx; ++cx) {
        cell_agrees[cy * ncx + cx] = agrees(at(xs[cx], ys[cy]), at(xs[cx + 1], ys[cy]),
                                            at(xs[cx], ys[cy + 1]), at(xs[cx + 1], ys[cy + 1]));
      }
    }
    // Trace the inner corners of disagreeing cells first (shared corners stay traced) ...
    for (std::size_t cy = 0; cy < ncy; ++cy) {
      for (std::size_t cx = 0; cx < ncx; ++cx) {
        if (cell_agrees[cy * ncx + cx]) continue;
        for (int ry = ys[cy]; ry <= ys[cy + 1]; ++ry) {
          for (int x = xs[cx]; x <= xs[cx + 1]; ++x) trace(x, ry);
        }
      }
    }
    // ... then interpolate what is left inside agreeing cells.
    for (std::size_t cy = 0; cy < ncy; ++cy) {
      for (std::size_t cx = 0; cx < ncx; ++cx) {
        if (!cell_agrees[cy * ncx + cx]) continue;
        const int xa = xs[cx], xb = xs[cx + 1], ya = ys[cy], yb = ys[cy + 1];
        const Sample& s00 = at(xa, ya);
        const Sample& s10 = at(xb, ya);
        const Sample& s01 = at(xa, yb);
        const Sample& s11 = at(xb, yb);
        for (int ry = ya; ry <= yb; ++ry) {
          for (int x = xa; x <= xb; ++x) {
            const std::size_t i = static_cast<std::size_t>(ry) * cols + x;
            if (done[i]) continue;
            const float fx = static_cast<float>(x - xa) / static_cast<float>(xb - xa);
            const float fy = static_cast<float>(ry - ya) / static_cast<float>(yb - ya);
            Sample& t = grid[i];
            t.key = s00.key;
            t.radiance = (1 - fx) * (1 - fy) * s00.radiance + fx * (1 - fy) * s10.radiance +
                         (1 - fx) * fy * s01.radiance + fx * fy * s11.radiance;
            t.depth = (1 - fx) * (1 - fy) * s00.depth + fx * (1 - fy) * s10.depth +
                      (1 - fx) * fy * s01.depth + fx * fy * s11.depth;
            done[i] = 1;
          }
        }
      }
    }
    std::int64_t local_refined = 0;
    for (int y = y0; y < y1; ++y) {
      const int ry = y - y0;
      for (int x = 0; x < w; ++x) {
        const Sample* c[4] = {&at(x, ry), &at(x + 1, ry), &at(x, ry + 1), &at(x + 1, ry + 1)};
        const std::size_t index = static_cast<std::size_t>(y) * w + x;
        if (agrees(*c[0], *c[1], *c[2], *c[3])) {
          image.radiance[index] =
              0.25f * (c[0]->radiance + c[1]->radiance + c[2]->radiance + c[3]->radiance);
          image.depth_m[index] = 0.25f * (c[0]->depth + c[1]->depth + c[2]->depth + c[3]->depth);
          continue;
        }
        ++local_refined;
        const Refined r = RefinePixel(view, x, y, c, n);
        local_samples += r.samples;
        image.radiance[index] = r.radiance;
        image.depth_m[index] = r.depth;
      }
    }
    refined += local_refined;
    samples += local_samples;
  });
  if (stats != nullptr) {
    stats->coarse_step_px = step;
    stats->pixels += static_cast<std::int64_t>(w) * h;
    stats->refined_pixels += refined;
    stats->samples += samples;
  }
  return image;
}

RadianceImage Renderer::RenderRadianceFixed(const CameraModel& camera,
                                            const Pose& world_from_camera,
                                            int samples_per_axis) const {
  Require(samples_per_axis >= 1, "samples_per_axis must be >= 1");
  const View view(scene_, options_, camera, world_from_camera);
  const int w = camera.width();
  const int h = camera.height();
  RadianceImage image;
  image.width = w;
  image.height = h;
  image.radiance.assign(static_cast<std::size_t>(w) * h, 0.0f);
  image.depth_m.assign(image.radiance.size(), 0.0f);
  const int n = samples_per_axis;
  const int blocks = (h + kRowsPerBlock - 1) / kRowsPerBlock;
  ParallelBlocks(blocks, threads_, [&](int block) {
    for (int y = block * kRowsPerBlock; y < std::min(h, (block + 1) * kRowsPerBlock); ++y) {
      for (int x = 0; x < w; ++x) {
        double sum = 0.0;
        double depth = 0.0;
        for (int sy = 0; sy < n; ++sy) {
          for (int sx = 0; sx < n; ++sx) {
            const Sample s = view.Trace(x - 0.5 + (sx + 0.5) / n, y - 0.5 + (sy + 0.5) / n);
            sum += s.radiance;
            depth += s.depth;
          }
        }
        const std::size_t index = static_cast<std::size_t>(y) * w + x;
        image.radiance[index] = static_cast<float>(sum / (n * n));
        image.depth_m[index] = static_cast<float>(depth / (n * n));
      }
    }
  });
  return image;
}

namespace {

// Blur disc of radius `radius` px as weights over pixel centres: the pixel values are the
// box-filtered sharp image, so the blurred value at a centre is the disc average of their
// bilinear interpolation. Quadrature: a grid of points in the disc, each splatted bilinearly.
struct BlurKernel {
  int reach = 0;
  std::vector<double> weights;  // (2 reach + 1)^2, row-major
};

BlurKernel MakeBlurKernel(double radius) {
  constexpr int kSteps = 24;  // quadrature points across the diameter
  BlurKernel k;
  // Quadrature points lie strictly inside the disc, so their splats reach ceil(radius) at most.
  k.reach = std::max(1, static_cast<int>(std::ceil(radius)));
  const int size = 2 * k.reach + 1;
  k.weights.assign(static_cast<std::size_t>(size) * size, 0.0);
  double total = 0.0;
  for (int sy = 0; sy < kSteps; ++sy) {
    const double py = radius * (-1.0 + (2.0 * sy + 1.0) / kSteps);
    for (int sx = 0; sx < kSteps; ++sx) {
      const double px = radius * (-1.0 + (2.0 * sx + 1.0) / kSteps);
      if (px * px + py * py > radius * radius) continue;
      const int ix = static_cast<int>(std::floor(px));
      const int iy = static_cast<int>(std::floor(py));
      const double fx = px - ix;
      const double fy = py - iy;
      const auto add = [&](int dx, int dy, double w) {
        k.weights[static_cast<std::size_t>((dy + k.reach) * size + dx + k.reach)] += w;
      };
      add(ix, iy, (1 - fx) * (1 - fy));
      add(ix + 1, iy, fx * (1 - fy));
      add(ix, iy + 1, (1 - fx) * fy);
      add(ix + 1, iy + 1, fx * fy);
      total += 1.0;
    }
  }
  for (auto& w : k.weights) w /= total;
  return k;
}

}  // namespace

RadianceImage Renderer::ApplyDefocus(RadianceImage in, const CameraOptions& optics,
                                     RenderStats* stats) const {
  constexpr double kLevelPx = 0.01;  // blur radii are quantised to this
  constexpr double kMinRadiusPx = 0.025;
  std::vector<float> blurred_radiance = in.radiance;
  const int w = in.width;
  const int h = in.height;
  // Blur radius level per pixel (-1: sharp), and one kernel per level that occurs.
  std::vector<std::int16_t> level(in.radiance.size());
  const int blocks = (h + kRowsPerBlock - 1) / kRowsPerBlock;
  std::vector<int> block_max_level(static_cast<std::size_t>(blocks), -1);
  ParallelBlocks(blocks, threads_, [&](int block) {
    int local_max = -1;
    const std::size_t begin = static_cast<std::size_t>(block) * kRowsPerBlock * w;
    const std::size_t end =
        std::min(level.size(), begin + static_cast<std::size_t>(kRowsPerBlock) * w);
    for (std::size_t i = begin; i < end; ++i) {
      level[i] = -1;
      if (in.depth_m[i] <= 0.0f) continue;
      const double radius = 0.5 * optics.BlurDiameterPx(in.depth_m[i]);
      if (radius < kMinRadiusPx) continue;
      level[i] = static_cast<std::int16_t>(std::min(radius, 50.0) / kLevelPx + 0.5);
      local_max = std::max(local_max, static_cast<int>(level[i]));
    }
    block_max_level[static_cast<std::size_t>(block)] = local_max;
  });
  const int max_level = *std::max_element(block_max_level.begin(), block_max_level.end());
  std::vector<BlurKernel> kernels(static_cast<std::size_t>(max_level + 1));
  for (std::size_t i = 0; i < level.size(); ++i) {
    if (level[i] >= 0 && kernels[static_cast<std::size_t>(level[i])].weights.empty()) {
      kernels[static_cast<std::size_t>(level[i])] = MakeBlurKernel(level[i] * kLevelPx);
    }
  }
  std::atomic<std::int64_t> blurred{0};
  ParallelBlocks(blocks, threads_, [&](int block) {
    std::int64_t local = 0;
    for (int y = block * kRowsPerBlock; y < std::min(h, (block + 1) * kRowsPerBlock); ++y) {
      for (int x = 0; x < w; ++x) {
        const std::size_t index = static_cast<std::size_t>(y) * w + x;
        if (level[index] < 0) continue;
        ++local;
        const BlurKernel& k = kernels[static_cast<std::size_t>(level[index])];
        const int size = 2 * k.reach + 1;
        double sum = 0.0;
        for (int dy = -k.reach; dy <= k.reach; ++dy) {
          const int yy = std::clamp(y + dy, 0, h - 1);
          const double* row = &k.weights[static_cast<std::size_t>((dy + k.reach) * size)];
          for (int dx = -k.reach; dx <= k.reach; ++dx) {
            const double weight = row[dx + k.reach];
            if (weight == 0.0) continue;
            const int xx = std::clamp(x + dx, 0, w - 1);
            sum += weight * in.radiance[static_cast<std::size_t>(yy) * w + xx];
          }
        }
        blurred_radiance[index] = static_cast<float>(sum);
      }
    }
    blurred += local;
  });
  if (stats != nullptr) stats->blurred_pixels += blurred;
  in.radiance.swap(blurred_radiance);
  return in;
}

RadianceImage Renderer::RenderOptics(const CameraModel& camera, const CameraOptions& optics,
                                     const Pose& world_from_camera, RenderStats* stats) const {
  RadianceImage image = RenderRadiance(camera, world_from_camera, stats);
  if (options_.defocus) image = ApplyDefocus(std::move(image), optics, stats);
  return image;
}

void ExpectedPixelStatistics(double radiance, const NoiseOptions& noise, double exposure_us,
                             double gain_db, double electrons_per_us, double& mean_dn,
                             double& sigma_dn) {
  const double gain = std::pow(10.0, gain_db / 20.0);
  const double dn_per_e = 255.0 / noise.full_well_e * gain;
  const double electrons = std::max(0.0, radiance) * electrons_per_us * exposure_us;
  mean_dn = noise.black_level_dn + electrons * dn_per_e;
  double var = 0.0;
  if (noise.enabled) {
    if (noise.shot_noise) var += dn_per_e * dn_per_e * electrons;
    var += (noise.read_noise_dn * gain) * (noise.read_noise_dn * gain);
  }
  sigma_dn = std::sqrt(var);
}

Image8 ExposeImage(const RadianceImage& image, const NoiseOptions& noise, double exposure_us,
                   double gain_db, double electrons_per_us, std::uint64_t seed) {
  Require(exposure_us > 0.0, "exposure_us must be > 0, got " + std::to_string(exposure_us));
  Image8 out(image.width, image.height);
  const double gain = std::pow(10.0, gain_db / 20.0);
  const double dn_per_e = 255.0 / noise.full_well_e * gain;
  const double read_dn = noise.read_noise_dn * gain;
  const double e_per_radiance = electrons_per_us * exposure_us;
  const int h = image.height;
  const int w = image.width;
  const int threads = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  const int blocks = (h + kRowsPerBlock - 1) / kRowsPerBlock;
  ParallelBlocks(blocks, threads, [&](int block) {
    for (int y = block * kRowsPerBlock; y < std::min(h, (block + 1) * kRowsPerBlock); ++y) {
      Random rng(MixSeed(seed, static_cast<std::uint64_t>(y)));
      for (int x = 0; x < w; ++x) {
        const std::size_t index = static_cast<std::size_t>(y) * w + x;
        double electrons = std::max(0.0f, image.radiance[index]) * e_per_radiance;
        double dn;
        if (!noise.enabled) {
          dn = noise.black_level_dn + electrons * dn_per_e;
        } else if (!noise.shot_noise || electrons > 30.0) {
          // Shot noise (Gaussian limit of Poisson) and read noise as one normal draw.
          const double shot = noise.shot_noise ? dn_per_e * dn_per_e * electrons : 0.0;
          dn = noise.black_level_dn + electrons * dn_per_e +
               std::sqrt(shot + read_dn * read_dn) * rng.Normal();
        } else {
          // Poisson by inversion for small counts, then read noise.
          const double limit = std::exp(-electrons);
          double p = 1.0;
          int k = -1;
          do {
            ++k;
            p *= rng.Uniform();
          } while (p > limit);
          dn = noise.black_level_dn + k * dn_per_e + read_dn * rng.Normal();
        }
        out.pixels[index] = static_cast<std::uint8_t>(std::clamp(dn, 0.0, 255.0) + 0.5);
      }
    }
  });
  return out;
}

}  // namespace waymark::sim
