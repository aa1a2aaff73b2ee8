// SPDX-License-Identifier: GPL-3.0-or-later
// The search of shape-based 3D matching (thesis 4.3.1, after Ulrich, Wiedemann and Steger's
// find_shape_model_3d): an exhaustive scan of the root views over in-plane rotation and position
// at the top pyramid level, scored by the polarity-free gradient-direction similarity
//   s = 1/n · Σ_i |<d_i, e(q_i)>|   (d_i the model normal, e the unit image gradient, 0 where
//                                    the image has no gradient above the amplitude threshold)
// with Steger's greedy early termination, then tracking of every candidate down the pyramid and
// the view tree, and the 6-DOF Levenberg–Marquardt refinement (pose_refinement.h).
//
// Perspective correction: a view is modelled with the reference point on the optical axis. A
// match whose reference point lies on the ray r_p of raw pixel p is that view turned by the
// rotation R_p that takes the optical axis onto r_p (about the projection centre: an exact
// homography K·R_p·K⁻¹ of the view image), so every model point is warped through
// R_p·Rz(roll)·K_model⁻¹ and then projected by the calibrated camera (distortion included). The
// pose of the match is R_p · Rz(roll) · view.camera_from_object.

#include "engine/detection/shape_search.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "engine/core/errors.h"
#include "engine/core/validation.h"
#include "engine/geometry/rotation.h"

namespace waymark::detection {

std::vector<std::string> SearchOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(std::isfinite(min_score) && min_score > 0.0 && min_score <= 1.0, "min_score", min_score,
        "must be in (0, 1]");
  check(std::isfinite(greediness) && greediness >= 0.0 && greediness <= 1.0, "greediness",
        greediness, "must be in [0, 1]");
  check(max_matches >= 1, "max_matches", max_matches, "must be >= 1");
  check(std::isfinite(max_overlap) && max_overlap >= 0.0 && max_overlap <= 1.0, "max_overlap",
        max_overlap, "must be in [0, 1]");
  if (prior) {
    check(std::isfinite(prior->position_range_m) && prior->position_range_m > 0.0,
          "prior.position_range_m", prior->position_range_m, "must be > 0");
    check(std::isfinite(prior->angle_range_deg) && prior->angle_range_deg > 0.0 &&
              prior->angle_range_deg <= 180.0,
          "prior.angle_range_deg", prior->angle_range_deg, "must be in (0, 180]");
    const Eigen::Matrix4d m = prior->camera_from_object.matrix();
    check(m.allFinite(), "prior.camera_from_object", m.allFinite() ? 0.0 : NAN, "must be finite");
    const double z = prior->camera_from_object.translation().z();
    check(!std::isfinite(z) || z > 0.0, "prior.camera_from_object.z_m", z,
          "must be > 0 (the object in front of the camera)");
  }
  if (refine) {
    for (const std::string& p : refinement.Validate()) problems.push_back("refinement." + p);
  }
  return problems;
}

namespace {

using Clock = std::chrono::steady_clock;

// Top-level roll step: the farthest model point moves this far (px at the level) per step; the
// tracking at each finer level halves it (in px of that level it stays the same).
constexpr double kRollStepPx = 2.0;
// Scores at coarse levels are lower than at level 0 (blur, pose discretisation, the tile
// approximation of the perspective warp): level l keeps candidates above
// min_score · max(0.5, 1 - kCoarseSlackPerLevel · l) (tuned on the rendered demo part: at 0.07
// a part 15° off the axis was lost at level 2).
constexpr double kCoarseSlackPerLevel = 0.12;
// Points used by the exhaustive top-level scan (evenly thinned; tracking uses all).
constexpr int kMaxScanPoints = 96;
// The top-level scan warps the model exactly at the centre of tiles of this angular size (rad;
// 200 px at 2560 x 2048 with f = 2500 px): across half a tile the perspective stretch changes by
// at most 2·tanθ/cos²θ · 0.04 ≈ 6 % at the image corner (θ = 33°): ~1 px at the outline of the
// ~20 px top-level part (full sensor, scan level 4), less nearer the centre.
constexpr double kTileAngleRad = 0.08;
// When the model's top level still shows the part this large (radius, px), the scan runs one
// level higher on the root views' top-level points halved (one per pixel): 4x fewer positions,
// 2x fewer rolls and zooms.
constexpr double kMinScanRadiusPx = 16.0;
// Views each candidate may continue with at the next level.
// (Measured on the demo part at 640 x 512, 10 random placements on the measurement plate: with
// 3 branches the whole-image search lost the part in 2 of 10 left and 5 of 10 right images whose
// prior search found it at the same threshold; the best child at a coarse level is often a
// neighbour of the true view's ancestor. With 8 every one of them was found.)
constexpr std::size_t kBranches = 8;

double ThresholdAtLevel(double min_score, int level) {
  return min_score * std::max(0.5, 1.0 - kCoarseSlackPerLevel * level);
}

double WrapRad(double a) {
  a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
  if (a < 0.0) a += 2.0 * std::numbers::pi;
  return a - std::numbers::pi;
}

Eigen::Matrix3d RotZ(double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// The rotation that takes the optical axis onto the unit ray (the smallest such rotation).
Eigen::Matrix3d RotationToRay(const Eigen::Vector3d& ray) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), ray.normalized())
      .toRotationMatrix();
}

// The in-plane rotation best aligning b's pose with a's: Rz(roll)·R_b ≈ R_a.
double RollToAlign(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Matrix3d q = a * b.transpose();
  return std::atan2(q(1, 0) - q(0, 1), q(0, 0) + q(1, 1));
}

double RollBetween(const ShapeView& parent, const ShapeView& child) {
  return RollToAlign(parent.camera_from_object.rotation(), child.camera_from_object.rotation());
}

// Unit gradient directions of one pyramid level over a rectangle (level px; zero outside the
// image and where the gradient magnitude is below the threshold).
struct GradientLevel {
  int x0 = 0, y0 = 0, width = 0, height = 0;  // covered rectangle, level px
  std::vector<float> gx, gy;                  // row-major over the rectangle

  bool Inside(int x, int y) const {
    return x >= x0 && y >= y0 && x < x0 + width && y < y0 + height;
  }
  std::size_t Index(int x, int y) const {
    return static_cast<std::size_t>(y - y0) * width + (x - x0);
  }
};

GradientLevel ComputeGradients(const cv::Mat& image, const cv::Rect& rect, double sigma_px,
                               double min_amplitude) {
  GradientLevel g;
  g.x0 = rect.x;
  g.y0 = rect.y;
  g.width = std::max(0, rect.width);
  g.height = std::max(0, rect.height);
  g.gx.assign(static_cast<std::size_t>(g.width) * g.height, 0.0f);
  g.gy.assign(g.gx.size(), 0.0f);
  const cv::Rect inside = rect & cv::Rect(0, 0, image.cols, image.rows);
  if (inside.area() == 0) return g;
  // Filter a margin around the rectangle so that its border sees its true neighbours.
  const int margin = 3 + static_cast<int>(std::ceil(3.0 * sigma_px));
  const cv::Rect outer = cv::Rect(inside.x - margin, inside.y - margin, inside.width + 2 * margin,
                                  inside.height + 2 * margin) &
                         cv::Rect(0, 0, image.cols, image.rows);
  cv::Mat src;
  image(outer).convertTo(src, CV_32F);
  if (sigma_px > 0.0) cv::GaussianBlur(src, src, cv::Size(0, 0), sigma_px, sigma_px);
  cv::Mat dx, dy;
  cv::Sobel(src, dx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  cv::Sobel(src, dy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  const float min2 = static_cast<float>(min_amplitude * min_amplitude);
  for (int y = inside.y; y < inside.y + inside.height; ++y) {
    const float* px = dx.ptr<float>(y - outer.y);
    const float* py = dy.ptr<float>(y - outer.y);
    for (int x = inside.x; x < inside.x + inside.width; ++x) {
      const float ax = px[x - outer.x], ay = py[x - outer.x];
      const float m2 = ax * ax + ay * ay;
      if (m2 < min2 || m2 <= 0.0f) continue;
      const float inv = 1.0f / std::sqrt(m2);
      const std::size_t i = g.Index(x, y);
      g.gx[i] = ax * inv;
      g.gy[i] = ay * inv;
    }
  }
  return g;
}

// A model point warped into the image at a level: position (level px) and unit normal.
struct WarpedPoint {
  float x = 0.0f, y = 0.0f, nx = 1.0f, ny = 0.0f;
  bool valid = false;
};

// Maps model points (model-camera px at a level, relative to the reference point's projection)
// into the raw image of the calibrated camera for a match of rotation R = R_p·Rz(roll).
class Warper {
 public:
  Warper(const CameraModel& model_camera, const CameraModel& camera) : camera_(camera) {
    const Intrinsics& k = model_camera.intrinsics();
    fx_ = k.fx;
    fy_ = k.fy;
    skew_ = k.skew;
  }

  // Ray (camera frame of the view, z = 1) of a model point at level-0 offset (u, v).
  Eigen::Vector3d ModelRay(double u, double v) const {
    const double y = v / fy_;
    return {(u - skew_ * y) / fx_, y, 1.0};
  }

  // Raw pixel (level 0) of a camera-frame direction; nullopt outside the valid projection.
  std::optional<Eigen::Vector2d> Pixel(const Eigen::Vector3d& ray) const {
    return camera_.Project(ray);
  }

  // `zoom` scales the view about the reference point (the object at view distance / zoom).
  void Warp(const std::vector<ModelPoint>& points, int level, const Eigen::Matrix3d& rotation,
            double zoom, std::vector<WarpedPoint>& out, std::size_t max_points = 0) const {
    const double scale = std::ldexp(1.0, level) * zoom;
    const double inv_scale = 1.0 / std::ldexp(1.0, level);
    const std::size_t n = points.size();
    const std::size_t used = (max_points == 0 || n <= max_points) ? n : max_points;
    out.resize(used);
    for (std::size_t k = 0; k < used; ++k) {
      // Evenly thinned and in an order that spreads early points over the whole contour, so
      // that the greedy termination sees a representative part of the model first.
      const std::size_t i = used == n ? k : (k * n) / used;
      const ModelPoint& m = points[i];
      const double u = m.x * scale, v = m.y * scale;
      const auto p = Pixel(rotation * ModelRay(u, v));
      // The normal is perpendicular to the warped tangent (tangent (-ny, nx)).
      const double step = std::ldexp(1.0, level);
      const auto t = Pixel(rotation * ModelRay(u - m.dy * step, v + m.dx * step));
      WarpedPoint& w = out[k];
      w.valid = false;
      if (!p || !t) continue;
      const Eigen::Vector2d tangent = *t - *p;
      const double len = tangent.norm();
      if (!(len > 0.0)) continue;
      w.x = static_cast<float>(p->x() * inv_scale);
      w.y = static_cast<float>(p->y() * inv_scale);
      w.nx = static_cast<float>(tangent.y() / len);
      w.ny = static_cast<float>(-tangent.x() / len);
      w.valid = true;
    }
  }

  // Warp (all points) plus, per point, the Jacobian of its image position (level px) with
  // respect to its model position (level-0 model px): small changes of roll and zoom then move
  // the points without projecting them again.
  void WarpWithJacobian(const std::vector<ModelPoint>& points, int level,
                        const Eigen::Matrix3d& rotation, double zoom, std::vector<WarpedPoint>& out,
                        std::vector<Eigen::Matrix2f>& jacobians) const {
    Warp(points, level, rotation, zoom, out);
    const double scale = std::ldexp(1.0, level) * zoom;
    const double inv_level = 1.0 / std::ldexp(1.0, level);
    jacobians.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!out[i].valid) continue;
      const double u = points[i].x * scale, v = points[i].y * scale;
      const auto pu = Pixel(rotation * ModelRay(u + 1.0, v));
      const auto pv = Pixel(rotation * ModelRay(u, v + 1.0));
      if (!pu || !pv) {
        out[i].valid = false;
        continue;
      }
      const Eigen::Vector2f q(out[i].x, out[i].y);
      Eigen::Matrix2f j;
      j.col(0) = (pu->cast<float>() * static_cast<float>(inv_level)) - q;
      j.col(1) = (pv->cast<float>() * static_cast<float>(inv_level)) - q;
      jacobians[i] = j;
    }
  }

 private:
  const CameraModel& camera_;
  double fx_ = 1.0, fy_ = 1.0, skew_ = 0.0;
};

// The order in which a scan visits the points: a golden-ratio stride, so any prefix is spread
// over the whole contour.
std::vector<int> SpreadOrder(int n) {
  std::vector<int> order(n);
  if (n == 0) return order;
  int stride = std::max(1, static_cast<int>(std::lround(n * 0.6180339887)));
  while (std::gcd(stride, n) != 1) ++stride;
  for (int k = 0; k < n; ++k) order[k] = static_cast<int>((static_cast<long long>(k) * stride) % n);
  return order;
}

// Steger's greedy criterion: stop at point j (1-based) when the partial sum falls below
//   n · min(s_min - 1 + f·j/n, s_min·j/n),  f = (1 - g·s_min) / (1 - g).
std::vector<float> GreedyBounds(int n, double s_min, double greediness) {
  std::vector<float> bound(n);
  const double f = greediness < 1.0 ? (1.0 - greediness * s_min) / (1.0 - greediness)
                                    : std::numeric_limits<double>::infinity();
  for (int j = 1; j <= n; ++j) {
    const double safe = n * (s_min - 1.0) + f * j;
    const double greedy = s_min * j;
    bound[j - 1] = static_cast<float>(std::min(safe, greedy)) - 1e-4f;
  }
  return bound;
}

struct Candidate {
  int view = -1;
  double roll = 0.0;  // rad
  double zoom = 1.0;  // scale of the view about the reference (distance = view's / zoom)
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // reference point, raw px at `level`
  int level = 0;
  double score = 0.0;
};

bool BetterCandidate(const Candidate& a, const Candidate& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.position.y() != b.position.y()) return a.position.y() < b.position.y();
  if (a.position.x() != b.position.x()) return a.position.x() < b.position.x();
  if (a.view != b.view) return a.view < b.view;
  if (a.zoom != b.zoom) return a.zoom < b.zoom;
  return a.roll < b.roll;
}

// Sorted best first; drops candidates near a better one in both position and roll.
// With same_view_only, only candidates of the same view suppress each other (tracking keeps
// the competing views until level 0).
std::vector<Candidate> SuppressNonMaxima(std::vector<Candidate> c, double radius_px,
                                         double roll_rad, std::size_t keep,
                                         bool same_view_only = false) {
  std::sort(c.begin(), c.end(), BetterCandidate);
  std::vector<Candidate> kept;
  for (const Candidate& x : c) {
    bool suppressed = false;
    for (const Candidate& k : kept) {
      if (same_view_only && k.view != x.view) continue;
      if ((k.position - x.position).norm() < radius_px &&
          std::abs(WrapRad(k.roll - x.roll)) < roll_rad) {
        suppressed = true;
        break;
      }
    }
    if (!suppressed) kept.push_back(x);
    if (kept.size() >= keep) break;
  }
  return kept;
}

// The views a search may use, with the roll window of each root (prior) or the model's range.
struct ViewSelection {
  std::vector<char> allowed;        // per view
  std::vector<int> roots;           // allowed roots
  std::vector<double> roll_centre;  // per root (rad)
  std::vector<double> roll_half;    // per root (rad); >= pi: full circle
};

}  // namespace

namespace {

class Search {
 public:
  Search(const ShapeModel& model, const Image8& image, const CameraModel& camera,
         const SearchOptions& options)
      : model_(model),
        image_(image),
        camera_(camera),
        options_(options),
        warper_(model.camera, camera) {}

  std::vector<Candidate> Run();
  // Bounding box (raw px, level 0) of a level-0 candidate's warped points.
  cv::Rect2d Box(const Candidate& c) const;

 private:
  void BuildPyramid(int levels);
  // The points a view is scanned with at `level` (above the model's top: halved top points).
  const std::vector<ModelPoint>& PointsAt(int view, int level) const;
  int TopLevel() const;
  double ModelRadiusAtLevel(int level) const;
  ViewSelection SelectViews() const;
  cv::Rect SearchWindow(int level) const;  // reference positions at the level
  std::vector<Candidate> ScanTopLevel(const ViewSelection& views, int level);
  std::vector<Candidate> Track(const std::vector<Candidate>& in, int level, bool same_level,
                               const ViewSelection& views) const;
  double Score(const std::vector<WarpedPoint>& w, std::size_t n, const GradientLevel& g, int dx,
               int dy) const;
  // Candidates followed from the top level (and kept per level while tracking).
  std::size_t MaxCandidates() const {
    return 10 + 5 * static_cast<std::size_t>(options_.max_matches);
  }
  Eigen::Matrix3d MatchRotation(const Eigen::Vector2d& level_position, int level,
                                double roll) const;

  // The zooms a view covers: from its distance to the midpoints to the neighbouring distance
  // samples (the model samples distance coarsely, shape_model.h).
  void ZoomRange(int view, double& lo, double& hi) const;

  const ShapeModel& model_;
  const Image8& image_;
  const CameraModel& camera_;
  const SearchOptions& options_;
  Warper warper_;
  std::vector<cv::Mat> pyramid_;
  std::vector<GradientLevel> gradients_;
  double radius0_ = 0.0;           // largest model point radius at level 0 (px)
  std::vector<double> distances_;  // distinct view distances, ascending
  int model_top_ = 0;              // the model's top level (TopLevel())
  std::vector<std::vector<ModelPoint>> coarse_points_;  // per view, at model_top_ + 1 (roots)
  int threads_ = 1;
};

void Search::ZoomRange(int view, double& lo, double& hi) const {
  const double d = model_.views[view].distance_m;
  double d_lo = model_.options.range.distance_min_m, d_hi = model_.options.range.distance_max_m;
  for (std::size_t i = 0; i < distances_.size(); ++i) {
    if (distances_[i] < d - 1e-9) d_lo = std::max(d_lo, 0.5 * (distances_[i] + d));
    if (distances_[i] > d + 1e-9) d_hi = std::min(d_hi, 0.5 * (distances_[i] + d));
  }
  d_lo = std::min(d_lo, d);
  d_hi = std::max(d_hi, d);
  lo = d / d_hi;
  hi = d / d_lo;
}

int Search::TopLevel() const {
  // The coarsest level at which every root view has points.
  int top = std::max(0, model_.options.pyramid_levels - 1);
  for (int r : model_.roots) {
    const ShapeView& v = model_.views[r];
    int highest = -1;
    for (int l = 0; l < static_cast<int>(v.levels.size()); ++l) {
      if (!v.levels[l].empty()) highest = l;
    }
    top = std::min(top, std::max(0, highest));
  }
  // The top level must still show the image at a useful size.
  while (top > 0 && (image_.width >> top) < 16) --top;
  return top;
}

double Search::ModelRadiusAtLevel(int level) const { return radius0_ / std::ldexp(1.0, level); }

const std::vector<ModelPoint>& Search::PointsAt(int view, int level) const {
  if (level > model_top_) return coarse_points_[view];
  return model_.views[view].levels[level];
}

void Search::BuildPyramid(int levels) {
  pyramid_.resize(levels);
  pyramid_[0] =
      cv::Mat(image_.height, image_.width, CV_8U, const_cast<std::uint8_t*>(image_.pixels.data()));
  for (int l = 1; l < levels; ++l) cv::pyrDown(pyramid_[l - 1], pyramid_[l]);
}

Eigen::Matrix3d Search::MatchRotation(const Eigen::Vector2d& level_position, int level,
                                      double roll) const {
  const Eigen::Vector2d raw = level_position * std::ldexp(1.0, level);
  const auto ray = camera_.Unproject(raw);
  const Eigen::Matrix3d r_p = ray ? RotationToRay(*ray) : Eigen::Matrix3d::Identity();
  return r_p * RotZ(roll);
}

cv::Rect Search::SearchWindow(int level) const {
  const int w = pyramid_[level].cols, h = pyramid_[level].rows;
  if (!options_.prior) return {0, 0, w, h};
  const Pose& prior = options_.prior->camera_from_object;
  const Eigen::Vector3d t = prior * model_.reference_object_m;
  const auto centre = camera_.Project(t);
  if (!centre) return {0, 0, 0, 0};
  const double f = camera_.intrinsics().fx;
  const double radius0 = f * options_.prior->position_range_m / std::max(1e-3, t.z());
  const double scale = std::ldexp(1.0, level);
  const double r = radius0 / scale + 2.0;
  const Eigen::Vector2d c = *centre / scale;
  const int x0 = static_cast<int>(std::floor(c.x() - r));
  const int y0 = static_cast<int>(std::floor(c.y() - r));
  const int x1 = static_cast<int>(std::ceil(c.x() + r));
  const int y1 = static_cast<int>(std::ceil(c.y() + r));
  return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1) & cv::Rect(0, 0, w, h);
}

ViewSelection Search::SelectViews() const {
  const int n = static_cast<int>(model_.views.size());
  ViewSelection s;
  s.allowed.assign(n, 0);
  const double full = std::numbers::pi;
  const PoseRange& range = model_.options.range;
  if (!options_.prior) {
    std::fill(s.allowed.begin(), s.allowed.end(), 1);
    const double span = (range.roll_max_deg - range.roll_min_deg) * std::numbers::pi / 180.0;
    for (int r : model_.roots) {
      s.roots.push_back(r);
      s.roll_centre.push_back(0.5 * (range.roll_min_deg + range.roll_max_deg) * std::numbers::pi /
                              180.0);
      s.roll_half.push_back(span >= 2.0 * std::numbers::pi - 1e-9 ? full : 0.5 * span);
    }
    return s;
  }
  const PosePrior& prior = *options_.prior;
  const Eigen::Vector3d t = prior.camera_from_object * model_.reference_object_m;
  const Eigen::Matrix3d r_p = RotationToRay(t);
  // The rotation the view and roll must make up: R_p · Rz(roll) · R_view ≈ R_prior.
  const Eigen::Matrix3d wanted = r_p.transpose() * prior.camera_from_object.rotation();
  // Slack for the view sampling: neighbouring views differ by about view_step_px at level 0.
  const double step = radius0_ > 0.0 ? model_.options.view_step_px / radius0_ : 0.01;
  const double slack = std::max(1.0 * std::numbers::pi / 180.0, 3.0 * step);
  const double max_angle = prior.angle_range_deg * std::numbers::pi / 180.0 + slack;
  const double distance = t.norm();
  std::vector<double> best_roll(n, 0.0);
  for (int v = 0; v < n; ++v) {
    const ShapeView& view = model_.views[v];
    if (!view.children.empty()) continue;  // leaves decide
    const Eigen::Matrix3d q = wanted * view.camera_from_object.rotation().transpose();
    const double roll = std::atan2(q(1, 0) - q(0, 1), q(0, 0) + q(1, 1));
    const double angle = RotationAngle(RotZ(roll).transpose() * q);
    if (angle > max_angle) continue;
    // The distances the view covers (its zoom range about the view's distance, ZoomRange): the
    // prior's distance window must overlap them. (Comparing with the view's own distance lost
    // every view of a coarsely sampled model, e.g. one distance sample at 640 x 512.)
    double zoom_lo = 1.0, zoom_hi = 1.0;
    ZoomRange(v, zoom_lo, zoom_hi);
    const double covered_near = view.distance_m / zoom_hi, covered_far = view.distance_m / zoom_lo;
    const double slack_m = 1e-4 + 0.02 * view.distance_m;  // the zoom scan's step
    if (distance + prior.position_range_m < covered_near - slack_m ||
        distance - prior.position_range_m > covered_far + slack_m) {
      continue;
    }
    best_roll[v] = roll;
    for (int a = v; a >= 0; a = model_.views[a].parent) s.allowed[a] = 1;
  }
  for (int r : model_.roots) {
    if (!s.allowed[r]) continue;
    const Eigen::Matrix3d q = wanted * model_.views[r].camera_from_object.rotation().transpose();
    const double centre = std::atan2(q(1, 0) - q(0, 1), q(0, 0) + q(1, 1));
    // The window covers the best rolls of every allowed leaf below this root.
    double lo = 0.0, hi = 0.0;
    std::vector<int> stack{r};
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      const ShapeView& view = model_.views[v];
      if (view.children.empty() && s.allowed[v]) {
        const double d = WrapRad(best_roll[v] - centre);
        lo = std::min(lo, d);
        hi = std::max(hi, d);
      }
      for (int c : view.children) {
        if (s.allowed[c]) stack.push_back(c);
      }
    }
    s.roots.push_back(r);
    s.roll_centre.push_back(centre + 0.5 * (lo + hi));
    s.roll_half.push_back(std::min(full, 0.5 * (hi - lo) + max_angle));
  }
  return s;
}

double Search::Score(const std::vector<WarpedPoint>& w, std::size_t n, const GradientLevel& g,
                     int dx, int dy) const {
  if (n == 0) return 0.0;
  double sum = 0.0;
  for (const WarpedPoint& p : w) {
    if (!p.valid) continue;
    const int x = static_cast<int>(std::lround(p.x)) + dx;
    const int y = static_cast<int>(std::lround(p.y)) + dy;
    if (!g.Inside(x, y)) continue;
    const std::size_t i = g.Index(x, y);
    sum += std::abs(g.gx[i] * p.nx + g.gy[i] * p.ny);
  }
  return sum / static_cast<double>(n);
}

std::vector<Candidate> Search::ScanTopLevel(const ViewSelection& views, int level) {
  const cv::Rect window = SearchWindow(level);
  if (window.area() == 0 || views.roots.empty()) return {};
  const double radius = ModelRadiusAtLevel(level);
  const int pad = static_cast<int>(std::ceil(radius * 1.5)) + 3;
  const cv::Rect padded(window.x - pad, window.y - pad, window.width + 2 * pad,
                        window.height + 2 * pad);
  const GradientLevel& g = gradients_[level] =
      ComputeGradients(pyramid_[level], padded, 0.0, options_.refinement.edges.min_amplitude);
  const double roll_step = kRollStepPx / std::max(1.0, radius);
  const double threshold = ThresholdAtLevel(options_.min_score, level);

  // The rolls to scan per root.
  std::vector<std::vector<double>> rolls(views.roots.size());
  for (std::size_t r = 0; r < views.roots.size(); ++r) {
    if (views.roll_half[r] >= std::numbers::pi) {
      const int count = static_cast<int>(std::ceil(2.0 * std::numbers::pi / roll_step));
      for (int k = 0; k < count; ++k) rolls[r].push_back(k * 2.0 * std::numbers::pi / count);
    } else {
      // On the whole circle's grid (a prior scans a subset of the whole-image rolls).
      const int count = static_cast<int>(std::ceil(2.0 * std::numbers::pi / roll_step));
      const double step = 2.0 * std::numbers::pi / count;
      const int k0 =
          static_cast<int>(std::floor((views.roll_centre[r] - views.roll_half[r]) / step));
      const int k1 =
          static_cast<int>(std::ceil((views.roll_centre[r] + views.roll_half[r]) / step));
      for (int k = k0; k <= std::min(k1, k0 + count - 1); ++k) {
        const int wrapped = ((k % count) + count) % count;
        rolls[r].push_back(wrapped * step);
      }
    }
  }

  const int tile = std::max(
      8, static_cast<int>(kTileAngleRad * camera_.intrinsics().fx / std::ldexp(1.0, level)));
  // Tiles on one grid for the whole image, so that a window (prior) scores its positions exactly
  // as the whole-image search does.
  const int tx0 = window.x / tile, ty0 = window.y / tile;
  const int tiles_x = (window.x + window.width + tile - 1) / tile - tx0;
  const int tiles_y = (window.y + window.height + tile - 1) / tile - ty0;
  const int tile_count = tiles_x * tiles_y;
  std::vector<std::vector<Candidate>> found(tile_count);
  std::atomic<int> next{0};

  auto work = [&]() {
    std::vector<WarpedPoint> warped;
    std::vector<int> offsets;
    std::vector<float> nx, ny;
    for (int t = next++; t < tile_count; t = next++) {
      const cv::Rect full_cell((tx0 + t % tiles_x) * tile, (ty0 + t / tiles_x) * tile, tile, tile);
      const cv::Rect cell = full_cell & window;
      if (cell.area() == 0) continue;
      const Eigen::Vector2d centre(full_cell.x + 0.5 * (tile - 1), full_cell.y + 0.5 * (tile - 1));
      const Eigen::Vector2d raw_centre = centre * std::ldexp(1.0, level);
      const auto ray = camera_.Unproject(raw_centre);
      if (!ray) continue;
      const Eigen::Matrix3d r_p = RotationToRay(*ray);
      const auto ref = camera_.Project(*ray);
      if (!ref) continue;
      const Eigen::Vector2d ref_level = *ref / std::ldexp(1.0, level);
      for (std::size_t r = 0; r < views.roots.size(); ++r) {
        const int view = views.roots[r];
        const std::vector<ModelPoint>& points = PointsAt(view, level);
        const int n = static_cast<int>(std::min<std::size_t>(points.size(), kMaxScanPoints));
        if (n == 0) continue;
        const std::vector<float> bounds = GreedyBounds(n, threshold, options_.greediness);
        const std::vector<int> order = SpreadOrder(n);
        double zoom_lo = 1.0, zoom_hi = 1.0;
        ZoomRange(view, zoom_lo, zoom_hi);
        const int zooms = 1 + static_cast<int>(std::floor((zoom_hi - zoom_lo) / roll_step));
        for (int zi = 0; zi < zooms; ++zi) {
          const double zoom = zooms == 1 ? 0.5 * (zoom_lo + zoom_hi)
                                         : zoom_lo + (zoom_hi - zoom_lo) * (zi + 0.5) / zooms;
          for (double roll : rolls[r]) {
            warper_.Warp(points, level, r_p * RotZ(roll), zoom, warped, kMaxScanPoints);
            offsets.clear();
            nx.clear();
            ny.clear();
            for (int k : order) {
              const WarpedPoint& p = warped[k];
              if (!p.valid) {
                offsets.push_back(std::numeric_limits<int>::min());
                nx.push_back(0.0f);
                ny.push_back(0.0f);
                continue;
              }
              const int ox = static_cast<int>(std::lround(p.x - ref_level.x()));
              const int oy = static_cast<int>(std::lround(p.y - ref_level.y()));
              if (std::abs(ox) > pad || std::abs(oy) > pad) {
                offsets.push_back(std::numeric_limits<int>::min());
              } else {
                offsets.push_back(oy * g.width + ox);
              }
              nx.push_back(p.nx);
              ny.push_back(p.ny);
            }
            // Points whose offset left the padded area count as zero (a sentinel offset).
            for (int y = cell.y; y < cell.y + cell.height; ++y) {
              for (int x = cell.x; x < cell.x + cell.width; ++x) {
                const long long base = static_cast<long long>(g.Index(x, y));
                float sum = 0.0f;
                int j = 0;
                for (; j < n; ++j) {
                  const int o = offsets[j];
                  if (o != std::numeric_limits<int>::min()) {
                    const std::size_t i = static_cast<std::size_t>(base + o);
                    sum += std::abs(g.gx[i] * nx[j] + g.gy[i] * ny[j]);
                  }
                  if (sum < bounds[j]) break;
                }
                if (j < n) continue;
                const double score = sum / n;
                if (score < threshold) continue;
                Candidate c;
                c.view = view;
                c.roll = roll;
                c.zoom = zoom;
                c.position = Eigen::Vector2d(x, y);
                c.level = level;
                c.score = score;
                found[t].push_back(c);
              }
            }
          }
        }
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < threads_; ++i) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();

  std::vector<Candidate> all;
  for (const auto& f : found) all.insert(all.end(), f.begin(), f.end());
  return SuppressNonMaxima(std::move(all), std::max(2.0, 0.3 * radius),
                           20.0 * std::numbers::pi / 180.0, MaxCandidates());
}

std::vector<Candidate> Search::Track(const std::vector<Candidate>& in, int level, bool same_level,
                                     const ViewSelection& views) const {
  const GradientLevel& g = gradients_[level];
  const double radius = ModelRadiusAtLevel(level);
  const double roll_step = kRollStepPx / std::max(1.0, radius);
  const double threshold = ThresholdAtLevel(options_.min_score, level);
  // Per input candidate, the best pose of each view tested (several children may continue: the
  // best child at a coarse level is not always on the path to the best leaf).
  std::vector<std::vector<Candidate>> out(in.size());
  std::atomic<int> next{0};
  auto work = [&]() {
    std::vector<WarpedPoint> warped, moved;
    std::vector<Eigen::Matrix2f> jacobians;
    for (int ci = next++; ci < static_cast<int>(in.size()); ci = next++) {
      const Candidate& c = in[ci];
      const Eigen::Vector2d position = same_level ? c.position : 2.0 * c.position;
      std::vector<int> test;
      const ShapeView& v = model_.views[c.view];
      if (v.hierarchy_level > level && !v.children.empty()) {
        for (int child : v.children) {
          if (views.allowed[child]) test.push_back(child);
        }
      }
      if (test.empty()) test.push_back(c.view);
      for (int view : test) {
        const std::vector<ModelPoint>& points = model_.views[view].levels[level];
        if (points.empty()) continue;
        // A child may have its own in-plane convention: continue with the roll that aligns it
        // with the parent's pose.
        const double aligned = c.roll + RollBetween(v, model_.views[view]);
        // The child continues at the same distance.
        const double zoom0 = c.zoom * model_.views[view].distance_m / v.distance_m;
        const double model_scale =
            std::ldexp(1.0, level) * zoom0;  // level-0 model px per point unit
        // Warped once for the ray through `position`; neighbouring rolls and zooms move the points
        // through their Jacobians, neighbouring positions are shifts.
        warper_.WarpWithJacobian(points, level, MatchRotation(position, level, aligned), zoom0,
                                 warped, jacobians);
        Candidate best;
        best.score = -1.0;
        for (int kz = -1; kz <= 1; ++kz) {
          for (int k = -1; k <= 1; ++k) {
            const double ds = kz * roll_step, dr = k * roll_step;
            // (1 + ds) Rot(dr) - I, to first order.
            const float a = static_cast<float>(ds), b = static_cast<float>(dr);
            moved.resize(warped.size());
            for (std::size_t i = 0; i < warped.size(); ++i) {
              moved[i] = warped[i];
              if (!warped[i].valid || (kz == 0 && k == 0)) continue;
              const float mx = static_cast<float>(points[i].x * model_scale);
              const float my = static_cast<float>(points[i].y * model_scale);
              const Eigen::Vector2f dm(a * mx - b * my, b * mx + a * my);
              const Eigen::Vector2f dq = jacobians[i] * dm;
              moved[i].x += dq.x();
              moved[i].y += dq.y();
            }
            for (int dy = -1; dy <= 1; ++dy) {
              for (int dx = -1; dx <= 1; ++dx) {
                const double sc = Score(moved, points.size(), g, dx, dy);
                if (sc > best.score) {
                  best.score = sc;
                  best.view = view;
                  best.roll = aligned + dr;
                  best.zoom = zoom0 * (1.0 + ds);
                  best.position = position + Eigen::Vector2d(dx, dy);
                  best.level = level;
                }
              }
            }
          }
        }
        if (best.score >= threshold) out[ci].push_back(best);
      }
      std::sort(out[ci].begin(), out[ci].end(), BetterCandidate);
      if (out[ci].size() > kBranches) out[ci].resize(kBranches);
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < threads_; ++i) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
  std::vector<Candidate> kept;
  for (const auto& o : out) kept.insert(kept.end(), o.begin(), o.end());
  return SuppressNonMaxima(std::move(kept), std::max(2.0, 0.1 * radius), 3.0 * roll_step,
                           MaxCandidates(), true);
}

cv::Rect2d Search::Box(const Candidate& c) const {
  std::vector<WarpedPoint> warped;
  warper_.Warp(model_.views[c.view].levels[0], 0, MatchRotation(c.position, 0, c.roll), c.zoom,
               warped);
  double x0 = c.position.x(), y0 = c.position.y(), x1 = x0, y1 = y0;
  for (const WarpedPoint& p : warped) {
    if (!p.valid) continue;
    x0 = std::min<double>(x0, p.x);
    y0 = std::min<double>(y0, p.y);
    x1 = std::max<double>(x1, p.x);
    y1 = std::max<double>(y1, p.y);
  }
  return {x0, y0, x1 - x0, y1 - y0};
}

std::vector<Candidate> Search::Run() {
  threads_ = static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1U, 8U));
  for (const ShapeView& v : model_.views) {
    if (v.levels.empty()) continue;
    for (const ModelPoint& p : v.levels[0]) {
      radius0_ = std::max(radius0_, std::hypot(static_cast<double>(p.x), p.y));
    }
  }
  if (model_.roots.empty() || radius0_ <= 0.0) return {};
  for (const ShapeView& v : model_.views) distances_.push_back(v.distance_m);
  std::sort(distances_.begin(), distances_.end());
  distances_.erase(std::unique(distances_.begin(), distances_.end(),
                               [](double a, double b) { return std::abs(a - b) < 1e-9; }),
                   distances_.end());
  model_top_ = TopLevel();
  int top = model_top_;
  if (ModelRadiusAtLevel(top + 1) >= kMinScanRadiusPx && (image_.width >> (top + 1)) >= 16 &&
      (image_.height >> (top + 1)) >= 16) {
    top = model_top_ + 1;
    coarse_points_.assign(model_.views.size(), {});
    for (int r : model_.roots) {
      std::vector<std::pair<long, long>> taken;
      for (const ModelPoint& p : model_.views[r].levels[model_top_]) {
        ModelPoint q = p;
        q.x *= 0.5f;
        q.y *= 0.5f;
        const std::pair<long, long> cell{std::lround(q.x), std::lround(q.y)};
        if (std::find(taken.begin(), taken.end(), cell) != taken.end()) continue;
        taken.push_back(cell);
        coarse_points_[r].push_back(q);
      }
    }
  }
  BuildPyramid(top + 1);
  gradients_.resize(top + 1);
  const ViewSelection views = SelectViews();
  std::vector<Candidate> candidates = ScanTopLevel(views, top);
  for (int level = top; level >= 0 && !candidates.empty(); --level) {
    if (level < top) {
      // Gradients over the region the candidates can reach at this level.
      const double radius = ModelRadiusAtLevel(level);
      cv::Rect region;
      for (const Candidate& c : candidates) {
        const Eigen::Vector2d p = 2.0 * c.position;
        const int r = static_cast<int>(std::ceil(radius * 1.5)) + 4;
        const cv::Rect box(static_cast<int>(p.x()) - r, static_cast<int>(p.y()) - r, 2 * r + 1,
                           2 * r + 1);
        region = region.area() == 0 ? box : (region | box);
      }
      region &= cv::Rect(0, 0, pyramid_[level].cols, pyramid_[level].rows);
      gradients_[level] = ComputeGradients(
          pyramid_[level], region, level == 0 ? options_.refinement.edges.smoothing_sigma_px : 0.0,
          options_.refinement.edges.min_amplitude);
      candidates = Track(candidates, level, false, views);
    }
    // Descend the view tree at this level where it is deeper than the pyramid.
    for (int guard = 0; guard < 32 && !candidates.empty(); ++guard) {
      const bool deeper =
          std::any_of(candidates.begin(), candidates.end(), [&](const Candidate& c) {
            const ShapeView& v = model_.views[c.view];
            return v.hierarchy_level > level && !v.children.empty();
          });
      if (!deeper) break;
      candidates = Track(candidates, level, true, views);
    }
  }
  std::vector<Candidate> final;
  for (const Candidate& c : candidates) {
    if (c.level == 0 && c.score >= options_.min_score) final.push_back(c);
  }
  std::sort(final.begin(), final.end(), BetterCandidate);
  return final;
}

double Overlap(const cv::Rect2d& a, const cv::Rect2d& b) {
  const double inter = (a & b).area();
  const double smaller = std::min(a.area(), b.area());
  return smaller > 0.0 ? inter / smaller : 0.0;
}

}  // namespace

std::vector<ObjectMatch> FindShapeModel(const ShapeModel& model, const ContourProjector& projector,
                                        const Image8& image, const CameraModel& camera,
                                        const SearchOptions& options) {
  const auto start = Clock::now();
  ThrowIfProblems("search options", options.Validate());
  if (image.empty() || image.width != camera.width() || image.height != camera.height()) {
    ThrowBadInput("The image is " + std::to_string(image.width) + " x " +
                  std::to_string(image.height) + " px but the camera is calibrated for " +
                  std::to_string(camera.width()) + " x " + std::to_string(camera.height()) +
                  " px. Use the calibration of the camera that took the image.");
  }
  if (model.camera.width() != camera.width() || model.camera.height() != camera.height()) {
    ThrowBadInput("The shape model was built for a " + std::to_string(model.camera.width()) +
                  " x " + std::to_string(model.camera.height()) + " px camera, the image is " +
                  std::to_string(camera.width()) + " x " + std::to_string(camera.height()) +
                  " px. Build the model for this camera.");
  }
  Search search(model, image, camera, options);
  std::vector<Candidate> candidates = search.Run();

  // Non-overlapping best matches.
  std::vector<Candidate> chosen;
  std::vector<cv::Rect2d> boxes;
  for (const Candidate& c : candidates) {
    const cv::Rect2d box = search.Box(c);
    bool overlaps = false;
    for (const cv::Rect2d& b : boxes) {
      if (Overlap(box, b) > options.max_overlap) overlaps = true;
    }
    if (overlaps) continue;
    chosen.push_back(c);
    boxes.push_back(box);
    if (static_cast<int>(chosen.size()) >= options.max_matches) break;
  }

  std::vector<ObjectMatch> matches;
  std::optional<EdgeImage> edges;
  for (const Candidate& c : chosen) {
    ObjectMatch m;
    const ShapeView& view = model.views[c.view];
    const auto ray = camera.Unproject(c.position);
    const Eigen::Matrix3d r_p = ray ? RotationToRay(*ray) : Eigen::Matrix3d::Identity();
    const Pose turn(r_p * RotZ(c.roll), Eigen::Vector3d::Zero());
    // The view moved along its axis to the matched distance (view distance / zoom).
    const Pose shift(Eigen::Matrix3d::Identity(),
                     Eigen::Vector3d(0.0, 0.0, view.distance_m / c.zoom - view.distance_m));
    m.camera_from_object = turn * shift * view.camera_from_object;
    m.score = c.score;
    m.view = c.view;
    m.position_px = c.position;
    m.roll_deg = c.roll * 180.0 / std::numbers::pi;
    m.refined.camera_from_object = m.camera_from_object;
    if (options.refine) {
      if (!edges) edges.emplace(image, options.refinement.edges);
      m.refined = RefinePose(projector, camera, *edges, m.camera_from_object, options.refinement);
      m.camera_from_object = m.refined.camera_from_object;
    }
    matches.push_back(m);
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  for (ObjectMatch& m : matches) m.search_seconds = seconds;
  return matches;
}

}  // namespace waymark::detection
