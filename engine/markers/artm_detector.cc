// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/artm_detector.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/markers/dark_regions.h"
#include "engine/pattern/artm_marker.h"

namespace waymark::markers {
namespace {

using pattern::kArtmBorderFraction;
using pattern::kArtmCodeCells;

double Bilinear(const Image8& image, const Eigen::Vector2d& p) {
  const double x = std::clamp(p.x(), 0.0, image.width - 1.001);
  const double y = std::clamp(p.y(), 0.0, image.height - 1.001);
  const int x0 = static_cast<int>(x);
  const int y0 = static_cast<int>(y);
  const double fx = x - x0;
  const double fy = y - y0;
  return (1 - fy) * ((1 - fx) * image.at(x0, y0) + fx * image.at(x0 + 1, y0)) +
         fy * ((1 - fx) * image.at(x0, y0 + 1) + fx * image.at(x0 + 1, y0 + 1));
}

double PolygonArea(const std::vector<Eigen::Vector2d>& v) {  // signed, image (u, v) axes
  double a = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Eigen::Vector2d& p = v[i];
    const Eigen::Vector2d& q = v[(i + 1) % v.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

bool InsideConvex(const std::vector<Eigen::Vector2d>& quad, const Eigen::Vector2d& p) {
  int sign = 0;
  for (std::size_t i = 0; i < quad.size(); ++i) {
    const Eigen::Vector2d e = quad[(i + 1) % quad.size()] - quad[i];
    const Eigen::Vector2d d = p - quad[i];
    const double c = e.x() * d.y() - e.y() * d.x();
    const int s = c > 0 ? 1 : (c < 0 ? -1 : 0);
    if (s == 0) continue;
    if (sign == 0) sign = s;
    if (s != sign) return false;
  }
  return true;
}

double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  if (saa <= 0.0 || sbb <= 0.0) return 0.0;
  return sab / std::sqrt(saa * sbb);
}

// Line a·x = c with unit normal a, fitted by total least squares; RMS distance of the points.
struct Line {
  Eigen::Vector2d normal = Eigen::Vector2d::UnitX();
  double offset = 0.0;
  double rms = 0.0;
};

Line FitLine(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  Line line;
  line.normal = eig.eigenvectors().col(0);
  line.offset = line.normal.dot(mean);
  line.rms = std::sqrt(std::max(0.0, eig.eigenvalues()(0)) / static_cast<double>(pts.size()));
  return line;
}

std::optional<Eigen::Vector2d> Intersect(const Line& a, const Line& b) {
  Eigen::Matrix2d m;
  m.row(0) = a.normal.transpose();
  m.row(1) = b.normal.transpose();
  if (std::abs(m.determinant()) < 1e-6) return std::nullopt;
  return Eigen::Vector2d(m.inverse() * Eigen::Vector2d(a.offset, b.offset));
}

}  // namespace

ArtmDetectorOptions ArtmDetectorOptions::ForType(MarkerType type) {
  ArtmDetectorOptions o;
  o.type = type;
  // ARTM-M is ARToolKit's own pose from its line-fit corners; ARTM-B refines them (4.4.2).
  o.refine_corners = type == MarkerType::kArtmBinocular;
  return o;
}

std::vector<std::string> ArtmDetectorOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(type == MarkerType::kArtmMono || type == MarkerType::kArtmBinocular, "type",
        static_cast<int>(type), "must be kArtmMono or kArtmBinocular");
  check(marker_size_mm > 0.0, "marker_size_mm", marker_size_mm, "must be > 0");
  for (const int id : ids)
    check(id >= 0 && id <= pattern::kArtmMaxId, "ids", id, "must be in [0, 999]");
  check(min_side_px >= 8.0, "min_side_px", min_side_px, "must be >= 8");
  check(threshold_window_px == 0 || (threshold_window_px >= 3 && threshold_window_px % 2 == 1),
        "threshold_window_px", threshold_window_px, "must be 0 or odd and >= 3");
  check(threshold_offset_dn >= 0.0, "threshold_offset_dn", threshold_offset_dn, "must be >= 0");
  check(max_line_fit_rms_px > 0.0, "max_line_fit_rms_px", max_line_fit_rms_px, "must be > 0");
  check(min_fill_ratio > 0.0 && min_fill_ratio <= 1.0, "min_fill_ratio", min_fill_ratio,
        "must be in (0, 1]");
  check(min_rect_ratio > 0.0 && min_rect_ratio <= 1.0, "min_rect_ratio", min_rect_ratio,
        "must be in (0, 1]");
  check(refine_half_window_px >= 2, "refine_half_window_px", refine_half_window_px, "must be >= 2");
  check(max_refine_shift_px > 0.0, "max_refine_shift_px", max_refine_shift_px, "must be > 0");
  check(min_template_score > 0.0 && min_template_score <= 1.0, "min_template_score",
        min_template_score, "must be in (0, 1]");
  check(min_score_margin >= 0.0, "min_score_margin", min_score_margin, "must be >= 0");
  check(min_contrast_dn > 0.0, "min_contrast_dn", min_contrast_dn, "must be > 0");
  return problems;
}

ArtmDetector::ArtmDetector(ArtmDetectorOptions options) : options_(std::move(options)) {
  ThrowIfProblems("ArtmDetectorOptions", options_.Validate());
  ids_ = options_.ids;
  if (ids_.empty()) {
    for (int id = 0; id <= pattern::kArtmMaxId; ++id) ids_.push_back(id);
  }
  std::sort(ids_.begin(), ids_.end());
  ids_.erase(std::unique(ids_.begin(), ids_.end()), ids_.end());
  for (const int id : ids_) {
    const std::uint32_t code = pattern::ArtmCode(id);
    std::vector<double> t(kArtmCodeCells * kArtmCodeCells);
    for (int k = 0; k < kArtmCodeCells * kArtmCodeCells; ++k)
      t[static_cast<std::size_t>(k)] = ((code >> k) & 1u) ? 0.0 : 1.0;
    templates_.push_back(std::move(t));
  }
}

MarkerLayout ArtmDetector::Layout(int id) const {
  return SquareCornerLayout(options_.type, id, MFromMm(options_.marker_size_mm));
}

std::optional<Eigen::Vector2d> RefineCornerSubpixel(const Image8& image,
                                                    const Eigen::Vector2d& start_px,
                                                    int half_window_px) {
  Eigen::Vector2d q = start_px;
  const double sigma = 1.0 * half_window_px;
  for (int iteration = 0; iteration < 20; ++iteration) {
    const int cx = static_cast<int>(std::lround(q.x()));
    const int cy = static_cast<int>(std::lround(q.y()));
    if (cx - half_window_px - 1 < 0 || cy - half_window_px - 1 < 0 ||
        cx + half_window_px + 1 >= image.width || cy + half_window_px + 1 >= image.height) {
      return std::nullopt;
    }
    // Sum over p of g gᵀ (q - p) = 0  =>  (Σ g gᵀ) q = Σ g gᵀ p   (Eq. 65 for every p).
    Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    for (int y = cy - half_window_px; y <= cy + half_window_px; ++y) {
      for (int x = cx - half_window_px; x <= cx + half_window_px; ++x) {
        const Eigen::Vector2d g(0.5 * (image.at(x + 1, y) - image.at(x - 1, y)),
                                0.5 * (image.at(x, y + 1) - image.at(x, y - 1)));
        const Eigen::Vector2d p(x, y);
        const double magnitude = g.norm();
        if (magnitude <= 0.0) continue;
        // Each equation is divided by |∇I|: pixels then weigh by their edge strength, not its
        // square, and the solution along an edge's normal is the gradient-magnitude centroid,
        // which is the edge itself for a pixel-integrated (or symmetrically blurred) edge.
        const double w = std::exp(-(p - q).squaredNorm() / (2.0 * sigma * sigma)) / magnitude;
        const Eigen::Matrix2d ggt = w * g * g.transpose();
        a += ggt;
        b += ggt * p;
      }
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(a);
    // Both edge directions must be present: the smaller eigenvalue of Σ g gᵀ must not vanish.
    if (!(eig.eigenvalues()(0) > 1e-3 * eig.eigenvalues()(1)) || !(eig.eigenvalues()(1) > 0.0)) {
      return std::nullopt;
    }
    const Eigen::Vector2d next = a.ldlt().solve(b);
    const double moved = (next - q).norm();
    q = next;
    if (moved < 1e-3) break;
  }
  return q;
}

namespace {

// What the per-candidate steps read: the image, its lens, the options and the trained codes.
struct ArtmContext {
  const Image8& image;
  const CameraModel& camera;
  const ArtmDetectorOptions& options;
  const std::vector<int>& ids;                        // trained ids
  const std::vector<std::vector<double>>& templates;  // per id: cell values, light 1, dark 0

  // Undistorted "ideal" pixels: undistorted normalized coordinates scaled by fx, where the
  // sides of a marker are straight lines.
  std::optional<Eigen::Vector2d> Ideal(const Eigen::Vector2d& raw) const {
    const auto n = camera.UndistortPixel(raw);
    if (!n) return std::nullopt;
    return Eigen::Vector2d(*n * camera.intrinsics().fx);
  }
  Eigen::Vector2d RawFromIdeal(const Eigen::Vector2d& i) const {
    return camera.PixelFromNormalized(camera.Distort(i / camera.intrinsics().fx));
  }
};

// A rejected candidate, placed at the mean of its outline.
void Reject(ImageDetections& out, const std::vector<Eigen::Vector2d>& outline, std::string reason) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : outline) c += p;
  if (!outline.empty()) c /= static_cast<double>(outline.size());
  out.rejected.push_back({c, outline, std::move(reason)});
}

// Candidates: the outer boundaries of dark regions long enough for four sides, largest first,
// so that the code cells inside an accepted marker are skipped.
std::vector<std::size_t> CandidatesLargestFirst(const detail::DarkRegions& regions,
                                                double min_side_px) {
  const auto& contours = regions.contours;
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    if (regions.hierarchy[i][3] != -1) continue;  // a hole, not a dark region's outer boundary
    if (cv::arcLength(contours[i], true) < 4.0 * min_side_px) continue;
    order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return cv::contourArea(contours[a]) > cv::contourArea(contours[b]);
  });
  return order;
}

// About 64 points of the contour: enough to show a rejected candidate's shape.
std::vector<Eigen::Vector2d> Outline(const std::vector<cv::Point>& contour) {
  std::vector<Eigen::Vector2d> outline;
  const std::size_t stride = std::max<std::size_t>(1, contour.size() / 64);
  for (std::size_t k = 0; k < contour.size(); k += stride) {
    outline.emplace_back(contour[k].x, contour[k].y);
  }
  return outline;
}

// Contour indices of the four vertices of the contour's polygon approximation; the reason when
// it is not a convex quadrilateral.
std::string QuadVertices(const std::vector<cv::Point>& contour,
                         std::vector<std::size_t>& vertex_index) {
  std::vector<cv::Point> approx;
  cv::approxPolyDP(contour, approx, 0.04 * cv::arcLength(contour, true), true);
  if (approx.size() != 4) return std::to_string(approx.size()) + " vertices, not a quadrilateral";
  if (!cv::isContourConvex(approx)) return "quadrilateral not convex";
  for (const cv::Point& v : approx) {
    const auto it = std::find(contour.begin(), contour.end(), v);
    vertex_index.push_back(static_cast<std::size_t>(it - contour.begin()));
  }
  return {};
}

// Four lines fitted to the undistorted contour points of each side (corners excluded, they are
// rounded); the reason when a side is too short or not straight.
std::string FitSides(const ArtmContext& ctx, const std::vector<cv::Point>& contour,
                     const std::vector<std::size_t>& vertex_index, std::vector<Line>& lines) {
  const std::size_t n = contour.size();
  for (int s = 0; s < 4; ++s) {
    const std::size_t a = vertex_index[static_cast<std::size_t>(s)];
    const std::size_t b = vertex_index[static_cast<std::size_t>((s + 1) % 4)];
    const std::size_t length = (b + n - a) % n;
    const std::size_t skip = std::max<std::size_t>(2, length / 10);
    std::vector<Eigen::Vector2d> pts;
    for (std::size_t k = skip; k + skip < length; ++k) {
      const cv::Point& c = contour[(a + k) % n];
      const auto i = ctx.Ideal(Eigen::Vector2d(c.x, c.y));
      if (i) pts.push_back(*i);
    }
    if (pts.size() < 4) return "side " + std::to_string(s) + " too short for a line fit";
    Line line = FitLine(pts);
    if (line.rms > ctx.options.max_line_fit_rms_px) {
      return "side " + std::to_string(s) + " line fit RMS " + Fixed(line.rms, 2) + " px above " +
             Fixed(ctx.options.max_line_fit_rms_px, 2);
    }
    lines.push_back(line);
  }
  return {};
}

// The corners (raw pixels) of a dark region's contour: vertices, one line per side, the lines
// moved to the region's edge, intersected. The reason when the region is no quadrilateral.
std::string QuadCorners(const ArtmContext& ctx, const std::vector<cv::Point>& contour,
                        const Eigen::Vector2d& centre, std::vector<Eigen::Vector2d>& corners) {
  std::vector<std::size_t> vertex_index;
  if (std::string problem = QuadVertices(contour, vertex_index); !problem.empty()) return problem;
  std::vector<Line> lines;
  if (std::string problem = FitSides(ctx, contour, vertex_index, lines); !problem.empty()) {
    return problem;
  }
  // Contour points are the centres of the boundary's dark pixels, half a pixel inside the
  // edge: move every line half a pixel outwards (away from the region's centre).
  Eigen::Vector2d centre_ideal = Eigen::Vector2d::Zero();
  if (const auto c = ctx.Ideal(centre)) centre_ideal = *c;
  for (Line& line : lines) {
    const double side = line.normal.dot(centre_ideal) - line.offset;
    line.offset += side > 0 ? -0.5 : 0.5;
  }
  for (int s = 0; s < 4; ++s) {
    // Corner s lies between side s-1 and side s.
    const auto c =
        Intersect(lines[static_cast<std::size_t>((s + 3) % 4)], lines[static_cast<std::size_t>(s)]);
    if (!c) return "adjacent sides parallel";
    corners.push_back(ctx.RawFromIdeal(*c));
  }
  return {};
}

// The quadrilateral against the region it came from and the smallest marker: it must fill the
// region, be nearly rectangular and have long enough sides. Orders the corners counter-clockwise
// (negative signed area) and returns the shortest side (px), or the reason it fails.
std::string CheckShape(const ArtmDetectorOptions& options, const std::vector<cv::Point>& contour,
                       double region_area, std::vector<Eigen::Vector2d>& corners,
                       double& shortest) {
  const double quad_area = std::abs(PolygonArea(corners));
  const double fill = region_area / std::max(quad_area, 1e-9);
  if (fill < options.min_fill_ratio || fill > 1.0 / options.min_fill_ratio) {
    return "region fills " + Fixed(fill, 2) + " of its quadrilateral (limit " +
           Fixed(options.min_fill_ratio, 2) + ")";
  }
  const cv::RotatedRect box = cv::minAreaRect(contour);
  const double rect_ratio = quad_area / std::max(1e-9, static_cast<double>(box.size.area()));
  if (rect_ratio < options.min_rect_ratio) {
    return "quadrilateral covers " + Fixed(rect_ratio, 2) + " of its bounding rectangle, below " +
           Fixed(options.min_rect_ratio, 2);
  }
  if (PolygonArea(corners) > 0) std::reverse(corners.begin(), corners.end());
  shortest = 1e300;
  for (int s = 0; s < 4; ++s) {
    shortest = std::min(shortest, (corners[static_cast<std::size_t>((s + 1) % 4)] -
                                   corners[static_cast<std::size_t>(s)])
                                      .norm());
  }
  if (shortest < options.min_side_px) {
    return "side " + Fixed(shortest, 1) + " px below " + Fixed(options.min_side_px, 1);
  }
  return {};
}

// ARTM-B: every corner refined to subpixel (Eq. 65) in a window that fits the marker; the
// reason when a refinement fails or moves a corner too far.
std::string RefineCorners(const Image8& image, const ArtmDetectorOptions& options, double shortest,
                          std::vector<Eigen::Vector2d>& corners) {
  const int half =
      std::max(2, std::min(options.refine_half_window_px, static_cast<int>(0.12 * shortest)));
  for (std::size_t k = 0; k < 4; ++k) {
    const auto refined = RefineCornerSubpixel(image, corners[k], half);
    if (!refined) {
      return "corner " + std::to_string(k) +
             " refinement failed (window off the image or one edge only)";
    }
    if ((*refined - corners[k]).norm() > options.max_refine_shift_px) {
      return "corner " + std::to_string(k) + " refinement moved it " +
             Fixed((*refined - corners[k]).norm(), 2) + " px";
    }
    corners[k] = *refined;
  }
  return {};
}

// Corners at least one pixel inside the image (the code sampling needs the pixels around them).
bool InsideImage(const std::vector<Eigen::Vector2d>& corners, const Image8& image) {
  bool in_image = true;
  for (const auto& c : corners) {
    in_image = in_image && c.x() >= 1 && c.y() >= 1 && c.x() <= image.width - 2 &&
               c.y() <= image.height - 2;
  }
  return in_image;
}

// The best and the runner-up trained code for the inner pattern, over the four corner
// assignments, with the border's grey level.
struct CodeReading {
  double best_score = -2.0;
  double second_score = -2.0;
  int best_rotation = 0;
  std::size_t best_id = 0;          // index into ids / templates
  int second_id = -1;               // the runner-up's id
  std::vector<double> best_values;  // cell grey levels for the best assignment
  double border_mean = 0.0;         // DN
};

// Grey values on the marker plane (units of the side, corners at ±0.5) through the homography
// (Eq. 60) to undistorted normalized coordinates, then through the lens.
struct PlaneSampler {
  const Image8& image;
  const CameraModel& camera;
  cv::Matx33d h;
  double operator()(double x, double y) const {
    const cv::Vec3d v = h * cv::Vec3d(x, y, 1.0);
    const Eigen::Vector2d nrm(v[0] / v[2], v[1] / v[2]);
    return Bilinear(image, camera.PixelFromNormalized(camera.Distort(nrm)));
  }
};

// Mean grey level of each code cell (3 x 3 samples away from the cell's edges).
std::vector<double> CodeCells(const PlaneSampler& sample) {
  const double inner = 0.5 - kArtmBorderFraction;
  const double cell = 2.0 * inner / kArtmCodeCells;
  std::vector<double> values(static_cast<std::size_t>(kArtmCodeCells * kArtmCodeCells));
  for (int j = 0; j < kArtmCodeCells; ++j) {
    for (int i = 0; i < kArtmCodeCells; ++i) {
      double sum = 0.0;
      for (int sy = 0; sy < 3; ++sy) {
        for (int sx = 0; sx < 3; ++sx) {
          sum += sample(-inner + (i + 0.3 + 0.2 * sx) * cell, -inner + (j + 0.3 + 0.2 * sy) * cell);
        }
      }
      values[static_cast<std::size_t>(j * kArtmCodeCells + i)] = sum / 9.0;
    }
  }
  return values;
}

// The border's middle line, 16 samples per side.
double BorderMean(const PlaneSampler& sample) {
  const double mid = 0.5 - 0.5 * kArtmBorderFraction;
  double sum = 0.0;
  for (int k = 0; k < 16; ++k) {
    const double t = -mid + 2.0 * mid * (k + 0.5) / 16.0;
    sum += sample(t, -mid) + sample(t, mid) + sample(-mid, t) + sample(mid, t);
  }
  return sum / 64.0;
}

// Identification: the inner pattern rectified for each of the four corner assignments and
// correlated with every trained code. nullopt when a corner cannot be undistorted.
std::optional<CodeReading> ReadCode(const ArtmContext& ctx,
                                    const std::vector<Eigen::Vector2d>& corners) {
  std::vector<cv::Point2f> image_n;
  for (const auto& c : corners) {
    const auto nrm = ctx.camera.UndistortPixel(c);
    if (!nrm) return std::nullopt;
    image_n.emplace_back(static_cast<float>(nrm->x()), static_cast<float>(nrm->y()));
  }
  const std::vector<cv::Point2f> plane = {
      {-0.5f, -0.5f}, {0.5f, -0.5f}, {0.5f, 0.5f}, {-0.5f, 0.5f}};
  CodeReading reading;
  for (int r = 0; r < 4; ++r) {
    std::vector<cv::Point2f> assigned(4);
    for (int k = 0; k < 4; ++k) {
      assigned[static_cast<std::size_t>(k)] = image_n[static_cast<std::size_t>((k + r) % 4)];
    }
    const PlaneSampler sample{ctx.image, ctx.camera, cv::getPerspectiveTransform(plane, assigned)};
    const std::vector<double> values = CodeCells(sample);
    if (r == 0) reading.border_mean = BorderMean(sample);
    for (std::size_t t = 0; t < ctx.templates.size(); ++t) {
      const double score = Correlation(values, ctx.templates[t]);
      if (score > reading.best_score) {
        if (reading.best_score > reading.second_score) {
          reading.second_score = reading.best_score;
          reading.second_id = ctx.ids[reading.best_id];
        }
        reading.best_score = score;
        reading.best_id = t;
        reading.best_rotation = r;
        reading.best_values = values;
      } else if (score > reading.second_score) {
        reading.second_score = score;
        reading.second_id = ctx.ids[t];
      }
    }
  }
  return reading;
}

// Whether the reading is a trustworthy id: contrast in the pattern, a good and unambiguous
// score, light cells clearly lighter than the dark ones and the border. Empty when it is,
// else the reason.
std::string JudgeReading(const ArtmContext& ctx, const CodeReading& reading) {
  const ArtmDetectorOptions& options = ctx.options;
  const std::vector<double>& values = reading.best_values;
  {
    // A code needs light and dark cells: without contrast every correlation is noise.
    const double mean = std::accumulate(values.begin(), values.end(), 0.0) / values.size();
    double var = 0.0;
    for (const double v : values) var += (v - mean) * (v - mean);
    const double sigma = std::sqrt(var / values.size());
    if (sigma < 0.25 * options.min_contrast_dn) {
      return "inner pattern has no contrast (σ " + Fixed(sigma, 1) + " DN)";
    }
  }
  const int id = ctx.ids[reading.best_id];
  double light = 0.0, dark_cells = 0.0;
  int n_light = 0, n_dark = 0;
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (ctx.templates[reading.best_id][k] > 0.5) {
      light += values[k];
      ++n_light;
    } else {
      dark_cells += values[k];
      ++n_dark;
    }
  }
  light /= std::max(1, n_light);
  dark_cells /= std::max(1, n_dark);
  if (reading.best_score < options.min_template_score) {
    return "best template score " + Fixed(reading.best_score, 2) + " (id " + std::to_string(id) +
           ") below " + Fixed(options.min_template_score, 2) + ": id unreadable or not trained";
  }
  if (reading.best_score - reading.second_score < options.min_score_margin) {
    return "ambiguous: id " + std::to_string(id) + " score " + Fixed(reading.best_score, 2) +
           ", id " + std::to_string(reading.second_id) + " score " + Fixed(reading.second_score, 2);
  }
  if (light - dark_cells < options.min_contrast_dn ||
      light - reading.border_mean < options.min_contrast_dn) {
    return "contrast: light cells " + Fixed(light, 0) + " DN, dark cells " + Fixed(dark_cells, 0) +
           " DN, border " + Fixed(reading.border_mean, 0) + " DN (need " +
           Fixed(options.min_contrast_dn, 0) + " DN)";
  }
  return {};
}

// A marker read from a candidate, with its quadrilateral (to skip the regions inside it).
struct Accepted {
  Detection2d detection;
  std::vector<Eigen::Vector2d> quad;
};

// The detection: corners in the marker's order (the best rotation), confidence = the score.
Accepted MakeAccepted(const ArtmContext& ctx, const std::vector<Eigen::Vector2d>& corners,
                      const CodeReading& reading) {
  Accepted a;
  a.quad = corners;
  a.detection.type = ctx.options.type;
  a.detection.id = ctx.ids[reading.best_id];
  for (int k = 0; k < 4; ++k) {
    a.detection.points_px.emplace_back(
        corners[static_cast<std::size_t>((k + reading.best_rotation) % 4)]);
  }
  for (const auto& p : a.detection.points_px) a.detection.outline_px.push_back(*p);
  a.detection.confidence = std::clamp(reading.best_score, 0.0, 1.0);
  return a;
}

// One candidate through every step: the marker, or nullopt when it is skipped (inside a marker
// already found, or smaller than the smallest marker) or rejected (the reason goes to `out`).
std::optional<Accepted> ReadCandidate(const ArtmContext& ctx, const std::vector<cv::Point>& contour,
                                      const std::vector<Accepted>& accepted, ImageDetections& out) {
  const std::vector<Eigen::Vector2d> outline = Outline(contour);
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& p : outline) centre += p;
  centre /= static_cast<double>(outline.size());
  bool inside_marker = false;
  for (const Accepted& a : accepted) inside_marker = inside_marker || InsideConvex(a.quad, centre);
  if (inside_marker) return std::nullopt;  // a code cell of a marker already found
  const double region_area = cv::contourArea(contour);
  if (region_area < ctx.options.min_side_px * ctx.options.min_side_px) return std::nullopt;

  std::vector<Eigen::Vector2d> corners;
  if (std::string problem = QuadCorners(ctx, contour, centre, corners); !problem.empty()) {
    Reject(out, outline, std::move(problem));
    return std::nullopt;
  }
  double shortest = 0.0;
  std::string problem = CheckShape(ctx.options, contour, region_area, corners, shortest);
  if (problem.empty() && ctx.options.refine_corners) {
    problem = RefineCorners(ctx.image, ctx.options, shortest, corners);
  }
  if (problem.empty() && !InsideImage(corners, ctx.image)) problem = "touches the image border";
  const std::optional<CodeReading> reading =
      problem.empty() ? ReadCode(ctx, corners) : std::nullopt;
  if (problem.empty() && !reading) problem = "corner outside the invertible lens region";
  if (problem.empty()) problem = JudgeReading(ctx, *reading);
  if (!problem.empty()) {
    Reject(out, corners, std::move(problem));
    return std::nullopt;
  }
  return MakeAccepted(ctx, corners, *reading);
}

// One detection per id: the best score wins, the others are rejected as duplicates. Rejections
// inside an accepted marker are its own parts (code cells), not candidates, and are dropped.
void KeepBestPerId(const std::vector<Accepted>& accepted, ImageDetections& out) {
  std::map<int, std::size_t> best_by_id;
  for (std::size_t k = 0; k < accepted.size(); ++k) {
    const auto it = best_by_id.find(accepted[k].detection.id);
    if (it == best_by_id.end()) {
      best_by_id[accepted[k].detection.id] = k;
      continue;
    }
    std::size_t keep = it->second;
    std::size_t drop = k;
    if (accepted[k].detection.confidence > accepted[keep].detection.confidence) {
      std::swap(keep, drop);
    }
    it->second = keep;
    Reject(out, accepted[drop].quad,
           "duplicate id " + std::to_string(accepted[drop].detection.id) +
               " (another candidate scored higher)");
  }
  for (const auto& [id, k] : best_by_id) out.markers.push_back(accepted[k].detection);
  std::vector<RejectedCandidate> kept;
  for (RejectedCandidate& r : out.rejected) {
    bool inside = false;
    for (const auto& [id, k] : best_by_id) {
      inside = inside || InsideConvex(accepted[k].quad, r.position_px);
    }
    if (!inside) kept.push_back(std::move(r));
  }
  out.rejected = std::move(kept);
}

}  // namespace

ImageDetections ArtmDetector::Detect(const Image8& image, const CameraModel& camera) const {
  const detail::DarkRegions regions = detail::FindDarkRegions(
      image, camera, "ArtmDetector", options_.threshold_window_px, options_.threshold_offset_dn);
  const ArtmContext ctx{image, camera, options_, ids_, templates_};
  ImageDetections out;
  std::vector<Accepted> accepted;
  for (const std::size_t ci : CandidatesLargestFirst(regions, options_.min_side_px)) {
    if (auto a = ReadCandidate(ctx, regions.contours[ci], accepted, out)) {
      accepted.push_back(std::move(*a));
    }
  }
  KeepBestPerId(accepted, out);
  return out;
}

}  // namespace waymark::markers
