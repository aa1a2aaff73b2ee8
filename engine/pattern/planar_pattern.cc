// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/planar_pattern.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/pattern/artm_marker.h"

namespace waymark::pattern {
namespace {

constexpr double kTwoPi = 2.0 * kPi;

bool PointInPolygon(const std::vector<Eigen::Vector2d>& v, const Eigen::Vector2d& p) {
  bool inside = false;
  const std::size_t n = v.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector2d& a = v[i];
    const Eigen::Vector2d& b = v[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x_cross = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x_cross) inside = !inside;
    }
  }
  return inside;
}

// Angle in [0, 2 pi).
double WrapAngle(double a) {
  a = std::fmod(a, kTwoPi);
  return a < 0.0 ? a + kTwoPi : a;
}

void CheckReflectance(double r) {
  Require(std::isfinite(r) && r >= 0.0 && r <= 1.0,
          "reflectance must be in [0, 1], got " + std::to_string(r));
}

}  // namespace

bool Shape::Contains(const Eigen::Vector2d& p) const {
  switch (kind) {
    case ShapeKind::kPolygon:
      return PointInPolygon(vertices, p);
    case ShapeKind::kCircle:
      return (p - center).squaredNorm() <= radius_m * radius_m;
    case ShapeKind::kRing: {
      const double r2 = (p - center).squaredNorm();
      return r2 <= radius_m * radius_m && r2 >= inner_radius_m * inner_radius_m;
    }
    case ShapeKind::kSector: {
      const Eigen::Vector2d d = p - center;
      const double r2 = d.squaredNorm();
      if (r2 > radius_m * radius_m || r2 < inner_radius_m * inner_radius_m) return false;
      const double span = WrapAngle(end_angle_rad - start_angle_rad);
      const double rel = WrapAngle(std::atan2(d.y(), d.x()) - start_angle_rad);
      return span == 0.0 ? true : rel <= span;
    }
  }
  return false;
}

void Shape::Bounds(Eigen::Vector2d& min, Eigen::Vector2d& max) const {
  if (kind == ShapeKind::kPolygon) {
    min = Eigen::Vector2d::Constant(1e300);
    max = Eigen::Vector2d::Constant(-1e300);
    for (const auto& v : vertices) {
      min = min.cwiseMin(v);
      max = max.cwiseMax(v);
    }
    return;
  }
  min = center - Eigen::Vector2d::Constant(radius_m);
  max = center + Eigen::Vector2d::Constant(radius_m);
}

Shape Shape::Translated(const Eigen::Vector2d& offset) const {
  Shape s = *this;
  s.center += offset;
  for (auto& v : s.vertices) v += offset;
  return s;
}

Shape Polygon(std::vector<Eigen::Vector2d> vertices, double reflectance, int feature) {
  Require(vertices.size() >= 3,
          "a polygon needs at least 3 vertices, got " + std::to_string(vertices.size()));
  CheckReflectance(reflectance);
  Shape s;
  s.kind = ShapeKind::kPolygon;
  s.vertices = std::move(vertices);
  s.reflectance = reflectance;
  s.feature = feature;
  return s;
}

Shape Rectangle(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double reflectance,
                int feature) {
  Require(max.x() > min.x() && max.y() > min.y(), "rectangle max must exceed min");
  return Polygon({min, {max.x(), min.y()}, max, {min.x(), max.y()}}, reflectance, feature);
}

Shape Circle(const Eigen::Vector2d& center, double radius_m, double reflectance, int feature) {
  Require(radius_m > 0.0, "circle radius must be > 0, got " + std::to_string(radius_m));
  CheckReflectance(reflectance);
  Shape s;
  s.kind = ShapeKind::kCircle;
  s.center = center;
  s.radius_m = radius_m;
  s.reflectance = reflectance;
  s.feature = feature;
  return s;
}

Shape Ring(const Eigen::Vector2d& center, double inner_radius_m, double outer_radius_m,
           double reflectance, int feature) {
  Require(inner_radius_m >= 0.0 && outer_radius_m > inner_radius_m,
          "ring radii must satisfy 0 <= inner < outer");
  Shape s = Circle(center, outer_radius_m, reflectance, feature);
  s.kind = ShapeKind::kRing;
  s.inner_radius_m = inner_radius_m;
  return s;
}

Shape Sector(const Eigen::Vector2d& center, double inner_radius_m, double outer_radius_m,
             double start_angle_rad, double end_angle_rad, double reflectance, int feature) {
  Shape s = Ring(center, inner_radius_m, outer_radius_m, reflectance, feature);
  s.kind = ShapeKind::kSector;
  s.start_angle_rad = start_angle_rad;
  s.end_angle_rad = end_angle_rad;
  return s;
}

PlanarPattern::PlanarPattern(std::string name, const Eigen::Vector2d& extent_min,
                             const Eigen::Vector2d& extent_max, double background)
    : name_(std::move(name)),
      extent_min_(extent_min),
      extent_max_(extent_max),
      background_(background) {
  Require(extent_max.x() > extent_min.x() && extent_max.y() > extent_min.y(),
          "pattern '" + name_ + "': extent max must exceed min");
  CheckReflectance(background);
}

void PlanarPattern::Add(Shape shape) {
  nominal_.push_back(shape);
  shapes_.push_back(std::move(shape));
  grid_.clear();
}

void PlanarPattern::AddFeaturePoint(std::string name, const Eigen::Vector2d& nominal, int feature) {
  points_.push_back({std::move(name), nominal, nominal, feature});
}

std::optional<FeaturePoint> PlanarPattern::FindFeaturePoint(const std::string& name) const {
  for (const auto& p : points_) {
    if (p.name == name) return p;
  }
  return std::nullopt;
}

PlanarPattern PlanarPattern::MakeManufactured(double tolerance_m, std::uint64_t seed) const {
  Require(std::isfinite(tolerance_m) && tolerance_m >= 0.0,
          "tolerance must be >= 0, got " + std::to_string(tolerance_m));
  PlanarPattern out = *this;
  out.tolerance_m_ = tolerance_m;
  out.grid_.clear();
  int max_feature = -1;
  for (const auto& s : nominal_) max_feature = std::max(max_feature, s.feature);
  for (const auto& p : points_) max_feature = std::max(max_feature, p.feature);
  std::vector<Eigen::Vector2d> offsets(static_cast<std::size_t>(max_feature + 1));
  const double radius = 0.5 * tolerance_m;
  for (int f = 0; f <= max_feature; ++f) {
    Random rng(MixSeed(seed, static_cast<std::uint64_t>(f)));
    // Uniform in a disc: r = R sqrt(u).
    const double r = radius * std::sqrt(rng.Uniform());
    const double a = rng.Uniform(0.0, kTwoPi);
    offsets[static_cast<std::size_t>(f)] = {r * std::cos(a), r * std::sin(a)};
  }
  for (std::size_t i = 0; i < nominal_.size(); ++i) {
    const int f = nominal_[i].feature;
    out.shapes_[i] =
        f >= 0 ? nominal_[i].Translated(offsets[static_cast<std::size_t>(f)]) : nominal_[i];
  }
  for (auto& p : out.points_) {
    p.truth = p.feature >= 0 ? p.nominal + offsets[static_cast<std::size_t>(p.feature)] : p.nominal;
  }
  return out;
}

PlanarPattern PlanarPattern::MakeWarped(
    double tolerance_m,
    const std::function<Eigen::Vector2d(const Eigen::Vector2d&)>& true_from_nominal) const {
  Require(std::isfinite(tolerance_m) && tolerance_m >= 0.0,
          "tolerance must be >= 0, got " + std::to_string(tolerance_m));
  PlanarPattern out = *this;
  out.tolerance_m_ = tolerance_m;
  out.grid_.clear();
  for (std::size_t i = 0; i < nominal_.size(); ++i) {
    Shape s = nominal_[i];
    for (auto& v : s.vertices) v = true_from_nominal(v);
    if (s.kind != ShapeKind::kPolygon) s.center = true_from_nominal(s.center);
    out.shapes_[i] = s;
  }
  for (auto& p : out.points_) p.truth = true_from_nominal(p.nominal);
  return out;
}

double PlanarPattern::MinFeatureSizeM() const {
  double size = std::numeric_limits<double>::infinity();
  for (const auto& shape : shapes_) {
    switch (shape.kind) {
      case ShapeKind::kPolygon: {
        Eigen::Vector2d lo, hi;
        shape.Bounds(lo, hi);
        size = std::min(size, (hi - lo).minCoeff());
        break;
      }
      case ShapeKind::kCircle:
        size = std::min(size, 2.0 * shape.radius_m);
        break;
      case ShapeKind::kRing:
        size = std::min(size, shape.radius_m - shape.inner_radius_m);
        break;
      case ShapeKind::kSector: {
        const double span = WrapAngle(shape.end_angle_rad - shape.start_angle_rad);
        size = std::min({size, shape.radius_m - shape.inner_radius_m,
                         shape.radius_m * (span == 0.0 ? kTwoPi : span)});
        break;
      }
    }
  }
  return size;
}

void PlanarPattern::Prepare() {
  const Eigen::Vector2d size = extent_max_ - extent_min_;
  const int n =
      std::clamp(static_cast<int>(std::sqrt(static_cast<double>(shapes_.size())) * 2), 1, 64);
  grid_nx_ = n;
  grid_ny_ = n;
  grid_.assign(static_cast<std::size_t>(n * n), {});
  for (std::size_t i = 0; i < shapes_.size(); ++i) {
    Eigen::Vector2d lo, hi;
    shapes_[i].Bounds(lo, hi);
    const auto cell = [&](double v, double origin, double extent) {
      return std::clamp(static_cast<int>(std::floor((v - origin) / extent * n)), 0, n - 1);
    };
    const int x0 = cell(lo.x(), extent_min_.x(), size.x());
    const int x1 = cell(hi.x(), extent_min_.x(), size.x());
    const int y0 = cell(lo.y(), extent_min_.y(), size.y());
    const int y1 = cell(hi.y(), extent_min_.y(), size.y());
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        grid_[static_cast<std::size_t>(y * n + x)].push_back(static_cast<int>(i));
      }
    }
  }
}

std::optional<double> PlanarPattern::Reflectance(const Eigen::Vector2d& p) const {
  int region = -1;
  return Evaluate(p, region);
}

std::optional<double> PlanarPattern::Evaluate(const Eigen::Vector2d& p, int& region) const {
  region = -1;
  if (p.x() < extent_min_.x() || p.y() < extent_min_.y() || p.x() > extent_max_.x() ||
      p.y() > extent_max_.y()) {
    return std::nullopt;
  }
  if (!grid_.empty()) {
    const Eigen::Vector2d size = extent_max_ - extent_min_;
    const int x =
        std::min(static_cast<int>((p.x() - extent_min_.x()) / size.x() * grid_nx_), grid_nx_ - 1);
    const int y =
        std::min(static_cast<int>((p.y() - extent_min_.y()) / size.y() * grid_ny_), grid_ny_ - 1);
    const auto& cell = grid_[static_cast<std::size_t>(y * grid_nx_ + x)];
    for (auto it = cell.rbegin(); it != cell.rend(); ++it) {
      if (shapes_[static_cast<std::size_t>(*it)].Contains(p)) {
        region = *it;
        return shapes_[static_cast<std::size_t>(*it)].reflectance;
      }
    }
    return background_;
  }
  for (int i = static_cast<int>(shapes_.size()) - 1; i >= 0; --i) {
    if (shapes_[static_cast<std::size_t>(i)].Contains(p)) {
      region = i;
      return shapes_[static_cast<std::size_t>(i)].reflectance;
    }
  }
  return background_;
}

std::vector<std::string> CalibrationPlateOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(rows >= 2, "rows", rows, "must be >= 2");
  check(cols >= 2, "cols", cols, "must be >= 2");
  check(pitch_mm > 0.0, "pitch_mm", pitch_mm, "must be > 0");
  check(mark_diameter_mm > 0.0 && mark_diameter_mm < pitch_mm, "mark_diameter_mm", mark_diameter_mm,
        "must be > 0 and < pitch_mm");
  check(frame_width_mm > 0.0, "frame_width_mm", frame_width_mm, "must be > 0");
  const double marks_extent = std::max(rows - 1, cols - 1) * pitch_mm + mark_diameter_mm;
  check(frame_size_mm - 2.0 * frame_width_mm > marks_extent, "frame_size_mm", frame_size_mm,
        "must leave room for the marks inside the frame");
  check(margin_mm >= 0.0, "margin_mm", margin_mm, "must be >= 0");
  check(light_reflectance >= 0.0 && light_reflectance <= 1.0, "light_reflectance",
        light_reflectance, "must be in [0, 1]");
  check(dark_reflectance >= 0.0 && dark_reflectance <= 1.0, "dark_reflectance", dark_reflectance,
        "must be in [0, 1]");
  check(tolerance_mm >= 0.0, "tolerance_mm", tolerance_mm, "must be >= 0");
  return problems;
}

PlanarPattern MakeCalibrationPlate(const CalibrationPlateOptions& o, std::uint64_t seed,
                                   const std::string& name) {
  ThrowIfProblems("calibration plate", o.Validate());
  const double h = MFromMm(o.frame_size_mm) / 2.0;
  const double w = MFromMm(o.frame_width_mm);
  const double m = MFromMm(o.margin_mm);
  PlanarPattern plate(name, {-h - m, -h - m}, {h + m, h + m}, o.light_reflectance);
  const int frame_feature = o.rows * o.cols;
  // Dark frame as four bars (one feature: the frame is one printed part).
  plate.Add(Rectangle({-h, -h}, {h, -h + w}, o.dark_reflectance, frame_feature));
  plate.Add(Rectangle({-h, h - w}, {h, h}, o.dark_reflectance, frame_feature));
  plate.Add(Rectangle({-h, -h + w}, {-h + w, h - w}, o.dark_reflectance, frame_feature));
  plate.Add(Rectangle({h - w, -h + w}, {h, h - w}, o.dark_reflectance, frame_feature));
  // Orientation triangle in the inner corner at P0 (-x, -y).
  const double t = 2.5 * w;
  plate.Add(Polygon({{-h + w, -h + w}, {-h + w + t, -h + w}, {-h + w, -h + w + t}},
                    o.dark_reflectance, frame_feature));
  const double pitch = MFromMm(o.pitch_mm);
  const double radius = MFromMm(o.mark_diameter_mm) / 2.0;
  for (int r = 0; r < o.rows; ++r) {
    for (int c = 0; c < o.cols; ++c) {
      const Eigen::Vector2d centre((c - (o.cols - 1) / 2.0) * pitch,
                                   (r - (o.rows - 1) / 2.0) * pitch);
      const int feature = r * o.cols + c;
      plate.Add(Circle(centre, radius, o.dark_reflectance, feature));
      plate.AddFeaturePoint("mark_" + std::to_string(r) + "_" + std::to_string(c), centre, feature);
    }
  }
  plate.AddFeaturePoint("P0", {-h, -h}, frame_feature);
  plate.AddFeaturePoint("P1", {h, -h}, frame_feature);
  plate.AddFeaturePoint("P2", {-h, h}, frame_feature);
  plate.AddFeaturePoint("P3", {h, h}, frame_feature);
  PlanarPattern built = plate.MakeManufactured(MFromMm(o.tolerance_mm), seed);
  built.Prepare();
  return built;
}

PlanarPattern MakeTestPattern(double size_mm) {
  Require(size_mm > 0.0, "test pattern size_mm must be > 0, got " + std::to_string(size_mm));
  const double s = MFromMm(size_mm) / 2.0;
  PlanarPattern p("test_pattern", {-s, -s}, {s, s}, 0.8);
  // Left half: a dark half-plane with a straight vertical edge at x = -0.5 s.
  p.Add(Rectangle({-s, -s}, {-0.5 * s, s}, 0.1));
  // Discs, a ring, sectors and a slanted polygon in the right half.
  p.Add(Circle({0.0, -0.5 * s}, 0.15 * s, 0.05));
  p.Add(Ring({0.5 * s, -0.5 * s}, 0.08 * s, 0.18 * s, 0.05));
  for (int k = 0; k < 4; ++k) {
    p.Add(Sector({0.0, 0.5 * s}, 0.0, 0.2 * s, k * kPi / 2.0, k * kPi / 2.0 + kPi / 4.0, 0.05));
  }
  p.Add(Polygon({{0.35 * s, 0.3 * s}, {0.8 * s, 0.4 * s}, {0.7 * s, 0.8 * s}, {0.3 * s, 0.7 * s}},
                0.15));
  p.AddFeaturePoint("disc", {0.0, -0.5 * s}, -1);
  p.AddFeaturePoint("ring", {0.5 * s, -0.5 * s}, -1);
  p.AddFeaturePoint("sectors", {0.0, 0.5 * s}, -1);
  p.Prepare();
  return p;
}

PlanarPattern MakeSquareMarker(int id, double size_mm, double tolerance_mm, std::uint64_t seed) {
  ArtmMarkerOptions options;
  options.size_mm = size_mm;
  options.tolerance_mm = tolerance_mm;
  return MakeArtmMarker(id, options, seed);
}

PlanarPattern MakeUniformPlane(const std::string& name, double size_x_mm, double size_y_mm,
                               double reflectance) {
  Require(size_x_mm > 0.0 && size_y_mm > 0.0, "plane size must be > 0");
  const Eigen::Vector2d h(MFromMm(size_x_mm) / 2.0, MFromMm(size_y_mm) / 2.0);
  PlanarPattern p(name, -h, h, reflectance);
  p.Prepare();
  return p;
}

}  // namespace waymark::pattern
