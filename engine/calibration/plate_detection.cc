// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/plate_detection.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark {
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
      const double v = Bilinear(image, blob.centroid.x() + t * u.x(), blob.centroid.y() + t * u.y());
      if (v >= 0.0) inside = std::min(inside, v);
    }
    for (const double t : {1.6 * r, 1.75 * r, 1.9 * r}) {
      const double v = Bilinear(image, blob.centroid.x() + t * u.x(), blob.centroid.y() + t * u.y());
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
      const double v = Bilinear(image, blob.centroid.x() + t * u.x(), blob.centroid.y() + t * u.y());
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
  if (min_marks < 4) problems.push_back("min_marks = " + std::to_string(min_marks) + ": must be >= 4");
  if (!(min_circularity > 0.0 && min_circularity <= 1.0)) {
    problems.push_back("min_circularity = " + std::to_string(min_circularity) + ": must be in (0, 1]");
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
  const Eigen::Vector2d major = (axis0 >= axis1 ? qs.eigenvectors().col(0) : qs.eigenvectors().col(1));
  ellipse.angle_rad = std::atan2(major.y(), major.x());
  // Sampson distance as the geometric residual.
  double sum2 = 0.0;
  for (const auto& p : points) {
    const Eigen::Vector2d r = (p - mean) / scale;
    const double value = a * r.x() * r.x() + b * r.x() * r.y() + c * r.y() * r.y() + d * r.x() +
                         e * r.y() + f;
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

PlateDetection DetectCirclePlate(const Image8& image, const CirclePlate& plate,
                                 const PlateDetectionOptions& options) {
  PlateDetection result;
  if (const auto problems = plate.Validate(); !problems.empty()) {
    ThrowInvalidArgument("plate description: " + problems.front());
  }
  if (const auto problems = options.Validate(); !problems.empty()) {
    ThrowInvalidArgument("plate detection options: " + problems.front());
  }
  if (image.width < 16 || image.height < 16 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height) {
    result.message = "the image is empty or its size does not match its pixel buffer";
    return result;
  }
  const cv::Mat grey(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()));
  cv::Mat dark;
  const int block = std::max(31, (std::min(image.width, image.height) / 12) | 1);
  cv::adaptiveThreshold(grey, dark, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV, block, 12);
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(dark, contours, hierarchy, cv::RETR_TREE, cv::CHAIN_APPROX_NONE);

  // The frame: a dark convex quadrilateral whose hole holds the most blobs.
  int best_frame = -1;
  int best_hole = -1;
  int best_count = 0;
  std::array<Eigen::Vector2d, 4> corners{};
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
      if (count > best_count) {
        best_count = count;
        best_frame = static_cast<int>(i);
        best_hole = hole;
        for (int k = 0; k < 4; ++k) corners[k] = Eigen::Vector2d(approx[k].x, approx[k].y);
      }
    }
  }
  if (best_frame < 0 || best_count < options.min_marks) {
    result.message = best_frame < 0
                         ? "plate not found: no dark square frame with marks inside it. Make "
                           "sure the whole plate, including its frame, is in the image."
                         : "plate not found: the frame holds only " + std::to_string(best_count) +
                               " dark blobs (need " + std::to_string(options.min_marks) + ")";
    return result;
  }

  // Orientation: the triangle pushes the hole away from the outer corner P0.
  const std::vector<cv::Point>& hole = contours[best_hole];
  std::array<double, 4> gap{};
  for (int k = 0; k < 4; ++k) {
    double nearest = 1e300;
    for (const cv::Point& p : hole) nearest = std::min(nearest, (Eigen::Vector2d(p.x, p.y) - corners[k]).norm());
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
  result.frame_corners_px = ordered;

  // Blobs inside the hole: filter, fit, identify.
  std::vector<DetectedMark> candidates;
  std::vector<Eigen::Vector2d> candidate_positions;
  for (int child = hierarchy[best_hole][2]; child >= 0; child = hierarchy[child][0]) {
    const std::vector<cv::Point>& c = contours[child];
    const cv::Moments m = cv::moments(c);
    if (m.m00 <= 0.0) continue;
    Blob blob;
    blob.centroid = Eigen::Vector2d(m.m10 / m.m00, m.m01 / m.m00);
    blob.area = m.m00;
    const double perimeter = cv::arcLength(c, true);
    blob.circularity = perimeter > 0.0 ? 4.0 * kPi * blob.area / (perimeter * perimeter) : 0.0;
    if (blob.area < options.min_mark_area_px) {
      result.rejected.push_back({blob.centroid, "blob of " + std::to_string(static_cast<int>(blob.area)) +
                                                    " px is smaller than a mark (noise or dirt)"});
      continue;
    }
    if (blob.circularity < options.min_circularity) {
      std::ostringstream reason;
      reason.precision(2);
      reason << "not round enough to be a mark (circularity " << blob.circularity << ", need "
             << options.min_circularity << ")";
      result.rejected.push_back({blob.centroid, reason.str()});
      continue;
    }
    const std::vector<Eigen::Vector2d> rim = RimPoints(image, blob, options.rays);
    if (static_cast<int>(rim.size()) < options.rays / 2) {
      result.rejected.push_back({blob.centroid, "edge found on only " + std::to_string(rim.size()) +
                                                    " of " + std::to_string(options.rays) +
                                                    " rays (low contrast or touching another shape)"});
      continue;
    }
    const auto ellipse = FitEllipse(rim);
    if (!ellipse || ellipse->rms > options.max_ellipse_rms_px) {
      std::ostringstream reason;
      reason.precision(3);
      reason << "edge is not an ellipse";
      if (ellipse) reason << " (fit RMS " << ellipse->rms << " px, allowed " << options.max_ellipse_rms_px << ")";
      result.rejected.push_back({blob.centroid, reason.str()});
      continue;
    }
    DetectedMark mark;
    mark.ellipse_centre_px = ellipse->centre;
    mark.centre_px = ellipse->centre;
    mark.semi_major_px = ellipse->semi_major;
    mark.semi_minor_px = ellipse->semi_minor;
    mark.angle_rad = ellipse->angle_rad;
    mark.edge_points = static_cast<int>(rim.size());
    mark.ellipse_rms_px = ellipse->rms;
    candidates.push_back(mark);
  }

  const std::vector<Eigen::Vector3d> centres = plate.MarkCentres();
  const auto measurement = plate.MeasurementPoints();
  std::vector<cv::Point2d> plate_xy;
  std::vector<cv::Point2d> image_xy;
  for (int k = 0; k < 4; ++k) {
    plate_xy.emplace_back(measurement[k].x(), measurement[k].y());
    image_xy.emplace_back(ordered[k].x(), ordered[k].y());
  }
  cv::Mat homography = cv::findHomography(plate_xy, image_xy, 0);
  if (homography.empty()) {
    result.message = "plate not found: its frame corners are degenerate";
    return result;
  }
  std::map<int, std::size_t> assigned;  // mark id -> candidate
  std::vector<std::string> reasons(candidates.size());
  for (int pass = 0; pass < 2; ++pass) {
    assigned.clear();
    std::fill(reasons.begin(), reasons.end(), std::string());
    const cv::Mat inverse = homography.inv();
    std::vector<double> errors(candidates.size(), 1e300);
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const Eigen::Vector2d xy = Apply(inverse, candidates[i].ellipse_centre_px);
      const int col = static_cast<int>(std::lround(xy.x() / plate.pitch_m + (plate.cols - 1) / 2.0));
      const int row = static_cast<int>(std::lround(xy.y() / plate.pitch_m + (plate.rows - 1) / 2.0));
      if (col < 0 || row < 0 || col >= plate.cols || row >= plate.rows) {
        reasons[i] = "lies inside the frame but outside the mark grid";
        continue;
      }
      const int id = row * plate.cols + col;
      errors[i] = (xy - centres[id].head<2>()).norm() / plate.pitch_m;
      if (errors[i] > options.max_identification_error) {
        std::ostringstream reason;
        reason.precision(2);
        reason << "is " << errors[i] << " pitches from the nearest mark position (allowed "
               << options.max_identification_error << ")";
        reasons[i] = reason.str();
        continue;
      }
      candidates[i].id = id;
      const auto existing = assigned.find(id);
      if (existing == assigned.end()) {
        assigned[id] = i;
      } else if (errors[i] < errors[existing->second]) {
        reasons[existing->second] = "a closer blob was taken as mark " + std::to_string(id);
        existing->second = i;
      } else {
        reasons[i] = "a closer blob was taken as mark " + std::to_string(id);
      }
    }
    if (pass == 0 && assigned.size() >= 6) {
      std::vector<cv::Point2d> from;
      std::vector<cv::Point2d> to;
      for (const auto& [id, i] : assigned) {
        from.emplace_back(centres[id].x(), centres[id].y());
        to.emplace_back(candidates[i].ellipse_centre_px.x(), candidates[i].ellipse_centre_px.y());
      }
      const cv::Mat refined = cv::findHomography(from, to, 0);
      if (!refined.empty()) homography = refined;
    }
  }
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!reasons[i].empty()) {
      result.rejected.push_back({candidates[i].ellipse_centre_px, "blob at " +
                                 Position(candidates[i].ellipse_centre_px) + " " + reasons[i]});
    }
  }
  for (const auto& [id, i] : assigned) result.marks.push_back(candidates[i]);
  if (static_cast<int>(result.marks.size()) < options.min_marks) {
    result.message = "plate frame found, but only " + std::to_string(result.marks.size()) + " of " +
                     std::to_string(plate.MarkCount()) + " marks were identified (need " +
                     std::to_string(options.min_marks) + "); see the rejected candidates";
    result.marks.clear();
    return result;
  }
  result.found = true;
  result.message = "plate found: " + std::to_string(result.marks.size()) + " of " +
                   std::to_string(plate.MarkCount()) + " marks";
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
      const auto q = camera.Project(camera_from_plate * (c + radius * Eigen::Vector3d(std::cos(a), std::sin(a), 0)));
      if (q) rim.push_back(*q);
    }
    const auto ellipse = FitEllipse(rim);
    if (!ellipse || rim.size() < kRimSamples) continue;
    const Eigen::Vector2d bias = ellipse->centre - *centre_image;
    mark.centre_px = mark.ellipse_centre_px - bias;
    mark.perspective_corrected = true;
  }
}

}  // namespace waymark
