// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Planar patterns: vector shapes (polygons, circles, rings, sectors) with a reflectance, drawn on a
// rigid plane (calibration plates, printed markers, test targets). One definition serves the
// simulator's renderer, the detectors (which expect the same geometry) and the sheet printer. The
// renderer asks for the reflectance at a point of the plane and gets it exactly (point-in-shape
// tests), so rendered edges carry no texture-resampling bias.
//
// Frame and units: plane coordinates (x, y) in metres in the pattern's own frame (plate frame,
// marker frame); the plane is z = 0 of that frame and its visible side faces +z.
//
// Manufacturing tolerance: a pattern keeps its nominal (design) shapes and its true (as built)
// shapes. MakeManufactured() moves each feature by a seeded random offset, uniform in a disc of
// radius tolerance/2, so the distance between any two features is off by at most the tolerance
// (the way the thesis states plate tolerances: ±0.03 mm between two points, 5.2).

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace waymark::pattern {

enum class ShapeKind {
  kPolygon,  // simple polygon (convex or not), vertices counter-clockwise or clockwise
  kCircle,   // disc of radius `radius_m`
  kRing,     // annulus inner_radius_m <= r <= radius_m
  kSector,   // part of a disc (or ring when inner_radius_m > 0) between two angles
};

struct Shape {
  ShapeKind kind = ShapeKind::kCircle;
  double reflectance = 0.0;                          // 0 (black) .. 1 (white)
  std::vector<Eigen::Vector2d> vertices;             // kPolygon: corners, metres
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // circle/ring/sector centre, metres
  double radius_m = 0.0;                             // outer radius, metres
  double inner_radius_m = 0.0;                       // ring/sector inner radius, metres
  double start_angle_rad = 0.0;                      // sector: from this angle (x axis = 0)
  double end_angle_rad = 0.0;                        // sector: counter-clockwise to this
  int feature = -1;  // index of the feature this shape belongs to (moved together), -1: none

  bool Contains(const Eigen::Vector2d& p) const;
  // Axis-aligned bounds, metres: (min, max).
  void Bounds(Eigen::Vector2d& min, Eigen::Vector2d& max) const;
  // Same shape moved by `offset`.
  Shape Translated(const Eigen::Vector2d& offset) const;
};

Shape Polygon(std::vector<Eigen::Vector2d> vertices, double reflectance, int feature = -1);
Shape Rectangle(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double reflectance,
                int feature = -1);
Shape Circle(const Eigen::Vector2d& center, double radius_m, double reflectance, int feature = -1);
Shape Ring(const Eigen::Vector2d& center, double inner_radius_m, double outer_radius_m,
           double reflectance, int feature = -1);
Shape Sector(const Eigen::Vector2d& center, double inner_radius_m, double outer_radius_m,
             double start_angle_rad, double end_angle_rad, double reflectance, int feature = -1);

// A named feature point of a pattern (a mark centre, a marker corner), nominal and as built.
struct FeaturePoint {
  std::string name;                                   // "mark_3_4", "P0", "corner_2"
  Eigen::Vector2d nominal = Eigen::Vector2d::Zero();  // design position, metres
  Eigen::Vector2d truth = Eigen::Vector2d::Zero();    // as-built position, metres
  int feature = -1;                                   // feature index it moves with (-1: none)
};

class PlanarPattern {
 public:
  PlanarPattern() = default;
  // The pattern covers the rectangle [extent_min, extent_max] (the plate body) filled with
  // `background` where no shape lies. Later shapes are painted over earlier ones.
  PlanarPattern(std::string name, const Eigen::Vector2d& extent_min,
                const Eigen::Vector2d& extent_max, double background);

  void Add(Shape shape);
  void AddFeaturePoint(std::string name, const Eigen::Vector2d& nominal, int feature);

  // Moves each feature index >= 0 by a seeded random offset of at most tolerance_m / 2 (uniform
  // in a disc), keeping the nominal shapes. Deterministic for a given seed.
  PlanarPattern MakeManufactured(double tolerance_m, std::uint64_t seed) const;
  // As-built geometry from a continuous map of nominal to true plane positions (for patterns
  // whose features share vertices, like a chessboard's corners): polygon vertices, disc centres
  // and feature points are mapped; `tolerance_m` is recorded as the pattern's tolerance.
  PlanarPattern MakeWarped(
      double tolerance_m,
      const std::function<Eigen::Vector2d(const Eigen::Vector2d&)>& true_from_nominal) const;

  // Reflectance at a point of the plane (true geometry); nullopt outside the extent.
  std::optional<double> Reflectance(const Eigen::Vector2d& p) const;
  // Like Reflectance, plus the index of the topmost shape there (-1 for background), so the
  // renderer can tell when samples of one pixel fall into different regions.
  std::optional<double> Evaluate(const Eigen::Vector2d& p, int& region) const;

  const std::string& name() const { return name_; }
  const Eigen::Vector2d& extent_min() const { return extent_min_; }
  const Eigen::Vector2d& extent_max() const { return extent_max_; }
  double background() const { return background_; }
  const std::vector<Shape>& shapes() const { return shapes_; }           // as built
  const std::vector<Shape>& nominal_shapes() const { return nominal_; }  // design
  const std::vector<FeaturePoint>& feature_points() const { return points_; }
  std::optional<FeaturePoint> FindFeaturePoint(const std::string& name) const;
  double tolerance_m() const { return tolerance_m_; }
  // Smallest dimension of any shape (polygon bounding box side, disc diameter, ring or sector
  // width), metres; +inf without shapes. The renderer's coarse sampling must resolve it.
  double MinFeatureSizeM() const;

  // Builds the acceleration grid (Add() invalidates it). Call before sharing the pattern between
  // rendering threads; Evaluate() falls back to a linear scan while it is not built.
  void Prepare();

 private:
  std::string name_;
  Eigen::Vector2d extent_min_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d extent_max_ = Eigen::Vector2d::Zero();
  double background_ = 1.0;
  std::vector<Shape> shapes_;
  std::vector<Shape> nominal_;
  std::vector<FeaturePoint> points_;
  double tolerance_m_ = 0.0;
  // Uniform acceleration grid over the extent: for each cell, the shapes overlapping it, in
  // painting order.
  int grid_nx_ = 0;
  int grid_ny_ = 0;
  std::vector<std::vector<int>> grid_;
};

// HALCON-style circle-mark calibration plate (thesis Figure 72): rows x cols dark marks of
// diameter mark_diameter_mm at `pitch_mm` centred on the plate origin, a dark square frame whose
// outer corners are the plate points P0..P3, and a dark triangle in the frame's corner at P0 as
// the orientation feature. Plate frame: x along columns, y along rows, origin at the centre mark.
struct CalibrationPlateOptions {
  int rows = 7;                     // marks per column
  int cols = 7;                     // marks per row
  double pitch_mm = 12.5;           // distance between neighbouring mark centres, mm
  double mark_diameter_mm = 6.25;   // mark diameter, mm (HALCON: half the pitch)
  double frame_size_mm = 112.5;     // distance between the frame corners P0..P3, mm
  double frame_width_mm = 3.125;    // width of the dark frame, mm
  double margin_mm = 6.0;           // light border outside the frame, mm
  double light_reflectance = 0.85;  // plate background
  double dark_reflectance = 0.04;   // marks, frame, orientation triangle
  double tolerance_mm = 0.03;       // ± between two features (IDS/HALCON plate)

  // Every problem at once: "field: rule, got value".
  std::vector<std::string> Validate() const;
};

// Feature points: "mark_R_C" (row R, column C from the top-left, as built) and "P0".."P3"
// (frame corners: P0 (-x,-y), P1 (+x,-y), P2 (-x,+y), P3 (+x,+y)). Marks are features
// 0..rows*cols-1.
PlanarPattern MakeCalibrationPlate(const CalibrationPlateOptions& options, std::uint64_t seed,
                                   const std::string& name = "calibration_plate");

// Generic test target with every shape kind (discs, rings, sectors, polygons, straight edges)
// on a size_mm x size_mm light square centred on the origin; exact, no tolerance.
PlanarPattern MakeTestPattern(double size_mm = 100.0);

// The square marker of the scenarios: the 3D ARToolKit marker (artm_marker.h, MakeArtmMarker)
// of outer side size_mm, ids 0..kArtmMaxId. Feature points "corner_0".."corner_3" (outer
// corners, counter-clockwise from (-,-)).
PlanarPattern MakeSquareMarker(int id, double size_mm, double tolerance_mm, std::uint64_t seed);

// Uniform plane (a table top), size in mm, centred on the origin.
PlanarPattern MakeUniformPlane(const std::string& name, double size_x_mm, double size_y_mm,
                               double reflectance);

}  // namespace waymark::pattern
