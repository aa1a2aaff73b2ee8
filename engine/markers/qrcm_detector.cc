// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/qrcm_detector.h"

#include <zbar.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/markers/dark_regions.h"
#include "engine/pattern/qrcm_marker.h"

namespace waymark::markers {
namespace {

double Area(const std::vector<Eigen::Vector2d>& v) {
  double a = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Eigen::Vector2d& p = v[i];
    const Eigen::Vector2d& q = v[(i + 1) % v.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

// Sutherland–Hodgman: `subject` (any simple polygon) clipped by the convex `clip` (counter-
// clockwise in its own axes, i.e. positive Area()). The area of the result is exact.
std::vector<Eigen::Vector2d> Clip(std::vector<Eigen::Vector2d> subject,
                                  const std::vector<Eigen::Vector2d>& clip) {
  for (std::size_t e = 0; e < clip.size() && !subject.empty(); ++e) {
    const Eigen::Vector2d a = clip[e];
    const Eigen::Vector2d b = clip[(e + 1) % clip.size()];
    const auto inside = [&](const Eigen::Vector2d& p) {
      // Tolerant, so that subject edges lying on a clip edge stay inside (no 0/0 crossings).
      const double cross = (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
      return cross >= -1e-9 * ((b - a).norm() * (p - a).norm() + 1.0);
    };
    const auto cross_point = [&](const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
      const Eigen::Vector2d d = q - p;
      const Eigen::Vector2d n(-(b.y() - a.y()), b.x() - a.x());
      const double denominator = n.dot(d);
      if (std::abs(denominator) < 1e-15) return p;
      const double t = std::clamp(n.dot(a - p) / denominator, 0.0, 1.0);
      return Eigen::Vector2d(p + t * d);
    };
    std::vector<Eigen::Vector2d> out;
    for (std::size_t i = 0; i < subject.size(); ++i) {
      const Eigen::Vector2d& p = subject[i];
      const Eigen::Vector2d& q = subject[(i + 1) % subject.size()];
      const bool pin = inside(p);
      const bool qin = inside(q);
      if (pin) out.push_back(p);
      if (pin != qin) out.push_back(cross_point(p, q));
    }
    subject = std::move(out);
  }
  return subject;
}

std::optional<Eigen::Vector2d> DiagonalIntersection(const std::vector<Eigen::Vector2d>& q) {
  // Lines q0-q2 and q1-q3.
  const Eigen::Vector2d d1 = q[2] - q[0];
  const Eigen::Vector2d d2 = q[3] - q[1];
  Eigen::Matrix2d m;
  m.col(0) = d1;
  m.col(1) = -d2;
  if (std::abs(m.determinant()) < 1e-12) return std::nullopt;
  const Eigen::Vector2d st = m.inverse() * (q[1] - q[0]);
  return Eigen::Vector2d(q[0] + st.x() * d1);
}

// Text of the one QR code in an 8-bit image (ZBar); empty when none or more than one is read.
std::string DecodeQr(const cv::Mat& gray) {
  zbar::zbar_image_scanner_t* scanner = zbar::zbar_image_scanner_create();
  zbar::zbar_image_scanner_set_config(scanner, zbar::ZBAR_NONE, zbar::ZBAR_CFG_ENABLE, 0);
  zbar::zbar_image_scanner_set_config(scanner, zbar::ZBAR_QRCODE, zbar::ZBAR_CFG_ENABLE, 1);
  zbar::zbar_image_t* image = zbar::zbar_image_create();
  zbar::zbar_image_set_format(image, zbar_fourcc('Y', '8', '0', '0'));
  zbar::zbar_image_set_size(image, static_cast<unsigned>(gray.cols),
                            static_cast<unsigned>(gray.rows));
  const cv::Mat continuous = gray.isContinuous() ? gray : gray.clone();
  zbar::zbar_image_set_data(image, continuous.data, continuous.total(), nullptr);
  std::string text;
  int count = 0;
  if (zbar::zbar_scan_image(scanner, image) > 0) {
    for (const zbar::zbar_symbol_t* s = zbar::zbar_image_first_symbol(image); s != nullptr;
         s = zbar::zbar_symbol_next(s)) {
      if (zbar::zbar_symbol_get_type(s) != zbar::ZBAR_QRCODE) continue;
      text = zbar::zbar_symbol_get_data(s);
      ++count;
    }
  }
  zbar::zbar_image_destroy(image);
  zbar::zbar_image_scanner_destroy(scanner);
  return count == 1 ? text : std::string();
}

// Centre of a light tile from its hole contour (raw pixels): four lines fitted to the
// undistorted side points, moved half a pixel inwards (the contour runs on the dark boundary
// pixels), their corners, and the intersection of the diagonals (the projective centre).
std::optional<Eigen::Vector2d> TileCentre(const std::vector<cv::Point>& hole, const Image8& image,
                                          const CameraModel& camera) {
  std::vector<cv::Point> approx;
  cv::approxPolyDP(hole, approx, 0.04 * cv::arcLength(hole, true), true);
  if (approx.size() != 4 || !cv::isContourConvex(approx)) return std::nullopt;
  const double fx = camera.intrinsics().fx;
  std::vector<std::size_t> vertex;
  for (const cv::Point& v : approx) {
    vertex.push_back(
        static_cast<std::size_t>(std::find(hole.begin(), hole.end(), v) - hole.begin()));
  }
  const std::size_t n = hole.size();
  std::vector<std::pair<Eigen::Vector2d, double>> lines;  // unit normal, offset
  Eigen::Vector2d mean_all = Eigen::Vector2d::Zero();
  std::vector<std::vector<Eigen::Vector2d>> sides(4);
  for (int s = 0; s < 4; ++s) {
    const std::size_t a = vertex[static_cast<std::size_t>(s)];
    const std::size_t b = vertex[static_cast<std::size_t>((s + 1) % 4)];
    const std::size_t length = (b + n - a) % n;
    const std::size_t skip = std::max<std::size_t>(1, length / 8);
    for (std::size_t k = skip; k + skip < length; ++k) {
      const cv::Point& c = hole[(a + k) % n];
      const auto u = camera.UndistortPixel(Eigen::Vector2d(c.x, c.y));
      if (u) sides[static_cast<std::size_t>(s)].push_back(*u * fx);
    }
    if (sides[static_cast<std::size_t>(s)].size() < 3) return std::nullopt;
    for (const auto& p : sides[static_cast<std::size_t>(s)]) mean_all += p;
  }
  std::size_t total = 0;
  for (const auto& side : sides) total += side.size();
  mean_all /= static_cast<double>(total);
  for (const auto& side : sides) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : side) mean += p;
    mean /= static_cast<double>(side.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& p : side) cov += (p - mean) * (p - mean).transpose();
    const Eigen::Vector2d normal =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvectors().col(0);
    double offset = normal.dot(mean);
    offset += normal.dot(mean_all) > offset ? 0.5 : -0.5;  // half a pixel towards the inside
    // The threshold contour is biased by the local window mean (the border and the gaps between
    // tiles differ): the edge is re-located on the raw image at the half-way crossing between
    // the dark and light levels of profiles across it, and the line refitted.
    std::vector<Eigen::Vector2d> edge;
    for (const auto& p0 : side) {
      const Eigen::Vector2d foot = p0 - (normal.dot(p0) - offset) * normal;
      double profile[13];
      for (int k = 0; k < 13; ++k) {
        const Eigen::Vector2d q = foot + (k - 6) * 0.5 * normal;
        const Eigen::Vector2d raw = camera.PixelFromNormalized(camera.Distort(q / fx));
        if (raw.x() < 1 || raw.y() < 1 || raw.x() > camera.width() - 2 ||
            raw.y() > camera.height() - 2) {
          profile[0] = -1;
          break;
        }
        const int x0 = static_cast<int>(raw.x());
        const int y0 = static_cast<int>(raw.y());
        const double ax = raw.x() - x0;
        const double ay = raw.y() - y0;
        profile[k] = (1 - ay) * ((1 - ax) * image.at(x0, y0) + ax * image.at(x0 + 1, y0)) +
                     ay * ((1 - ax) * image.at(x0, y0 + 1) + ax * image.at(x0 + 1, y0 + 1));
      }
      if (profile[0] < 0) continue;
      const double lo = std::min(profile[0], profile[12]);
      const double hi = std::max(profile[0], profile[12]);
      if (hi - lo < 20.0) continue;
      const double half = 0.5 * (lo + hi);
      // The crossing nearest the profile's middle.
      double best = 1e9;
      for (int k = 0; k < 12; ++k) {
        if ((profile[k] - half) * (profile[k + 1] - half) > 0 || profile[k] == profile[k + 1])
          continue;
        const double t = k + (half - profile[k]) / (profile[k + 1] - profile[k]);
        if (std::abs(t - 6.0) < std::abs(best - 6.0)) best = t;
      }
      if (best > 100) continue;
      edge.push_back(foot + (best - 6.0) * 0.5 * normal);
    }
    if (edge.size() >= 3) {
      Eigen::Vector2d m2 = Eigen::Vector2d::Zero();
      for (const auto& p : edge) m2 += p;
      m2 /= static_cast<double>(edge.size());
      Eigen::Matrix2d c2 = Eigen::Matrix2d::Zero();
      for (const auto& p : edge) c2 += (p - m2) * (p - m2).transpose();
      const Eigen::Vector2d n2 =
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(c2).eigenvectors().col(0);
      lines.emplace_back(n2, n2.dot(m2));
    } else {
      lines.emplace_back(normal, offset);
    }
  }
  std::vector<Eigen::Vector2d> corners;
  for (int s = 0; s < 4; ++s) {
    const auto& l1 = lines[static_cast<std::size_t>((s + 3) % 4)];
    const auto& l2 = lines[static_cast<std::size_t>(s)];
    Eigen::Matrix2d m;
    m.row(0) = l1.first.transpose();
    m.row(1) = l2.first.transpose();
    if (std::abs(m.determinant()) < 1e-6) return std::nullopt;
    corners.push_back(m.inverse() * Eigen::Vector2d(l1.second, l2.second));
  }
  const auto centre = DiagonalIntersection(corners);
  if (!centre) return std::nullopt;
  return camera.PixelFromNormalized(camera.Distort(*centre / fx));
}

}  // namespace

double Rectangularity(const std::vector<Eigen::Vector2d>& outline) {
  if (outline.size() < 3) return 0.0;
  std::vector<Eigen::Vector2d> region = outline;
  double a1 = Area(region);
  if (a1 < 0.0) {
    std::reverse(region.begin(), region.end());
    a1 = -a1;
  }
  if (a1 <= 0.0) return 0.0;
  // Polygon moments (Green's theorem): centroid and central second moments.
  double cx = 0.0, cy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < region.size(); ++i) {
    const Eigen::Vector2d& p = region[i];
    const Eigen::Vector2d& q = region[(i + 1) % region.size()];
    const double c = p.x() * q.y() - q.x() * p.y();
    cx += (p.x() + q.x()) * c;
    cy += (p.y() + q.y()) * c;
    sxx += (p.x() * p.x() + p.x() * q.x() + q.x() * q.x()) * c;
    syy += (p.y() * p.y() + p.y() * q.y() + q.y() * q.y()) * c;
    sxy += (p.x() * q.y() + 2 * p.x() * p.y() + 2 * q.x() * q.y() + q.x() * p.y()) * c;
  }
  cx /= 6.0 * a1;
  cy /= 6.0 * a1;
  const double mu20 = sxx / 12.0 / a1 - cx * cx;
  const double mu02 = syy / 12.0 / a1 - cy * cy;
  const double mu11 = sxy / 24.0 / a1 - cx * cy;
  Eigen::Matrix2d inertia;
  inertia << mu20, mu11, mu11, mu02;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(inertia);
  if (!(eig.eigenvalues()(0) > 0.0)) return 0.0;
  // Eq. 71: a rectangle of side a has the normalized second moment a²/12 along it.
  const double half_a = 0.5 * std::sqrt(12.0 * eig.eigenvalues()(1));
  const double half_b = 0.5 * std::sqrt(12.0 * eig.eigenvalues()(0));
  const Eigen::Vector2d c(cx, cy);
  const double a3 = 4.0 * half_a * half_b;
  const auto rd_at = [&](const Eigen::Vector2d& u) {
    const Eigen::Vector2d v(-u.y(), u.x());
    const std::vector<Eigen::Vector2d> rect = {
        c - half_a * u - half_b * v, c + half_a * u - half_b * v, c + half_a * u + half_b * v,
        c - half_a * u + half_b * v};
    const double a2 = std::abs(Area(Clip(region, rect)));
    return 1.0 - ((a1 - a2) + (a3 - a2)) / a3;  // Eq. 72
  };
  double best = rd_at(eig.eigenvectors().col(1));
  // The second moments of a square are isotropic and give no orientation (Eq. 71's θ is then
  // arbitrary): other orientations are tried in 1° steps as well, the best R_D counts.
  for (int deg = 0; deg < 180; ++deg) {
    const double angle = deg * kPi / 180.0;
    best = std::max(best, rd_at(Eigen::Vector2d(std::cos(angle), std::sin(angle))));
  }
  return best;
}

std::vector<std::string> QrcmDetectorOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(marker_size_mm > 0.0, "marker_size_mm", marker_size_mm, "must be > 0");
  for (const int id : ids)
    check(id >= 0 && id <= pattern::kQrcmMaxId, "ids", id, "must be in [0, 99999]");
  check(min_area_px >= 100.0, "min_area_px", min_area_px, "must be >= 100");
  check(max_area_fraction > 0.0 && max_area_fraction <= 1.0, "max_area_fraction", max_area_fraction,
        "must be in (0, 1]");
  check(min_convexity > 0.0 && min_convexity <= 1.0, "min_convexity", min_convexity,
        "must be in (0, 1]");
  check(min_rectangularity > 0.0 && min_rectangularity <= 1.0, "min_rectangularity",
        min_rectangularity, "must be in (0, 1]");
  check(threshold_window_px == 0 || (threshold_window_px >= 3 && threshold_window_px % 2 == 1),
        "threshold_window_px", threshold_window_px, "must be 0 or odd and >= 3");
  check(threshold_offset_dn >= 0.0, "threshold_offset_dn", threshold_offset_dn, "must be >= 0");
  return problems;
}

QrcmDetector::QrcmDetector(QrcmDetectorOptions options) : options_(std::move(options)) {
  ThrowIfProblems("QrcmDetectorOptions", options_.Validate());
}

MarkerLayout QrcmDetector::Layout(int id) const {
  MarkerLayout l;
  l.type = MarkerType::kQrcm;
  l.id = id;
  l.size_m = MFromMm(options_.marker_size_mm);
  const double a = pattern::kQrcmCornerOffsetFraction * l.size_m;
  l.points = {{"ref", {-a, -a}},
              {"x_axis", {a, -a}},
              {"y_axis", {-a, a}},
              {"diag", {a, a}},
              {"code", {0.0, 0.0}}};
  return l;
}

ImageDetections QrcmDetector::Detect(const Image8& image, const CameraModel& camera) const {
  const detail::DarkRegions regions = detail::FindDarkRegions(
      image, camera, "QrcmDetector", options_.threshold_window_px, options_.threshold_offset_dn);
  const cv::Mat& gray = regions.gray;
  const std::vector<std::vector<cv::Point>>& contours = regions.contours;
  const std::vector<cv::Vec4i>& hierarchy = regions.hierarchy;
  ImageDetections out;
  const double max_area = options_.max_area_fraction * image.width * image.height;
  std::map<int, Detection2d> by_id;

  for (std::size_t ci = 0; ci < contours.size(); ++ci) {
    if (hierarchy[ci][3] != -1) continue;
    const std::vector<cv::Point>& contour = contours[ci];
    const double a1 = cv::contourArea(contour);
    if (a1 < options_.min_area_px) continue;  // Eq. 26 lower bound: too small to be reported
    std::vector<Eigen::Vector2d> outline;
    for (const cv::Point& p : contour) outline.emplace_back(p.x, p.y);
    const cv::Rect box = cv::boundingRect(contour);
    const Eigen::Vector2d centre(box.x + box.width / 2.0, box.y + box.height / 2.0);
    const auto reject = [&](std::string reason) {
      out.rejected.push_back({centre, outline, std::move(reason)});
    };
    if (a1 > max_area) {
      reject("area " + Fixed(a1, 0) + " px² above " + Fixed(max_area, 0));
      continue;
    }
    std::vector<cv::Point> hull;
    cv::convexHull(contour, hull);
    const double convexity = a1 / std::max(1.0, cv::contourArea(hull));  // Eq. 70
    if (convexity < options_.min_convexity) {
      reject("convexity " + Fixed(convexity, 2) + " below " + Fixed(options_.min_convexity, 2));
      continue;
    }
    const double rectangularity = Rectangularity(outline);  // Eq. 72
    if (rectangularity < options_.min_rectangularity) {
      reject("rectangularity " + Fixed(rectangularity, 2) + " below " +
             Fixed(options_.min_rectangularity, 2));
      continue;
    }
    // The QR codes sit on the light tiles, the holes of the dark square. Each tile is decoded on
    // its own (raw image, cropped): the surroundings outside the tile are set to paper white and
    // a white border is added, so the symbol has a full quiet zone; small symbols are upsampled.
    std::map<std::string, std::vector<Eigen::Vector2d>> decoded;
    std::vector<std::string> unknown;
    for (int child = hierarchy[ci][2]; child >= 0;
         child = hierarchy[static_cast<std::size_t>(child)][0]) {
      const std::vector<cv::Point>& hole = contours[static_cast<std::size_t>(child)];
      if (cv::contourArea(hole) < 0.02 * a1) continue;
      const cv::Rect hole_box = cv::boundingRect(hole) & cv::Rect(0, 0, image.width, image.height);
      if (hole_box.width < 8 || hole_box.height < 8) continue;
      cv::Mat tile = gray(hole_box).clone();
      cv::Mat mask = cv::Mat::zeros(hole_box.size(), CV_8UC1);
      cv::drawContours(mask, contours, child, cv::Scalar(255), cv::FILLED, cv::LINE_8,
                       cv::noArray(), 0, cv::Point(-hole_box.x, -hole_box.y));
      // The hole's contour runs on the dark square's boundary pixels: keep only the inside.
      cv::erode(mask, mask, cv::Mat(), cv::Point(-1, -1), 1);
      // Paper white: the 90th percentile of the tile (most of a QR tile is light quiet zone).
      std::vector<std::uint8_t> values;
      for (int y = 0; y < tile.rows; ++y) {
        for (int x = 0; x < tile.cols; ++x) {
          if (mask.at<std::uint8_t>(y, x)) values.push_back(tile.at<std::uint8_t>(y, x));
        }
      }
      if (values.size() < 16) continue;
      std::nth_element(values.begin(),
                       values.begin() + static_cast<std::ptrdiff_t>(values.size() * 9 / 10),
                       values.end());
      const double paper = values[values.size() * 9 / 10];
      tile.setTo(cv::Scalar(paper), ~mask);
      const double scale = hole_box.width < 120 ? 3.0 : 1.0;
      cv::Mat big;
      cv::resize(tile, big, cv::Size(), scale, scale, cv::INTER_CUBIC);
      const int border = static_cast<int>(big.cols / 4);
      cv::copyMakeBorder(big, big, border, border, border, border, cv::BORDER_CONSTANT,
                         cv::Scalar(paper));
      const std::string text = DecodeQr(big);
      if (text.empty()) continue;
      const auto tile_centre = TileCentre(hole, image, camera);
      if (!tile_centre) continue;
      const std::vector<Eigen::Vector2d> quad = {*tile_centre};
      if (decoded.count(text)) {
        unknown.push_back(text + " (twice)");
        continue;
      }
      decoded[text] = quad;
    }
    int id = -1;
    std::string id_text;
    for (const auto& [text, quad] : decoded) {
      if (text.rfind("WM:ID:", 0) == 0) {
        id_text = text;
        if (const auto parsed = pattern::ParseQrcmIdText(text)) id = *parsed;
      }
    }
    if (id_text.empty()) {
      std::string found;
      for (const auto& [text, quad] : decoded) found += (found.empty() ? "" : ", ") + text;
      reject("CodeX unreadable (" + std::to_string(decoded.size()) + " codes decoded" +
             (found.empty() ? "" : ": " + found) + ")");
      continue;
    }
    if (id < 0) {
      reject("CodeX text '" + id_text + "' is not a marker id");
      continue;
    }
    if (!options_.ids.empty() &&
        std::find(options_.ids.begin(), options_.ids.end(), id) == options_.ids.end()) {
      reject("id " + std::to_string(id) + " not among the expected ids");
      continue;
    }
    const char* names[5] = {pattern::kQrcmRefText, pattern::kQrcmXAxisText, pattern::kQrcmYAxisText,
                            pattern::kQrcmDiagText, nullptr};
    Detection2d d;
    d.type = MarkerType::kQrcm;
    d.id = id;
    int located = 0;
    for (int k = 0; k < 5; ++k) {
      const std::string key = names[k] ? std::string(names[k]) : id_text;
      const auto it = decoded.find(key);
      if (it == decoded.end()) {
        d.points_px.emplace_back(std::nullopt);
        continue;
      }
      const std::optional<Eigen::Vector2d> c = it->second.front();
      d.points_px.emplace_back(*c);
      ++located;
    }
    const std::size_t stride = std::max<std::size_t>(1, outline.size() / 64);
    for (std::size_t k = 0; k < outline.size(); k += stride) d.outline_px.push_back(outline[k]);
    d.confidence = located / 5.0;
    const auto existing = by_id.find(id);
    if (existing != by_id.end()) {
      reject("duplicate id " + std::to_string(id));
      if (existing->second.confidence >= d.confidence) continue;
    }
    by_id[id] = std::move(d);
  }
  for (auto& [id, d] : by_id) out.markers.push_back(std::move(d));
  return out;
}

}  // namespace waymark::markers
