// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/plate_detection.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::calibration {
namespace {

double Bilinear(const Image8& image, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x));
  const int y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= image.width || y0 + 1 >= image.height) return -1.0;
  const double fx = x - x0;
  const double fy = y - y0;
  const double a = image.at(x0, y0);
  const double b = image.at(x0 + 1, y0);
  const double c = image.at(x0, y0 + 1);
  const double d = image.at(x0 + 1, y0 + 1);
  return (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
}

double Shoelace(const std::array<Eigen::Vector2d, 4>& q) {
  double area = 0.0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d& a = q[i];
    const Eigen::Vector2d& b = q[(i + 1) % 4];
    area += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * area;
}

struct Blob {
  Eigen::Vector2d centroid;
  double area = 0.0;
  double circularity = 0.0;
};

// Subpixel rim points of a dark blob: where the grey profile along each ray from the centre
// first rises through the mid level between the blob's inside and the plate around it.
std::vector<Eigen::Vector2d> RimPoints(const Image8& image, const Blob& blob, int rays) {
  const double r = std::sqrt(blob.area / kPi);
  std::vector<double> outside;
  double inside = 255.0;
  for (int k = 0; k < rays; ++k) {
    const double a = 2.0 * kPi * k / rays;
    const Eigen::Vector2d u(std::cos(a), std::sin(a));
    for (double t = 0.0; t <= 0.35 * r; t += 0.5) {
      const double v =
          Bilinear(image, blob.centroid.x() + t * u.x(), blob.centroid.y() + t * u.y());
      if (v >= 0.0) inside = std::min(inside, v);
    }
    for (const double t : {1.6 * r, 1.75 * r, 1.9 * r}) {
      const double v =
          Bilinear(image, blob.centroid.x() + t * u.x(), blob.centroid.y() + t * u.y());
      if (v >= 0.0) outside.push_back(v);
    }
  }
  std::vector<Eigen::Vector2d> points;
  if (outside.empty()) return points;
  std::nth_element(outside.begin(), outside.begin() + outside.size() / 2, outside.end());
  const double light = outside[outside.size() / 2];
  if (light - inside < 20.0) return points;  // no contrast: not a mark
  const double mid = 0.5 * (light + inside);
  const double step = 0.25;
  for (int k = 0; k < rays; ++k) {
    const double a = 2.0 * kPi * k / rays;
    const Eigen::Vector2d u(std::cos(a), std::sin(a));
    double previous_t = 0.25 * r;
    double previous_v = Bilinear(image, blob.centroid.x() + previous_t * u.x(),
                                 blob.centroid.y() + previous_t * u.y());
    for (double t = previous_t + step; t <= 2.0 * r; t += step) {
      const double v =
          Bilinear(image, blob.centroid.x() + t * u.x(), blob.centroid.y() + t * u.y());
      if (v < 0.0 || previous_v < 0.0) break;
      if (previous_v < mid && v >= mid) {
        const double crossing = previous_t + step * (mid - previous_v) / (v - previous_v);
        points.push_back(blob.centroid + crossing * u);
        break;
      }
      previous_t = t;
      previous_v = v;
    }
  }
  return points;
}

Eigen::Vector2d Apply(const cv::Mat& h, const Eigen::Vector2d& p) {
  const double w = h.at<double>(2, 0) * p.x() + h.at<double>(2, 1) * p.y() + h.at<double>(2, 2);
  return {(h.at<double>(0, 0) * p.x() + h.at<double>(0, 1) * p.y() + h.at<double>(0, 2)) / w,
          (h.at<double>(1, 0) * p.x() + h.at<double>(1, 1) * p.y() + h.at<double>(1, 2)) / w};
}

std::string Position(const Eigen::Vector2d& p) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

}  // namespace

std::vector<std::string> PlateDetectionOptions::Validate() const {
  std::vector<std::string> problems;
  if (min_marks < 4)
    problems.push_back("min_marks = " + std::to_string(min_marks) + ": must be >= 4");
  if (!(min_circularity > 0.0 && min_circularity <= 1.0)) {
    problems.push_back("min_circularity = " + std::to_string(min_circularity) +
                       ": must be in (0, 1]");
  }
  if (min_mark_area_px < 4) {
    problems.push_back("min_mark_area_px = " + std::to_string(min_mark_area_px) + ": must be >= 4");
  }
  if (rays < 12) problems.push_back("rays = " + std::to_string(rays) + ": must be >= 12");
  if (!(max_ellipse_rms_px > 0.0)) problems.push_back("max_ellipse_rms_px: must be > 0");
  if (!(max_identification_error > 0.0 && max_identification_error < 0.5)) {
    problems.push_back("max_identification_error = " + std::to_string(max_identification_error) +
                       ": must be in (0, 0.5)");
  }
  return problems;
}

std::optional<Ellipse> FitEllipse(const std::vector<Eigen::Vector2d>& points) {
  const int n = static_cast<int>(points.size());
  if (n < 6) return std::nullopt;
  // Condition the problem: centre and scale the points.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= n;
  double scale = 0.0;
  for (const auto& p : points) scale += (p - mean).squaredNorm();
  scale = std::sqrt(scale / n);
  if (!(scale > 0.0)) return std::nullopt;
  Eigen::MatrixXd d1(n, 3);
  Eigen::MatrixXd d2(n, 3);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d q = (points[i] - mean) / scale;
    d1.row(i) << q.x() * q.x(), q.x() * q.y(), q.y() * q.y();
    d2.row(i) << q.x(), q.y(), 1.0;
  }
  const Eigen::Matrix3d s1 = d1.transpose() * d1;
  const Eigen::Matrix3d s2 = d1.transpose() * d2;
  const Eigen::Matrix3d s3 = d2.transpose() * d2;
  const Eigen::FullPivLU<Eigen::Matrix3d> s3_lu(s3);
  if (!s3_lu.isInvertible()) return std::nullopt;
  const Eigen::Matrix3d t = -s3_lu.inverse() * s2.transpose();
  const Eigen::Matrix3d m = s1 + s2 * t;
  Eigen::Matrix3d reduced;  // C1^-1 * M for the constraint 4ac - b^2 = 1
  reduced.row(0) = m.row(2) / 2.0;
  reduced.row(1) = -m.row(1);
  reduced.row(2) = m.row(0) / 2.0;
  const Eigen::EigenSolver<Eigen::Matrix3d> solver(reduced);
  Eigen::Vector3d a1 = Eigen::Vector3d::Zero();
  bool found = false;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d v = solver.eigenvectors().col(k).real();
    if (4.0 * v[0] * v[2] - v[1] * v[1] > 0.0) {
      a1 = v;
      found = true;
      break;
    }
  }
  if (!found) return std::nullopt;
  const Eigen::Vector3d a2 = t * a1;
  const double a = a1[0], b = a1[1], c = a1[2], d = a2[0], e = a2[1], f = a2[2];
  const double den = b * b - 4.0 * a * c;
  if (std::abs(den) < 1e-300) return std::nullopt;
  const Eigen::Vector2d centre_n((2.0 * c * d - b * e) / den, (2.0 * a * e - b * d) / den);
  const double f_centre = a * centre_n.x() * centre_n.x() + b * centre_n.x() * centre_n.y() +
                          c * centre_n.y() * centre_n.y() + d * centre_n.x() + e * centre_n.y() + f;
  Eigen::Matrix2d q;
  q << a, b / 2.0, b / 2.0, c;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> qs(q);
  const double l0 = qs.eigenvalues()[0];
  const double l1 = qs.eigenvalues()[1];
  if (!(-f_centre / l0 > 0.0) || !(-f_centre / l1 > 0.0)) return std::nullopt;
  Ellipse ellipse;
  ellipse.centre = mean + scale * centre_n;
  const double axis0 = std::sqrt(-f_centre / l0);  // larger: smaller eigenvalue
  const double axis1 = std::sqrt(-f_centre / l1);
  ellipse.semi_major = scale * std::max(axis0, axis1);
  ellipse.semi_minor = scale * std::min(axis0, axis1);
  const Eigen::Vector2d major =
      (axis0 >= axis1 ? qs.eigenvectors().col(0) : qs.eigenvectors().col(1));
  ellipse.angle_rad = std::atan2(major.y(), major.x());
  // Sampson distance as the geometric residual.
  double sum2 = 0.0;
  for (const auto& p : points) {
    const Eigen::Vector2d r = (p - mean) / scale;
    const double value =
        a * r.x() * r.x() + b * r.x() * r.y() + c * r.y() * r.y() + d * r.x() + e * r.y() + f;
    const Eigen::Vector2d grad(2.0 * a * r.x() + b * r.y() + d, b * r.x() + 2.0 * c * r.y() + e);
    const double distance = grad.norm() > 0.0 ? value / grad.norm() : 0.0;
    sum2 += distance * distance;
  }
  ellipse.rms = scale * std::sqrt(sum2 / n);
  if (!ellipse.centre.allFinite()) return std::nullopt;
  return ellipse;
}

PlateObservation PlateDetection::ToObservation() const {
  PlateObservation obs;
  for (const DetectedMark& m : marks) {
    obs.point_ids.push_back(m.id);
    obs.pixels.push_back(m.centre_px);
  }
  return obs;
}

namespace {

// A mark candidate from one dark contour: area, roundness, subpixel rim and ellipse fit.
// nullopt (and the reason in `rejected`) when it is not a usable mark; blobs smaller than a mark
// are only reported when `report_small` (inside the frame; elsewhere they are just texture).
std::optional<DetectedMark> FitMark(const Image8& image, const std::vector<cv::Point>& c,
                                    const PlateDetectionOptions& options, bool report_small,
                                    std::vector<RejectedCandidate>& rejected) {
  const cv::Moments m = cv::moments(c);
  if (m.m00 <= 0.0) return std::nullopt;
  Blob blob;
  blob.centroid = Eigen::Vector2d(m.m10 / m.m00, m.m01 / m.m00);
  blob.area = m.m00;
  const double perimeter = cv::arcLength(c, true);
  blob.circularity = perimeter > 0.0 ? 4.0 * kPi * blob.area / (perimeter * perimeter) : 0.0;
  if (blob.area < options.min_mark_area_px) {
    if (report_small) {
      rejected.push_back({blob.centroid, "blob of " + std::to_string(static_cast<int>(blob.area)) +
                                             " px is smaller than a mark (noise or dirt)"});
    }
    return std::nullopt;
  }
  const cv::Rect box = cv::boundingRect(c);
  if (box.x <= 1 || box.y <= 1 || box.x + box.width >= image.width - 1 ||
      box.y + box.height >= image.height - 1) {
    if (blob.circularity >= 0.3 * options.min_circularity) {
      rejected.push_back(
          {blob.centroid, "blob at " + Position(blob.centroid) + " is cut by the image border"});
    }
    return std::nullopt;
  }
  if (blob.circularity < options.min_circularity) {
    if (report_small) {
      std::ostringstream reason;
      reason.precision(2);
      reason << "not round enough to be a mark (circularity " << blob.circularity << ", need "
             << options.min_circularity << ")";
      rejected.push_back({blob.centroid, reason.str()});
    }
    return std::nullopt;
  }
  const std::vector<Eigen::Vector2d> rim = RimPoints(image, blob, options.rays);
  if (static_cast<int>(rim.size()) < options.rays / 2) {
    rejected.push_back({blob.centroid, "edge found on only " + std::to_string(rim.size()) + " of " +
                                           std::to_string(options.rays) +
                                           " rays (low contrast or touching another shape)"});
    return std::nullopt;
  }
  const auto ellipse = FitEllipse(rim);
  if (!ellipse || ellipse->rms > options.max_ellipse_rms_px) {
    std::ostringstream reason;
    reason.precision(3);
    reason << "edge is not an ellipse";
    if (ellipse) {
      reason << " (fit RMS " << ellipse->rms << " px, allowed " << options.max_ellipse_rms_px
             << ")";
    }
    rejected.push_back({blob.centroid, reason.str()});
    return std::nullopt;
  }
  DetectedMark mark;
  mark.ellipse_centre_px = ellipse->centre;
  mark.centre_px = ellipse->centre;
  mark.semi_major_px = ellipse->semi_major;
  mark.semi_minor_px = ellipse->semi_minor;
  mark.angle_rad = ellipse->angle_rad;
  mark.edge_points = static_cast<int>(rim.size());
  mark.ellipse_rms_px = ellipse->rms;
  return mark;
}

cv::Mat FitHomography(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to) {
  if (from.size() < 4) return {};
  return cv::findHomography(from, to, 0);
}

// The marks seen as a lattice: integer coordinates (i, j) per candidate, grown from a seed by
// local prediction (so perspective is followed), without knowing yet which mark is which.
struct Lattice {
  std::vector<std::optional<std::pair<int, int>>> coordinate;  // per candidate
  int assigned = 0;
};

double MeanRadius(const DetectedMark& mark) {
  return std::sqrt(mark.semi_major_px * mark.semi_minor_px);
}

// Neighbours: the pitch is twice the mark diameter, four radii; foreshortening up to ~60°
// keeps it within [2.5, 6] mean radii.
std::vector<std::vector<std::size_t>> LatticeNeighbours(const std::vector<DetectedMark>& marks) {
  std::vector<std::vector<std::size_t>> neighbours(marks.size());
  for (std::size_t a = 0; a < marks.size(); ++a) {
    for (std::size_t b = 0; b < marks.size(); ++b) {
      if (a == b) continue;
      const double d = (marks[a].ellipse_centre_px - marks[b].ellipse_centre_px).norm();
      if (d > 2.5 * MeanRadius(marks[a]) && d < 6.0 * MeanRadius(marks[a])) {
        neighbours[a].push_back(b);
      }
    }
  }
  return neighbours;
}

// The seed: the mark with the most neighbours, the one nearest the centroid among equals (most
// likely inside the plate, not at a stray blob).
std::size_t LatticeSeed(const std::vector<DetectedMark>& marks,
                        const std::vector<std::vector<std::size_t>>& neighbours) {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& m : marks) centroid += m.ellipse_centre_px;
  centroid /= static_cast<double>(marks.size());
  std::size_t seed = 0;
  for (std::size_t k = 1; k < marks.size(); ++k) {
    const bool more = neighbours[k].size() > neighbours[seed].size();
    const bool tie_closer = neighbours[k].size() == neighbours[seed].size() &&
                            (marks[k].ellipse_centre_px - centroid).norm() <
                                (marks[seed].ellipse_centre_px - centroid).norm();
    if (more || tie_closer) seed = k;
  }
  return seed;
}

// The seed's lattice basis: u to its nearest neighbour, v to the neighbour most nearly
// perpendicular to u (the nearer of equals). v is zero when no neighbour is at least 30° off u.
std::pair<Eigen::Vector2d, Eigen::Vector2d> SeedBasis(
    const std::vector<DetectedMark>& marks, std::size_t seed,
    const std::vector<std::size_t>& seed_neighbours) {
  const Eigen::Vector2d p_seed = marks[seed].ellipse_centre_px;
  Eigen::Vector2d u(0, 0);
  for (const std::size_t n : seed_neighbours) {
    const Eigen::Vector2d d = marks[n].ellipse_centre_px - p_seed;
    if (u.isZero() || d.norm() < u.norm()) u = d;
  }
  Eigen::Vector2d v(0, 0);
  double best_sine = 0.5;
  for (const std::size_t n : seed_neighbours) {
    const Eigen::Vector2d d = marks[n].ellipse_centre_px - p_seed;
    const double sine = std::abs(u.x() * d.y() - u.y() * d.x()) / (u.norm() * d.norm());
    if (sine > best_sine + 1e-9 || (std::abs(sine - best_sine) < 1e-9 && d.norm() < v.norm())) {
      best_sine = sine;
      v = d;
    }
  }
  return {u, v};
}

// Grows the lattice from the seed in breadth-first order: each step predicts the next node
// locally (so perspective is followed) and takes the nearest free mark of a similar size.
class LatticeGrowth {
 public:
  LatticeGrowth(const std::vector<DetectedMark>& marks, Lattice& lattice)
      : marks_(marks), lattice_(lattice) {}

  void Grow(std::size_t seed, const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
    std::vector<std::pair<int, int>> queue = {{0, 0}};
    grid_[{0, 0}] = seed;
    lattice_.coordinate[seed] = std::make_pair(0, 0);
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const auto [i, j] = queue[q];
      for (const auto& [di, dj] :
           {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        if (grid_.count({i + di, j + dj}) != 0) continue;
        const Eigen::Vector2d step = Step(i, j, di, dj, di != 0 ? double(di) * u : double(dj) * v);
        const std::size_t best = NearestFreeMark(*Position(i, j) + step, 0.3 * step.norm());
        if (best == marks_.size()) continue;
        const double area_ratio =
            (marks_[best].semi_major_px * marks_[best].semi_minor_px) /
            (marks_[grid_[{i, j}]].semi_major_px * marks_[grid_[{i, j}]].semi_minor_px);
        if (area_ratio < 0.4 || area_ratio > 2.5) continue;
        grid_[{i + di, j + dj}] = best;
        lattice_.coordinate[best] = std::make_pair(i + di, j + dj);
        queue.push_back({i + di, j + dj});
      }
    }
    lattice_.assigned = static_cast<int>(grid_.size());
  }

 private:
  std::optional<Eigen::Vector2d> Position(int i, int j) const {
    const auto it = grid_.find({i, j});
    if (it == grid_.end()) return std::nullopt;
    return marks_[it->second].ellipse_centre_px;
  }

  // Step from (i, j) towards (i + di, j + dj): continue the line through the node when its
  // back neighbour is known, else the same step of a neighbouring parallel line, else the
  // seed's basis.
  Eigen::Vector2d Step(int i, int j, int di, int dj, const Eigen::Vector2d& basis_step) const {
    if (const auto back = Position(i - di, j - dj)) return *Position(i, j) - *back;
    for (const int side : {1, -1}) {
      const int si = i + (di == 0 ? side : 0);
      const int sj = j + (dj == 0 ? side : 0);
      const auto a = Position(si, sj);
      const auto b = Position(si + di, sj + dj);
      if (a && b) return *b - *a;
    }
    return basis_step;
  }

  // The unassigned mark nearest to `predicted` within `max_distance`; marks.size() if none.
  std::size_t NearestFreeMark(const Eigen::Vector2d& predicted, double max_distance) const {
    std::size_t best = marks_.size();
    double best_distance = max_distance;
    for (std::size_t k = 0; k < marks_.size(); ++k) {
      if (lattice_.coordinate[k]) continue;
      const double d = (marks_[k].ellipse_centre_px - predicted).norm();
      if (d < best_distance) {
        best_distance = d;
        best = k;
      }
    }
    return best;
  }

  const std::vector<DetectedMark>& marks_;
  Lattice& lattice_;
  std::map<std::pair<int, int>, std::size_t> grid_;
};

Lattice GrowLattice(const std::vector<DetectedMark>& marks) {
  Lattice lattice;
  lattice.coordinate.assign(marks.size(), std::nullopt);
  if (marks.size() < 4) return lattice;
  const std::vector<std::vector<std::size_t>> neighbours = LatticeNeighbours(marks);
  const std::size_t seed = LatticeSeed(marks, neighbours);
  if (neighbours[seed].size() < 2) return lattice;
  const auto [u, v] = SeedBasis(marks, seed, neighbours[seed]);
  if (v.isZero()) return lattice;
  LatticeGrowth(marks, lattice).Grow(seed, u, v);
  return lattice;
}

// Evidence of the frame and the orientation triangle for one identification hypothesis:
// sampled in the dark/light mask where the plate says dark or light. Returns matched and total
// weight of the samples that fall inside the image.
struct FrameEvidence {
  double matched = 0.0;
  double total = 0.0;
  double Score() const { return total > 0.0 ? matched / total : 0.0; }
  // Log-likelihood ratio of "this placement is right" (each sample agrees with probability
  // 0.95) against "no information" (0.5): agreement +0.64, disagreement -2.3 per unit weight.
  // A placement cannot win by pushing more samples into the image, only by not contradicting it.
  double LogLikelihoodRatio() const {
    return matched * std::log(2.0 * 0.95) + (total - matched) * std::log(2.0 * 0.05);
  }
};

struct PlateSample {
  Eigen::Vector2d xy;
  bool dark = false;
  double weight = 1.0;
};

std::vector<PlateSample> FrameSamples(const CirclePlate& plate) {
  std::vector<PlateSample> samples;
  const double h = plate.frame_size_m / 2.0;
  const double w = plate.frame_width_m;
  const double r = plate.mark_diameter_m / 2.0;
  constexpr int kPerSide = 24;
  const double bar = h - w / 2.0;
  const double band_x = 0.5 * ((h - w) + (plate.cols - 1) / 2.0 * plate.pitch_m + r);
  const double band_y = 0.5 * ((h - w) + (plate.rows - 1) / 2.0 * plate.pitch_m + r);
  for (int k = 0; k < kPerSide; ++k) {
    const double f = -1.0 + 2.0 * (k + 0.5) / kPerSide;
    for (const double sign : {-1.0, 1.0}) {
      samples.push_back({{f * (h - w), sign * bar}, true, 1.0});
      samples.push_back({{sign * bar, f * (h - w)}, true, 1.0});
      samples.push_back({{0.8 * f * band_x, sign * band_y}, false, 1.0});
      samples.push_back({{sign * band_x, 0.8 * f * band_y}, false, 1.0});
    }
  }
  // The orientation triangle (legs 2.5 frame widths, plate.h) at P0's inner corner; the other
  // inner corners are light. Each counts as much as half a side of the frame.
  const double t = 2.5 * w;
  const double inner = h - w - t / 3.0;
  samples.push_back({{-inner, -inner}, true, 12.0});
  samples.push_back({{inner, -inner}, false, 12.0});
  samples.push_back({{-inner, inner}, false, 12.0});
  samples.push_back({{inner, inner}, false, 12.0});
  return samples;
}

FrameEvidence ScoreHypothesis(const cv::Mat& dark_mask, const cv::Mat& plate_to_image,
                              const std::vector<PlateSample>& samples) {
  FrameEvidence e;
  for (const PlateSample& s : samples) {
    const Eigen::Vector2d p = Apply(plate_to_image, s.xy);
    const int x = static_cast<int>(std::lround(p.x()));
    const int y = static_cast<int>(std::lround(p.y()));
    if (!p.allFinite() || x < 3 || y < 3 || x >= dark_mask.cols - 3 || y >= dark_mask.rows - 3) {
      continue;
    }
    const bool is_dark = dark_mask.at<std::uint8_t>(y, x) != 0;
    e.total += s.weight;
    if (is_dark == s.dark) e.matched += s.weight;
  }
  return e;
}

// Dark regions by a local mean threshold, so uneven light across the plate does not matter.
cv::Mat DarkMask(const Image8& image) {
  const cv::Mat grey(image.height, image.width, CV_8UC1,
                     const_cast<std::uint8_t*>(image.pixels.data()));
  cv::Mat dark;
  const int block = std::max(31, (std::min(image.width, image.height) / 12) | 1);
  cv::adaptiveThreshold(grey, dark, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV, block,
                        12);
  return dark;
}

// The dark regions' contours and how they nest (frame, its hole, the marks in the hole).
struct ContourTree {
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;  // OpenCV's [next, previous, first child, parent]
};

ContourTree TraceContours(const cv::Mat& dark) {
  ContourTree tree;
  cv::findContours(dark.clone(), tree.contours, tree.hierarchy, cv::RETR_TREE,
                   cv::CHAIN_APPROX_NONE);
  return tree;
}

// The best frame candidate: a dark convex quadrilateral and its hole with the most blobs.
struct FrameCandidate {
  int frame = -1;                            // contour index; -1: none found
  int hole = -1;                             // contour index of the hole
  int blob_count = 0;                        // blobs inside the hole
  std::array<Eigen::Vector2d, 4> corners{};  // of the quadrilateral, in contour order
};

FrameCandidate FindFrame(const ContourTree& tree, const PlateDetectionOptions& options) {
  const auto& contours = tree.contours;
  const auto& hierarchy = tree.hierarchy;
  FrameCandidate best;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    if (hierarchy[i][2] < 0) continue;  // no hole
    const double perimeter = cv::arcLength(contours[i], true);
    std::vector<cv::Point> approx;
    cv::approxPolyDP(contours[i], approx, 0.02 * perimeter, true);
    if (approx.size() != 4 || !cv::isContourConvex(approx)) continue;
    if (cv::contourArea(approx) < 400.0 * options.min_mark_area_px) continue;
    for (int hole = hierarchy[i][2]; hole >= 0; hole = hierarchy[hole][0]) {
      int count = 0;
      for (int child = hierarchy[hole][2]; child >= 0; child = hierarchy[child][0]) ++count;
      if (count > best.blob_count) {
        best.blob_count = count;
        best.frame = static_cast<int>(i);
        best.hole = hole;
        for (int k = 0; k < 4; ++k) best.corners[k] = Eigen::Vector2d(approx[k].x, approx[k].y);
      }
    }
  }
  return best;
}

// The frame corners as P0, P1, P2, P3: the orientation triangle pushes the hole away from P0,
// and the visible face fixes the direction.
std::array<Eigen::Vector2d, 4> OrderFrameCorners(const std::vector<cv::Point>& hole,
                                                 const std::array<Eigen::Vector2d, 4>& corners) {
  std::array<double, 4> gap{};
  for (int k = 0; k < 4; ++k) {
    double nearest = 1e300;
    for (const cv::Point& p : hole) {
      nearest = std::min(nearest, (Eigen::Vector2d(p.x, p.y) - corners[k]).norm());
    }
    gap[k] = nearest;
  }
  const int p0 = static_cast<int>(std::max_element(gap.begin(), gap.end()) - gap.begin());
  std::array<Eigen::Vector2d, 4> ordered{};  // P0, P1, P2, P3
  for (const int direction : {1, 3}) {
    const std::array<Eigen::Vector2d, 4> cycle = {corners[p0], corners[(p0 + direction) % 4],
                                                  corners[(p0 + 2 * direction) % 4],
                                                  corners[(p0 + 3 * direction) % 4]};
    // P0 -> P1 -> P3 -> P2 runs with negative image-space (y down) area for the visible face.
    if (Shoelace(cycle) < 0.0) {
      ordered = {cycle[0], cycle[1], cycle[3], cycle[2]};
      break;
    }
  }
  return ordered;
}

// The plate located in the image: its candidate marks and the homography plate xy (m) -> image.
struct LocatedPlate {
  std::vector<DetectedMark> candidates;
  cv::Mat homography;
};

// Whole frame in view: the candidates are the blobs in its hole, the homography comes from the
// frame corners. nullopt (result.message says why) when the corners are degenerate.
std::optional<LocatedPlate> LocateByFrame(const Image8& image, const ContourTree& tree,
                                          const FrameCandidate& frame, const CirclePlate& plate,
                                          const PlateDetectionOptions& options,
                                          PlateDetection& result) {
  const std::array<Eigen::Vector2d, 4> ordered =
      OrderFrameCorners(tree.contours[frame.hole], frame.corners);
  result.frame_corners_px = ordered;
  LocatedPlate located;
  for (int child = tree.hierarchy[frame.hole][2]; child >= 0; child = tree.hierarchy[child][0]) {
    if (auto mark = FitMark(image, tree.contours[child], options, true, result.rejected)) {
      located.candidates.push_back(*mark);
    }
  }
  const auto measurement = plate.MeasurementPoints();
  std::vector<cv::Point2d> plate_xy;
  std::vector<cv::Point2d> image_xy;
  for (int k = 0; k < 4; ++k) {
    plate_xy.emplace_back(measurement[k].x(), measurement[k].y());
    image_xy.emplace_back(ordered[k].x(), ordered[k].y());
  }
  located.homography = FitHomography(plate_xy, image_xy);
  if (located.homography.empty()) {
    result.message = "plate not found: its frame corners are degenerate";
    return std::nullopt;
  }
  return located;
}

// Partial view: every round dark blob that is not a hole (a light region inside a dark one).
std::vector<DetectedMark> RoundBlobs(const Image8& image, const ContourTree& tree,
                                     const PlateDetectionOptions& options,
                                     std::vector<RejectedCandidate>& rejected) {
  std::vector<DetectedMark> candidates;
  for (std::size_t i = 0; i < tree.contours.size(); ++i) {
    int depth = 0;
    for (int parent = tree.hierarchy[i][3]; parent >= 0; parent = tree.hierarchy[parent][3]) {
      ++depth;
    }
    if (depth % 2 != 0) continue;
    if (auto mark = FitMark(image, tree.contours[i], options, false, rejected)) {
      candidates.push_back(*mark);
    }
  }
  return candidates;
}

// The candidates on the lattice, with their lattice coordinates; the others are rejected.
struct LatticeMarks {
  std::vector<DetectedMark> marks;
  std::vector<std::pair<int, int>> ij;
};

LatticeMarks KeepLatticeMarks(const std::vector<DetectedMark>& candidates, const Lattice& lattice,
                              std::vector<RejectedCandidate>& rejected) {
  LatticeMarks on_lattice;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    if (lattice.coordinate[k]) {
      on_lattice.marks.push_back(candidates[k]);
      on_lattice.ij.push_back(*lattice.coordinate[k]);
    } else {
      rejected.push_back(
          {candidates[k].ellipse_centre_px, "blob at " + Position(candidates[k].ellipse_centre_px) +
                                                " is round but not on the plate's mark grid"});
    }
  }
  return on_lattice;
}

// One way of placing the lattice on the plate, with the frame evidence for it.
struct Hypothesis {
  cv::Mat h;  // plate xy (m) -> image
  FrameEvidence evidence;
};

// The lattice coordinates turned by one of its 8 symmetries, and their bounding box.
struct TurnedLattice {
  std::vector<std::pair<int, int>> cr;  // (column, row) before the offset
  int min_c = 1 << 20, max_c = -(1 << 20), min_r = 1 << 20, max_r = -(1 << 20);
};

TurnedLattice Turn(const int (&m)[4], const std::vector<std::pair<int, int>>& ij) {
  TurnedLattice t;
  for (const auto& [i, j] : ij) {
    const int c = m[0] * i + m[1] * j;
    const int r = m[2] * i + m[3] * j;
    t.cr.emplace_back(c, r);
    t.min_c = std::min(t.min_c, c);
    t.max_c = std::max(t.max_c, c);
    t.min_r = std::min(t.min_r, r);
    t.max_r = std::max(t.max_r, r);
  }
  return t;
}

// Hypotheses: the 8 symmetries of the lattice and every offset that keeps the marks on the
// plate; the printed face's handedness removes half. Sorted by their evidence, best first.
std::vector<Hypothesis> PlacementHypotheses(const LatticeMarks& lattice, const CirclePlate& plate,
                                            const cv::Mat& dark) {
  const std::vector<Eigen::Vector3d> centres = plate.MarkCentres();
  const std::vector<PlateSample> samples = FrameSamples(plate);
  std::vector<Hypothesis> scored;
  const int symmetries[8][4] = {{1, 0, 0, 1},  {0, -1, 1, 0}, {-1, 0, 0, -1}, {0, 1, -1, 0},
                                {1, 0, 0, -1}, {-1, 0, 0, 1}, {0, 1, 1, 0},   {0, -1, -1, 0}};
  for (const auto& m : symmetries) {
    const TurnedLattice t = Turn(m, lattice.ij);
    for (int oc = -t.min_c; oc + t.max_c < plate.cols; ++oc) {
      for (int orow = -t.min_r; orow + t.max_r < plate.rows; ++orow) {
        std::vector<cv::Point2d> from;
        std::vector<cv::Point2d> to;
        for (std::size_t k = 0; k < t.cr.size(); ++k) {
          const Eigen::Vector3d& centre =
              centres[(t.cr[k].second + orow) * plate.cols + t.cr[k].first + oc];
          from.emplace_back(centre.x(), centre.y());
          to.emplace_back(lattice.marks[k].ellipse_centre_px.x(),
                          lattice.marks[k].ellipse_centre_px.y());
        }
        const cv::Mat h = FitHomography(from, to);
        if (h.empty()) continue;
        const Eigen::Vector2d o = Apply(h, {0.0, 0.0});
        const Eigen::Vector2d ex = Apply(h, {plate.pitch_m, 0.0}) - o;
        const Eigen::Vector2d ey = Apply(h, {0.0, plate.pitch_m}) - o;
        if (ex.x() * ey.y() - ex.y() * ey.x() >= 0.0) continue;  // seen from behind
        scored.push_back({h, ScoreHypothesis(dark, h, samples)});
      }
    }
  }
  std::sort(scored.begin(), scored.end(), [](const Hypothesis& a, const Hypothesis& b) {
    return a.evidence.LogLikelihoodRatio() > b.evidence.LogLikelihoodRatio();
  });
  return scored;
}

// A clear winner: it agrees with at least 85 % of its samples and is e^10 times likelier than
// the runner-up (more than one orientation-triangle sample's worth).
bool HasClearWinner(const std::vector<Hypothesis>& scored) {
  constexpr double kMinScore = 0.85;
  constexpr double kMinMargin = 10.0;
  return !(scored.empty() || scored[0].evidence.Score() < kMinScore ||
           (scored.size() > 1 &&
            scored[0].evidence.LogLikelihoodRatio() - scored[1].evidence.LogLikelihoodRatio() <
                kMinMargin));
}

// No clear winner: the message says how close the best placements came; every candidate is
// rejected as ambiguous.
void ReportAmbiguous(const std::vector<DetectedMark>& candidates,
                     const std::vector<Hypothesis>& scored, PlateDetection& result) {
  std::ostringstream message;
  message.precision(2);
  message << "plate not identified: " << candidates.size()
          << " marks form a grid, but too little of the frame and orientation triangle is "
             "visible to tell which marks they are";
  if (!scored.empty()) {
    message << " (best match " << scored[0].evidence.Score() << " of the frame evidence";
    if (scored.size() > 1) message << ", runner-up " << scored[1].evidence.Score();
    message << ")";
  }
  message << ". Bring the plate corner with the triangle, or two frame sides, into view.";
  for (const auto& c : candidates) {
    result.rejected.push_back({c.ellipse_centre_px, "blob at " + Position(c.ellipse_centre_px) +
                                                        " could not be identified (ambiguous "
                                                        "plate orientation)"});
  }
  result.message = message.str();
}

// Partial view: the frame leaves the image. The round dark blobs are found as a lattice, and
// which mark is which from the visible frame and triangle. nullopt (result.message says why)
// when too few blobs form a lattice or the placement is ambiguous.
std::optional<LocatedPlate> LocateByLattice(const Image8& image, const ContourTree& tree,
                                            const cv::Mat& dark, const CirclePlate& plate,
                                            const PlateDetectionOptions& options,
                                            PlateDetection& result) {
  result.partial = true;
  const std::vector<DetectedMark> blobs = RoundBlobs(image, tree, options, result.rejected);
  const Lattice lattice = GrowLattice(blobs);
  if (lattice.assigned < options.min_marks) {
    result.message = "plate not found: no dark square frame with marks inside it, and only " +
                     std::to_string(lattice.assigned) + " marks form a regular grid (need " +
                     std::to_string(options.min_marks) +
                     "). Bring more of the plate, including part of its frame, into the image.";
    return std::nullopt;
  }
  LatticeMarks on_lattice = KeepLatticeMarks(blobs, lattice, result.rejected);
  const std::vector<Hypothesis> scored = PlacementHypotheses(on_lattice, plate, dark);
  if (!HasClearWinner(scored)) {
    ReportAmbiguous(on_lattice.marks, scored, result);
    return std::nullopt;
  }
  LocatedPlate located{std::move(on_lattice.marks), scored[0].h};
  const auto measurement = plate.MeasurementPoints();
  for (int k = 0; k < 4; ++k) {
    result.frame_corners_px[k] = Apply(located.homography, measurement[k].head<2>());
  }
  return located;
}

// Which candidate became which mark, and why the others did not.
struct Identification {
  std::map<int, std::size_t> assigned;  // mark id -> candidate
  std::vector<std::string> reasons;     // per candidate; empty: identified (or not yet judged)
};

// One pass: each candidate to the nearest mark position through the homography (setting its
// id); of two candidates for one mark the closer one wins.
Identification AssignMarks(std::vector<DetectedMark>& candidates, const cv::Mat& homography,
                           const CirclePlate& plate, const std::vector<Eigen::Vector3d>& centres,
                           const PlateDetectionOptions& options) {
  Identification result;
  result.reasons.assign(candidates.size(), std::string());
  const cv::Mat inverse = homography.inv();
  std::vector<double> errors(candidates.size(), 1e300);
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const Eigen::Vector2d xy = Apply(inverse, candidates[i].ellipse_centre_px);
    const int col = static_cast<int>(std::lround(xy.x() / plate.pitch_m + (plate.cols - 1) / 2.0));
    const int row = static_cast<int>(std::lround(xy.y() / plate.pitch_m + (plate.rows - 1) / 2.0));
    if (col < 0 || row < 0 || col >= plate.cols || row >= plate.rows) {
      result.reasons[i] = "lies inside the frame but outside the mark grid";
      continue;
    }
    const int id = row * plate.cols + col;
    errors[i] = (xy - centres[id].head<2>()).norm() / plate.pitch_m;
    if (errors[i] > options.max_identification_error) {
      std::ostringstream reason;
      reason.precision(2);
      reason << "is " << errors[i] << " pitches from the nearest mark position (allowed "
             << options.max_identification_error << ")";
      result.reasons[i] = reason.str();
      continue;
    }
    candidates[i].id = id;
    const auto existing = result.assigned.find(id);
    if (existing == result.assigned.end()) {
      result.assigned[id] = i;
    } else if (errors[i] < errors[existing->second]) {
      result.reasons[existing->second] = "a closer blob was taken as mark " + std::to_string(id);
      existing->second = i;
    } else {
      result.reasons[i] = "a closer blob was taken as mark " + std::to_string(id);
    }
  }
  return result;
}

// The homography refitted to the identified marks (empty when the fit fails).
cv::Mat RefitHomography(const Identification& identification,
                        const std::vector<DetectedMark>& candidates,
                        const std::vector<Eigen::Vector3d>& centres) {
  std::vector<cv::Point2d> from;
  std::vector<cv::Point2d> to;
  for (const auto& [id, i] : identification.assigned) {
    from.emplace_back(centres[id].x(), centres[id].y());
    to.emplace_back(candidates[i].ellipse_centre_px.x(), candidates[i].ellipse_centre_px.y());
  }
  return FitHomography(from, to);
}

// Two passes: the second through the homography refitted to the marks the first identified
// (when 6 or more), which follows the plate's perspective better than the frame corners alone.
Identification IdentifyMarks(LocatedPlate& located, const CirclePlate& plate,
                             const PlateDetectionOptions& options) {
  const std::vector<Eigen::Vector3d> centres = plate.MarkCentres();
  Identification first =
      AssignMarks(located.candidates, located.homography, plate, centres, options);
  if (first.assigned.size() >= 6) {
    const cv::Mat refined = RefitHomography(first, located.candidates, centres);
    if (!refined.empty()) located.homography = refined;
  }
  return AssignMarks(located.candidates, located.homography, plate, centres, options);
}

// The identified marks (by id) and the rejected candidates into the result; found when enough
// marks were identified.
void ReportMarks(const LocatedPlate& located, const Identification& identification,
                 const CirclePlate& plate, const PlateDetectionOptions& options,
                 PlateDetection& result) {
  const std::vector<DetectedMark>& candidates = located.candidates;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!identification.reasons[i].empty()) {
      result.rejected.push_back(
          {candidates[i].ellipse_centre_px, "blob at " + Position(candidates[i].ellipse_centre_px) +
                                                " " + identification.reasons[i]});
    }
  }
  for (const auto& [id, i] : identification.assigned) result.marks.push_back(candidates[i]);
  if (static_cast<int>(result.marks.size()) < options.min_marks) {
    result.message = "plate " + std::string(result.partial ? "partly visible" : "frame found") +
                     ", but only " + std::to_string(result.marks.size()) + " of " +
                     std::to_string(plate.MarkCount()) + " marks were identified (need " +
                     std::to_string(options.min_marks) + "); see the rejected candidates";
    result.marks.clear();
    return;
  }
  result.found = true;
  result.message = "plate found: " + std::to_string(result.marks.size()) + " of " +
                   std::to_string(plate.MarkCount()) + " marks" +
                   (result.partial ? " (partly outside the image; identified from the visible "
                                     "frame and orientation triangle)"
                                   : "");
}

}  // namespace

PlateDetection DetectCirclePlate(const Image8& image, const CirclePlate& plate,
                                 const PlateDetectionOptions& options) {
  PlateDetection result;
  ThrowIfProblems("plate description", plate.Validate());
  ThrowIfProblems("plate detection options", options.Validate());
  if (image.width < 16 || image.height < 16 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height) {
    result.message = "the image is empty or its size does not match its pixel buffer";
    return result;
  }
  const cv::Mat dark = DarkMask(image);
  const ContourTree tree = TraceContours(dark);
  const FrameCandidate frame = FindFrame(tree, options);
  std::optional<LocatedPlate> located =
      frame.frame >= 0 && frame.blob_count >= options.min_marks
          ? LocateByFrame(image, tree, frame, plate, options, result)
          : LocateByLattice(image, tree, dark, plate, options, result);
  if (!located) return result;
  const Identification identification = IdentifyMarks(*located, plate, options);
  ReportMarks(*located, identification, plate, options, result);
  return result;
}

void CorrectMarkCentres(PlateDetection& detection, const CirclePlate& plate,
                        const CameraModel& camera, const Pose& camera_from_plate) {
  const std::vector<Eigen::Vector3d> centres = plate.MarkCentres();
  const double radius = plate.mark_diameter_m / 2.0;
  constexpr int kRimSamples = 72;
  for (DetectedMark& mark : detection.marks) {
    const Eigen::Vector3d& c = centres.at(mark.id);
    const auto centre_image = camera.Project(camera_from_plate * c);
    if (!centre_image) continue;
    std::vector<Eigen::Vector2d> rim;
    for (int k = 0; k < kRimSamples; ++k) {
      const double a = 2.0 * kPi * k / kRimSamples;
      const auto q = camera.Project(camera_from_plate *
                                    (c + radius * Eigen::Vector3d(std::cos(a), std::sin(a), 0)));
      if (q) rim.push_back(*q);
    }
    const auto ellipse = FitEllipse(rim);
    if (!ellipse || rim.size() < kRimSamples) continue;
    const Eigen::Vector2d bias = ellipse->centre - *centre_image;
    mark.centre_px = mark.ellipse_centre_px - bias;
    mark.perspective_corrected = true;
  }
}

}  // namespace waymark::calibration
