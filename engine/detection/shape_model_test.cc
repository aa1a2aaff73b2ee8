// SPDX-License-Identifier: GPL-3.0-or-later
// Tests of SBM model creation (thesis 4.3.1): the normal image, the view edge points (sharp edges
// and silhouette kept, curved surfaces suppressed, positions on the projected CAD edges), the view
// hierarchy, model files, the cache, bad options and cancellation. Small cameras and narrow pose
// ranges keep them fast.
#include "engine/detection/shape_model.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <set>

#include "engine/cad/mesh.h"
#include "engine/core/errors.h"

namespace waymark::detection {
namespace {

constexpr double kPi = 3.14159265358979323846;

// An axis-aligned box centred at the origin, outward winding.
cad::Mesh Box(double sx, double sy, double sz) {
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 8; ++i) {
    v.emplace_back((i & 1 ? 0.5 : -0.5) * sx, (i & 2 ? 0.5 : -0.5) * sy, (i & 4 ? 0.5 : -0.5) * sz);
  }
  const std::vector<cad::Triangle> t = {
      {0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6},  // -z, +z
      {0, 1, 4}, {1, 5, 4}, {2, 6, 3}, {3, 6, 7},  // -y, +y
      {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5},  // -x, +x
  };
  return cad::Mesh(v, t);
}

CameraModel SmallCamera(int width, int height, double f) {
  return CameraModel(width, height, Intrinsics{f, f, 0.5 * (width - 1), 0.5 * (height - 1), 0.0});
}

// Camera looking at `target` from longitude/latitude (degrees) and distance, like a model view.
Pose LookFrom(double lon_deg, double lat_deg, double distance, const Eigen::Vector3d& target) {
  const double lon = lon_deg * kPi / 180.0, lat = lat_deg * kPi / 180.0;
  const Eigen::Vector3d u(std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon),
                          std::sin(lat));
  const Eigen::Vector3d z = -u;
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z) * z;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY();
  x.normalize();
  Eigen::Matrix3d object_from_camera;
  object_from_camera << x, z.cross(x), z;
  const Eigen::Matrix3d r = object_from_camera.transpose();
  return Pose(r, -(r * (target + distance * u)));
}

ShapeModelOptions OneView(double lon, double lat, double distance) {
  ShapeModelOptions o;
  o.range.longitude_min_deg = o.range.longitude_max_deg = lon;
  o.range.latitude_min_deg = o.range.latitude_max_deg = lat;
  o.range.distance_min_m = o.range.distance_max_m = distance;
  o.max_points_per_view = 100000;  // no thinning: every edge point
  return o;
}

// The model camera's view of a model point at level 0: its pixel in a camera whose principal
// point is the reference point's projection.
Eigen::Vector3d RayOf(const ShapeModel& model, const Eigen::Vector2d& relative_px) {
  const Intrinsics& k = model.camera.intrinsics();
  return Eigen::Vector3d(relative_px.x() / k.fx, relative_px.y() / k.fy, 1.0).normalized();
}

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

// Projection relative to the reference point's image (the principal point) at level 0.
Eigen::Vector2d ProjectRelative(const ShapeModel& model, const Pose& camera_from_object,
                                const Eigen::Vector3d& p_object) {
  const Eigen::Vector3d p = camera_from_object * p_object;
  const Intrinsics& k = model.camera.intrinsics();
  return Eigen::Vector2d(k.fx * p.x() / p.z(), k.fy * p.y() / p.z());
}

int LeafCount(const ShapeModel& model) {
  int leaves = 0;
  for (const ShapeView& view : model.views) leaves += view.hierarchy_level == 0 ? 1 : 0;
  return leaves;
}

TEST(NormalImageTest, BoxHasItsFaceNormalsAndSilhouette) {
  const cad::Mesh box = Box(0.04, 0.03, 0.02);
  const CameraModel camera = SmallCamera(160, 120, 300.0);
  const Pose camera_from_object = LookFrom(30.0, 55.0, 0.2, Eigen::Vector3d::Zero());
  const NormalImage image = RenderNormalImage(box, camera, camera_from_object);
  ASSERT_EQ(image.width, 160);
  ASSERT_EQ(image.height, 120);
  const Eigen::Matrix3d r = camera_from_object.rotation();
  const Eigen::Vector3d origin = camera_from_object.inverse().translation();
  int hits = 0, mismatches = 0, wrong_normals = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const Eigen::Vector3f n = image.normals[static_cast<std::size_t>(y) * image.width + x];
      const Eigen::Vector3d ray_camera = camera.Unproject(Eigen::Vector2d(x, y)).value();
      const auto hit =
          box.Intersect(origin, camera_from_object.rotation().transpose() * ray_camera, 0.0, 10.0);
      if (hit.has_value() != (n.norm() > 0.5f)) ++mismatches;
      if (!hit) continue;
      ++hits;
      EXPECT_NEAR(n.norm(), 1.0f, 1e-5f);
      const Eigen::Vector3d expected = r * hit->normal;  // outward, so it faces the camera
      if ((n.cast<double>() - expected).norm() > 1e-4) ++wrong_normals;
    }
  }
  EXPECT_GT(hits, 2000);
  // Ray and rasteriser agree at every pixel centre except where one lies exactly on an edge.
  EXPECT_LE(mismatches, 2);
  EXPECT_LE(wrong_normals, 2);
  // The three visible faces at their centres.
  const auto at = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector2d px = camera.Project(camera_from_object * p).value();
    return image
        .normals[static_cast<std::size_t>(std::lround(px.y())) * image.width + std::lround(px.x())]
        .cast<double>();
  };
  EXPECT_LT((at({0.0, 0.0, 0.01}) - r * Eigen::Vector3d::UnitZ()).norm(), 1e-6);
  EXPECT_LT((at({0.02, 0.0, 0.0}) - r * Eigen::Vector3d::UnitX()).norm(), 1e-6);
  EXPECT_LT((at({0.0, 0.015, 0.0}) - r * Eigen::Vector3d::UnitY()).norm(), 1e-6);
  EXPECT_EQ(image.normals[0], Eigen::Vector3f::Zero());  // background corner
}

TEST(NormalImageTest, MisWoundFacesStillFaceTheCamera) {
  cad::Mesh box = Box(0.04, 0.03, 0.02);
  std::vector<cad::Triangle> flipped = box.triangles();
  for (cad::Triangle& t : flipped) std::swap(t.b, t.c);
  const cad::Mesh inverted(box.vertices(), flipped);
  const CameraModel camera = SmallCamera(80, 60, 150.0);
  const Pose pose = LookFrom(10.0, 70.0, 0.2, Eigen::Vector3d::Zero());
  const NormalImage a = RenderNormalImage(box, camera, pose);
  const NormalImage b = RenderNormalImage(inverted, camera, pose);
  for (std::size_t i = 0; i < a.normals.size(); ++i) ASSERT_EQ(a.normals[i], b.normals[i]) << i;
}

// ---- edge points -------------------------------------------------------------------------------

TEST(ShapeModelTest, BoxEdgePointsLieOnTheProjectedEdges) {
  const cad::Mesh box = Box(0.04, 0.03, 0.02);
  const CameraModel camera = SmallCamera(320, 240, 600.0);
  const ShapeModelOptions options = OneView(30.0, 60.0, 0.25);
  const ShapeModel model = CreateShapeModel(box, "box", camera, options);
  ASSERT_EQ(LeafCount(model), 1);  // one leaf (and its single-child parents up the pyramid)
  const ShapeView& view = model.views[0];
  EXPECT_NEAR(model.reference_object_m.norm(), 0.0, 1e-12);  // bounding-box centre
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> edges;
  for (int a = 0; a < 8; ++a) {
    for (int bit = 1; bit < 8; bit <<= 1) {
      const int b = a | bit;
      if (b == a) continue;
      const auto corner = [](int i) {
        return Eigen::Vector3d(i & 1 ? 0.02 : -0.02, i & 2 ? 0.015 : -0.015, i & 4 ? 0.01 : -0.01);
      };
      edges.emplace_back(corner(a), corner(b));
    }
  }
  ASSERT_EQ(edges.size(), 12u);
  for (int level = 0; level < 2; ++level) {
    const double scale = std::ldexp(1.0, -level);
    ASSERT_GT(view.levels[level].size(), 100u) << level;
    double sum2 = 0.0, worst = 0.0;
    for (const ModelPoint& p : view.levels[level]) {
      double best = 1e9;
      for (const auto& [a, b] : edges) {
        best = std::min(
            best, SegmentDistance(Eigen::Vector2d(p.x, p.y),
                                  scale * ProjectRelative(model, view.camera_from_object, a),
                                  scale * ProjectRelative(model, view.camera_from_object, b)));
      }
      sum2 += best * best;
      worst = std::max(worst, best);
      EXPECT_NEAR(std::hypot(p.dx, p.dy), 1.0, 1e-5);
    }
    const double rms = std::sqrt(sum2 / view.levels[level].size());
    // Level 0 is rendered at 2x2 samples per pixel: a step lands within a quarter pixel, the peak
    // fit adds little (measured: rms 0.10, worst 0.31 px); level 1 averages level 0 (rms 0.07,
    // worst 0.46 px at the corners, where two edges meet).
    EXPECT_LT(rms, 0.2) << "level " << level;
    EXPECT_LT(worst, level == 0 ? 0.5 : 0.75) << "level " << level;
  }
  // Every visible edge (faces +x, +y, +z face the camera) is covered at level 0.
  const Eigen::Vector3d eye = view.camera_from_object.inverse().translation();
  for (const auto& [a, b] : edges) {
    const Eigen::Vector3d mid = 0.5 * (a + b);
    // An edge is visible when one of its two faces faces the camera.
    bool visible = false;
    for (int axis = 0; axis < 3; ++axis) {
      if (std::abs(mid[axis]) < 1e-9) continue;
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = mid[axis] > 0 ? 1.0 : -1.0;
      if (n.dot(eye - mid) > 0.0) visible = true;
    }
    if (!visible) continue;
    const Eigen::Vector2d pa = ProjectRelative(model, view.camera_from_object, a);
    const Eigen::Vector2d pb = ProjectRelative(model, view.camera_from_object, b);
    const int samples = static_cast<int>((pb - pa).norm());
    int covered = 0, tested = 0;
    for (int i = 3; i + 3 < samples; ++i) {
      const Eigen::Vector2d q = pa + (pb - pa) * (static_cast<double>(i) / samples);
      ++tested;
      for (const ModelPoint& p : view.levels[0]) {
        if ((Eigen::Vector2d(p.x, p.y) - q).norm() < 1.0) {
          ++covered;
          break;
        }
      }
    }
    EXPECT_GE(covered, 0.95 * tested) << "edge " << a.transpose() << " - " << b.transpose();
  }
}

// Classifies the surface a model point's sides lie on by casting rays through the model camera.
struct SideClassifier {
  const cad::Mesh& mesh;
  const ShapeModel& model;
  const ShapeView& view;

  // -1: background; 1: the hole wall (vertical faces near the hole axis); 0: anything else.
  int Classify(const Eigen::Vector2d& relative_px) const {
    const Pose object_from_camera = view.camera_from_object.inverse();
    const Eigen::Vector3d direction = object_from_camera.rotation() * RayOf(model, relative_px);
    const auto hit = mesh.Intersect(object_from_camera.translation(), direction, 0.0, 10.0);
    if (!hit) return -1;
    const Eigen::Vector3d p = object_from_camera.translation() + hit->t * direction;
    const bool wall =
        std::abs(hit->normal.z()) < 0.05 && std::hypot(p.x(), p.y()) < 0.0036 && p.z() < -0.0011;
    return wall ? 1 : 0;
  }
};

// Model points of a pyramid level with the hole wall on both sides (2 px of that level away).
int WallInteriorPoints(const cad::Mesh& mesh, const ShapeModel& model, int level = 0) {
  const ShapeView& view = model.views[0];
  const SideClassifier classify{mesh, model, view};
  const double scale = std::ldexp(1.0, level);  // level k coordinates * 2^k = level 0 ones
  int count = 0;
  for (const ModelPoint& p : view.levels[level]) {
    const Eigen::Vector2d at = scale * Eigen::Vector2d(p.x, p.y);
    const Eigen::Vector2d normal(p.dx, p.dy);
    if (classify.Classify(at - 2.0 * scale * normal) == 1 &&
        classify.Classify(at + 2.0 * scale * normal) == 1)
      ++count;
  }
  return count;
}

TEST(ShapeModelTest, CurvedHoleWallHasNoEdgesButOutlineAndRimDo) {
  const cad::Mesh part = cad::MakeDemoPart(cad::DemoCadPartOptions());
  // The demo camera's focal length (12.5 mm, 5 µm pixels): the 1 mm chamfer is 2.8–5.5 px wide,
  // so its two rims are separate edges. Model creation renders only the part's surroundings.
  constexpr double kF = 2500.0;
  const CameraModel camera = SmallCamera(640, 512, kF);
  const ShapeModelOptions options = OneView(-150.0, 60.0, 0.45);  // looking into the hole
  const ShapeModel model = CreateShapeModel(part, "demo", camera, options);
  ASSERT_EQ(LeafCount(model), 1);  // one leaf (and its single-child parents up the pyramid)
  const ShapeView& view = model.views[0];
  for (int level = 0; level < 4; ++level) {
    ASSERT_FALSE(view.levels[level].empty()) << level;
    EXPECT_EQ(WallInteriorPoints(part, model, level), 0) << "level " << level;
  }

  // The outer chamfer rim (r = 4.5 mm) and the top outline edges are found.
  const auto near_curve = [&](const std::function<Eigen::Vector3d(double)>& curve, double length) {
    const int samples = static_cast<int>(length);
    int covered = 0;
    for (int i = 0; i < samples; ++i) {
      const Eigen::Vector2d q =
          ProjectRelative(model, view.camera_from_object, curve(i * 1.0 / samples));
      for (const ModelPoint& p : view.levels[0]) {
        if ((Eigen::Vector2d(p.x, p.y) - q).norm() < 1.0) {
          ++covered;
          break;
        }
      }
    }
    return static_cast<double>(covered) / samples;
  };
  const double rim_px = 2.0 * kPi * 0.0045 * kF / 0.45;
  EXPECT_GT(near_curve(
                [](double t) {
                  return Eigen::Vector3d(0.0045 * std::cos(2 * kPi * t),
                                         0.0045 * std::sin(2 * kPi * t), 0.0);
                },
                rim_px),
            0.95);
  // The -y top edge from (-30, -20) to (70, -20) mm (inset 2 mm from the corners).
  EXPECT_GT(near_curve([](double t) { return Eigen::Vector3d(-0.028 + 0.096 * t, -0.02, 0.0); },
                       0.096 * kF / 0.45),
            0.95);

  // Without the smooth-patch test and with a low threshold the wall's facets do give edges:
  // the suppression above is the patch test, not luck.
  ShapeModelOptions loose = options;
  loose.min_face_angle_deg = 0.0;
  loose.min_contrast = 0.05;
  const ShapeModel noisy = CreateShapeModel(part, "demo", camera, loose);
  EXPECT_GT(WallInteriorPoints(part, noisy), 5);
}

TEST(ShapeModelTest, RoundedEdgesGiveNoEdgeBetweenTopAndSide) {
  // The real part's rounded top outline: the rounding's facets are one smooth patch with the top
  // and the side, so only the silhouette remains there; the sharp CAD part has both lines.
  cad::DemoPartOptions rounded = cad::DemoCadPartOptions();
  rounded.edge_round_mm = 2.0;
  const cad::Mesh part = cad::MakeDemoPart(rounded);
  const CameraModel camera = SmallCamera(640, 512, 1250.0);
  // Looking at the -y side from above: the -y top edge is an interior line of the view.
  const ShapeModelOptions options = OneView(-90.0, 45.0, 0.45);
  const ShapeModel model = CreateShapeModel(part, "rounded", camera, options);
  const ShapeModel sharp =
      CreateShapeModel(cad::MakeDemoPart(cad::DemoCadPartOptions()), "sharp", camera, options);
  const auto count_near_top_edge = [&](const ShapeModel& m) {
    const ShapeView& view = m.views[0];
    // The top/side boundary of the -y face, mid part (x in [-10, 50] mm), rounding's middle.
    int count = 0;
    for (int i = 0; i <= 60; ++i) {
      const Eigen::Vector3d p(-0.010 + 0.001 * i, -0.0194, -0.0006);
      const Eigen::Vector2d q = ProjectRelative(m, view.camera_from_object, p);
      for (const ModelPoint& mp : view.levels[0]) {
        if ((Eigen::Vector2d(mp.x, mp.y) - q).norm() < 1.5) {
          ++count;
          break;
        }
      }
    }
    return count;
  };
  EXPECT_GT(count_near_top_edge(sharp), 55);
  EXPECT_EQ(count_near_top_edge(model), 0);
}

TEST(ShapeModelTest, LevelsWithTooFewPointsAreNotUsed) {
  // A 4 x 3 x 2 cm box at 0.5 m through a 150 px focal length: 12 px across at level 0 (about 40
  // edge points), 6 px at level 1 (about 18), 3 px at level 2 (fewer than min_points_per_level =
  // 12): the hierarchy stops at level 1.
  ShapeModelOptions options = OneView(0.0, 80.0, 0.5);
  options.pyramid_levels = 4;
  options.max_points_per_view = 600;
  const ShapeModel model =
      CreateShapeModel(Box(0.04, 0.03, 0.02), "box", SmallCamera(64, 48, 150.0), options);
  int top = 0;
  for (const ShapeView& v : model.views) top = std::max(top, v.hierarchy_level);
  EXPECT_EQ(top, 1);
  EXPECT_FALSE(model.views[0].levels[1].empty());
  for (const ShapeView& v : model.views) {
    EXPECT_TRUE(v.levels[2].empty());
    EXPECT_TRUE(v.levels[3].empty());
  }
}

// ---- views and hierarchy -----------------------------------------------------------------------

ShapeModelOptions SmallRange() {
  ShapeModelOptions o;
  o.range.longitude_min_deg = -20.0;
  o.range.longitude_max_deg = 20.0;
  o.range.latitude_min_deg = 70.0;
  o.range.latitude_max_deg = 90.0;
  o.range.distance_min_m = 0.44;
  o.range.distance_max_m = 0.48;
  o.pyramid_levels = 3;
  o.view_step_px = 4.0;
  o.distance_step_px = 8.0;
  return o;
}

const cad::Mesh& DemoPart() {
  static const cad::Mesh part = cad::MakeDemoPart(cad::DemoCadPartOptions());
  return part;
}

const ShapeModel& SmallModel() {
  static const ShapeModel model =
      CreateShapeModel(DemoPart(), "demo-cad", SmallCamera(320, 256, 312.5), SmallRange());
  return model;
}

TEST(ShapeModelTest, ViewsLookAtTheReferencePointFromInsideThePoseRange) {
  const ShapeModel& model = SmallModel();
  const cad::Mesh& part = DemoPart();
  EXPECT_LT((model.reference_object_m - 0.5 * (part.BoundsMin() + part.BoundsMax())).norm(), 1e-12);
  const PoseRange& range = model.options.range;
  int leaves = 0;
  for (const ShapeView& view : model.views) {
    const Eigen::Vector3d r = view.camera_from_object * model.reference_object_m;
    EXPECT_NEAR(r.x(), 0.0, 1e-12);
    EXPECT_NEAR(r.y(), 0.0, 1e-12);
    EXPECT_NEAR(r.z(), view.distance_m, 1e-12);
    EXPECT_GE(view.distance_m, range.distance_min_m);
    EXPECT_LE(view.distance_m, range.distance_max_m);
    EXPECT_GE(view.latitude_deg, range.latitude_min_deg - 1e-9);
    EXPECT_LE(view.latitude_deg, range.latitude_max_deg + 1e-9);
    if (view.latitude_deg < 89.999) {
      EXPECT_GE(view.longitude_deg, range.longitude_min_deg - 1e-9);
      EXPECT_LE(view.longitude_deg, range.longitude_max_deg + 1e-9);
    }
    // The camera sits at the view's longitude and latitude.
    const Eigen::Vector3d eye = view.camera_from_object.inverse().translation();
    const Eigen::Vector3d u = (eye - model.reference_object_m).normalized();
    EXPECT_NEAR(std::asin(u.z()) * 180.0 / kPi, view.latitude_deg, 1e-6);
    if (view.hierarchy_level == 0) ++leaves;
  }
  // Distances: 0.44–0.48 m is a scale of ln(48/44) = 8.7 %; 8 px at R ≈ 48 px is 16.6 %: 1 bin.
  std::set<double> distances;
  for (const ShapeView& view : model.views) distances.insert(view.distance_m);
  EXPECT_EQ(distances.size(), 1u);
  // The range's corners have a leaf view within one step (4 px / R ≈ 4.7°).
  const double radius_px = 312.5 * 0.0592 / 0.44;
  const double step_deg = 4.0 / radius_px * 180.0 / kPi;
  for (const double lon : {-20.0, 20.0}) {
    double best = 1e9;
    for (const ShapeView& view : model.views) {
      if (view.hierarchy_level != 0) continue;
      const double d_lat = view.latitude_deg - 70.0;
      const double d_lon = (view.longitude_deg - lon) * std::cos(70.0 * kPi / 180.0);
      best = std::min(best, std::hypot(d_lat, d_lon));
    }
    EXPECT_LT(best, step_deg) << lon;
  }
  EXPECT_GT(leaves, 10);
}

TEST(ShapeModelTest, HierarchyIsAForestOverAllLeafViews) {
  const ShapeModel& model = SmallModel();
  const int n = static_cast<int>(model.views.size());
  ASSERT_FALSE(model.roots.empty());
  int top = 0;
  for (const ShapeView& v : model.views) top = std::max(top, v.hierarchy_level);
  EXPECT_EQ(top, 2);  // three pyramid levels, all usable
  std::vector<int> reached(n, 0);
  std::function<void(int)> descend = [&](int i) {
    ++reached[i];
    for (const int c : model.views[i].children) {
      ASSERT_EQ(model.views[c].parent, i);
      ASSERT_EQ(model.views[c].hierarchy_level, model.views[i].hierarchy_level - 1);
      descend(c);
    }
  };
  for (const int root : model.roots) {
    EXPECT_EQ(model.views[root].parent, -1);
    EXPECT_EQ(model.views[root].hierarchy_level, top);
    descend(root);
  }
  int leaves = 0;
  for (int i = 0; i < n; ++i) {
    const ShapeView& v = model.views[i];
    EXPECT_EQ(reached[i], 1) << "view " << i;  // every view under exactly one root
    if (v.hierarchy_level < top) {
      EXPECT_GE(v.parent, 0) << "view " << i;
    }
    if (v.hierarchy_level == 0) {
      ++leaves;
      EXPECT_TRUE(v.children.empty());
    } else {
      EXPECT_FALSE(v.children.empty());
    }
    // A view has points from its hierarchy level up, as many as allowed.
    for (int level = 0; level < 3; ++level) {
      if (level < v.hierarchy_level) continue;
      EXPECT_GE(static_cast<int>(v.levels[level].size()), model.options.min_points_per_level);
      EXPECT_LE(static_cast<int>(v.levels[level].size()), model.options.max_points_per_view);
    }
  }
  // Leaves are the sampled views, stored first; merging left fewer roots than leaves.
  for (int i = 0; i < leaves; ++i) EXPECT_EQ(model.views[i].hierarchy_level, 0);
  EXPECT_LT(model.roots.size() * 3, static_cast<std::size_t>(leaves));
}

TEST(ShapeModelTest, SameInputGivesTheSameModel) {
  const ShapeModel again =
      CreateShapeModel(DemoPart(), "demo-cad", SmallCamera(320, 256, 312.5), SmallRange());
  const ShapeModel& model = SmallModel();
  ASSERT_EQ(again.views.size(), model.views.size());
  EXPECT_EQ(again.roots, model.roots);
  for (std::size_t i = 0; i < model.views.size(); ++i) {
    ASSERT_EQ(again.views[i].levels.size(), model.views[i].levels.size());
    for (std::size_t l = 0; l < model.views[i].levels.size(); ++l) {
      ASSERT_EQ(again.views[i].levels[l].size(), model.views[i].levels[l].size());
      for (std::size_t p = 0; p < model.views[i].levels[l].size(); ++p) {
        EXPECT_EQ(again.views[i].levels[l][p].x, model.views[i].levels[l][p].x);
        EXPECT_EQ(again.views[i].levels[l][p].dy, model.views[i].levels[l][p].dy);
      }
    }
  }
}

TEST(ShapeModelTest, DemoPoseRangeIsValid) {
  const PoseRange range = DemoPartPoseRange();
  EXPECT_TRUE(range.Validate().empty());
  EXPECT_DOUBLE_EQ(range.distance_min_m, 0.42);
  EXPECT_DOUBLE_EQ(range.distance_max_m, 0.50);
  EXPECT_DOUBLE_EQ(range.latitude_min_deg, 60.0);
  EXPECT_DOUBLE_EQ(range.roll_max_deg - range.roll_min_deg, 360.0);
}

// ---- files and cache ---------------------------------------------------------------------------

class ShapeModelFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("waymark_shape_model_test_" + std::to_string(std::random_device{}()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Read(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  void Write(const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  std::filesystem::path dir_;
};

void ExpectSameModel(const ShapeModel& a, const ShapeModel& b) {
  EXPECT_EQ(a.key, b.key);
  EXPECT_EQ(a.cad_fingerprint, b.cad_fingerprint);
  EXPECT_EQ(a.camera.width(), b.camera.width());
  EXPECT_EQ(a.camera.height(), b.camera.height());
  EXPECT_EQ(a.camera.Parameters(), b.camera.Parameters());
  EXPECT_EQ(ShapeModelKey("x", a.camera, a.options), ShapeModelKey("x", b.camera, b.options));
  EXPECT_EQ(a.reference_object_m, b.reference_object_m);
  EXPECT_EQ(a.build_seconds, b.build_seconds);
  EXPECT_EQ(a.roots, b.roots);
  ASSERT_EQ(a.views.size(), b.views.size());
  for (std::size_t i = 0; i < a.views.size(); ++i) {
    const ShapeView& u = a.views[i];
    const ShapeView& v = b.views[i];
    EXPECT_EQ(u.camera_from_object.matrix(), v.camera_from_object.matrix());
    EXPECT_EQ(u.longitude_deg, v.longitude_deg);
    EXPECT_EQ(u.latitude_deg, v.latitude_deg);
    EXPECT_EQ(u.distance_m, v.distance_m);
    EXPECT_EQ(u.hierarchy_level, v.hierarchy_level);
    EXPECT_EQ(u.parent, v.parent);
    EXPECT_EQ(u.children, v.children);
    ASSERT_EQ(u.levels.size(), v.levels.size());
    for (std::size_t l = 0; l < u.levels.size(); ++l) {
      ASSERT_EQ(u.levels[l].size(), v.levels[l].size());
      for (std::size_t p = 0; p < u.levels[l].size(); ++p) {
        EXPECT_EQ(u.levels[l][p].x, v.levels[l][p].x);
        EXPECT_EQ(u.levels[l][p].y, v.levels[l][p].y);
        EXPECT_EQ(u.levels[l][p].dx, v.levels[l][p].dx);
        EXPECT_EQ(u.levels[l][p].dy, v.levels[l][p].dy);
      }
    }
  }
}

TEST_F(ShapeModelFileTest, SaveThenLoadGivesTheSameModel) {
  const ShapeModel& model = SmallModel();
  const auto path = dir_ / "model.wsm";
  SaveShapeModel(model, path);
  ExpectSameModel(LoadShapeModel(path), model);
}

TEST_F(ShapeModelFileTest, CorruptTruncatedAndForeignFilesAreRefused) {
  const auto path = dir_ / "model.wsm";
  SaveShapeModel(SmallModel(), path);
  const std::string good = Read(path);
  const auto bad = dir_ / "bad.wsm";
  // Truncated anywhere.
  for (const std::size_t size : {std::size_t{0}, std::size_t{5}, std::size_t{12}, std::size_t{40},
                                 good.size() / 2, good.size() - 9, good.size() - 1}) {
    Write(bad, good.substr(0, size));
    EXPECT_THROW(LoadShapeModel(bad), BadInput) << "size " << size;
  }
  // One flipped bit anywhere (header, points, checksum).
  for (const std::size_t at : {std::size_t{3}, std::size_t{9}, std::size_t{30}, good.size() / 3,
                               good.size() / 2, good.size() - 3}) {
    std::string flipped = good;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x10);
    Write(bad, flipped);
    EXPECT_THROW(LoadShapeModel(bad), BadInput) << "byte " << at;
  }
  // Extra bytes, a foreign file, another version.
  Write(bad, good + "x");
  EXPECT_THROW(LoadShapeModel(bad), BadInput);
  Write(bad, "solid box\nfacet normal 0 0 1\n");
  EXPECT_THROW(LoadShapeModel(bad), BadInput);
  std::string version = good;
  version[8] = 7;
  Write(bad, version);
  try {
    LoadShapeModel(bad);
    ADD_FAILURE() << "version 7 accepted";
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("version 7"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadShapeModel(dir_ / "missing.wsm"), EnvironmentError);
}

TEST_F(ShapeModelFileTest, CacheIsHitTheSecondTime) {
  const CameraModel camera = SmallCamera(320, 256, 312.5);
  const ShapeModelOptions options = SmallRange();
  RecordingProgress progress;
  const ShapeModel first =
      LoadOrCreateShapeModel(dir_, DemoPart(), "demo-cad", camera, options, progress);
  const auto path = dir_ / (ShapeModelKey("demo-cad", camera, options) + ".wsm");
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_EQ(first.key, ShapeModelKey("demo-cad", camera, options));
  // No temporary files left behind.
  int files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1);
  // A cancelled token would stop a new build: the second call must come from the file.
  CancellationToken cancelled;
  cancelled.Cancel();
  const ShapeModel second = LoadOrCreateShapeModel(dir_, DemoPart(), "demo-cad", camera, options,
                                                   NullProgress::Instance(), cancelled);
  ExpectSameModel(second, first);
  // Another key (a changed option) is a new build.
  ShapeModelOptions other = options;
  other.min_contrast = 0.35;
  EXPECT_NE(ShapeModelKey("demo-cad", camera, other), first.key);
  EXPECT_THROW(LoadOrCreateShapeModel(dir_, DemoPart(), "demo-cad", camera, other,
                                      NullProgress::Instance(), cancelled),
               Cancelled);
  // A damaged cache file is rebuilt, not trusted.
  Write(path, Read(path).substr(0, 100));
  const ShapeModel rebuilt = LoadOrCreateShapeModel(dir_, DemoPart(), "demo-cad", camera, options);
  EXPECT_EQ(rebuilt.views.size(), first.views.size());
  EXPECT_NO_THROW(LoadShapeModel(path));
}

TEST(ShapeModelKeyTest, KeyChangesWithEveryInput) {
  const CameraModel camera = SmallCamera(320, 256, 312.5);
  const ShapeModelOptions options = SmallRange();
  const std::string key = ShapeModelKey("a", camera, options);
  EXPECT_EQ(key, ShapeModelKey("a", camera, options));
  EXPECT_NE(key, ShapeModelKey("b", camera, options));
  EXPECT_NE(key, ShapeModelKey("a", SmallCamera(320, 256, 312.6), options));
  ShapeModelOptions o = options;
  o.range.distance_max_m = 0.49;
  EXPECT_NE(key, ShapeModelKey("a", camera, o));
  o = options;
  o.max_points_per_view = 601;
  EXPECT_NE(key, ShapeModelKey("a", camera, o));
  for (const char c : key) EXPECT_TRUE(std::isalnum(static_cast<unsigned char>(c)) || c == '-');
}

// ---- bad input and cancellation ----------------------------------------------------------------

TEST(ShapeModelTest, InvalidOptionsAreRefusedWithEveryProblem) {
  ShapeModelOptions o;
  EXPECT_TRUE(o.Validate().empty());
  o.range.latitude_min_deg = 95.0;
  o.range.distance_min_m = -1.0;
  o.pyramid_levels = 0;
  o.min_contrast = 0.0;
  o.merge_similarity = 1.5;
  o.view_step_px = 0.0;
  o.max_points_per_view = 2;
  const std::vector<std::string> problems = o.Validate();
  for (const char* field :
       {"range.latitude_min_deg", "range.distance_min_m", "pyramid_levels", "min_contrast",
        "merge_similarity", "view_step_px", "max_points_per_view"}) {
    bool found = false;
    for (const std::string& p : problems) found |= p.rfind(field, 0) == 0;
    EXPECT_TRUE(found) << field;
  }
  try {
    CreateShapeModel(DemoPart(), "x", SmallCamera(320, 256, 312.5), o);
    ADD_FAILURE() << "bad options accepted";
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("pyramid_levels"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("merge_similarity"), std::string::npos);
  }
  PoseRange r;
  r.longitude_min_deg = 10.0;
  r.longitude_max_deg = -10.0;
  r.roll_min_deg = -200.0;
  EXPECT_EQ(r.Validate().size(), 2u);
}

TEST(ShapeModelTest, UnusableInputIsRefused) {
  const CameraModel camera = SmallCamera(320, 256, 312.5);
  EXPECT_THROW(CreateShapeModel(cad::Mesh(), "x", camera, SmallRange()), BadInput);
  EXPECT_THROW(CreateShapeModel(DemoPart(), "x", CameraModel(), SmallRange()), BadInput);
  ShapeModelOptions inside = SmallRange();
  inside.range.distance_min_m = 0.03;  // the camera would be inside the part
  EXPECT_THROW(CreateShapeModel(DemoPart(), "x", camera, inside), BadInput);
  ShapeModelOptions too_fine = SmallRange();
  too_fine.range = DemoPartPoseRange();
  too_fine.view_step_px = 0.5;
  too_fine.distance_step_px = 0.5;
  EXPECT_THROW(CreateShapeModel(DemoPart(), "x", SmallCamera(2560, 2048, 2500.0), too_fine),
               BadInput);
}

class CancelAfterFirstReport final : public ProgressSink {
 public:
  explicit CancelAfterFirstReport(CancellationToken token) : token_(std::move(token)) {}
  void Report(double, std::string_view) override {
    ++reports_;
    token_.Cancel();
  }
  std::atomic<int> reports_{0};

 private:
  CancellationToken token_;
};

TEST(ShapeModelTest, CancellationStopsTheBuild) {
  CancellationToken token;
  token.Cancel();
  EXPECT_THROW(CreateShapeModel(DemoPart(), "x", SmallCamera(320, 256, 312.5), SmallRange(),
                                NullProgress::Instance(), token),
               Cancelled);
  CancellationToken later;
  CancelAfterFirstReport progress(later);
  EXPECT_THROW(CreateShapeModel(DemoPart(), "x", SmallCamera(320, 256, 312.5), SmallRange(),
                                progress, later),
               Cancelled);
  EXPECT_GE(progress.reports_.load(), 1);
}

TEST(ShapeModelTest, ProgressReachesOne) {
  RecordingProgress progress;
  ShapeModelOptions o = SmallRange();
  o.range.longitude_min_deg = o.range.longitude_max_deg = 0.0;
  o.range.latitude_min_deg = 80.0;
  CreateShapeModel(DemoPart(), "x", SmallCamera(320, 256, 312.5), o, progress);
  EXPECT_DOUBLE_EQ(progress.last_fraction(), 1.0);
  EXPECT_GE(progress.report_count(), 2);
}

}  // namespace
}  // namespace waymark::detection
