// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/fpm_detector.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/pattern/fpm_pattern.h"

namespace waymark::markers {
namespace {

using G = pattern::FpmGeometry;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Bilinear grey value at a raw pixel position (pixel centres at integers); NaN outside.
double Sample(const Image8& image, double x, double y) {
  if (!(x >= 0.0 && y >= 0.0 && x <= image.width - 1.0 && y <= image.height - 1.0)) return kNaN;
  const int x0 = std::min(static_cast<int>(x), image.width - 2);
  const int y0 = std::min(static_cast<int>(y), image.height - 2);
  const double fx = x - x0;
  const double fy = y - y0;
  const std::uint8_t* row0 = image.pixels.data() + static_cast<std::size_t>(y0) * image.width;
  const std::uint8_t* row1 = row0 + image.width;
  const double top = row0[x0] + fx * (row0[x0 + 1] - row0[x0]);
  const double bottom = row1[x0] + fx * (row1[x0 + 1] - row1[x0]);
  return top + fy * (bottom - top);
}

// A light region of the downsampled image that passed area and circularity (Eq. 74).
struct Candidate {
  Eigen::Vector2d centroid_px;  // full resolution
  double a_px = 0.0;            // semi-axes of the moment ellipse, full resolution
  double b_px = 0.0;
  double angle_rad = 0.0;  // major axis direction
  double circularity = 0.0;
  std::vector<Eigen::Vector2d> outline_px;
};

// The rim ellipse of a sub-marker: x(s, t) = centre(s) + s (a cos t cos phi - b sin t sin phi,
// a cos t sin phi + b sin t cos phi) (Eq. 77 scaled by s). The image of a concentric circle of
// relative radius s is centred between the saddle (s = 0) and the rim ellipse's centre (s = 1),
// offset with s^2 under perspective.
struct RimEllipse {
  Eigen::Vector2d centre;  // rim ellipse centre
  Eigen::Vector2d saddle;  // image of the sub-marker centre
  double a = 0.0;
  double b = 0.0;
  double phi = 0.0;

  // Image point of pattern angle theta' (counter-clockwise on the sheet, up to the reading
  // offset) at relative radius s. The image's y axis points down, so t = -theta'.
  Eigen::Vector2d At(double s, double theta) const {
    const double t = -theta;
    const double c = std::cos(t), sn = std::sin(t);
    const double cp = std::cos(phi), sp = std::sin(phi);
    const Eigen::Vector2d base = saddle + s * s * (centre - saddle);
    return base + s * Eigen::Vector2d(a * c * cp - b * sn * sp, a * c * sp + b * sn * cp);
  }
  // The linear part of the affine map from the pattern (units of the disc radius, reading offset
  // alpha) to the image.
  Eigen::Matrix2d Affine(double alpha) const {
    Eigen::Matrix2d m;
    m << a * std::cos(phi), -b * std::sin(phi), a * std::sin(phi), b * std::cos(phi);
    const Eigen::Matrix2d flip = Eigen::Vector2d(1.0, -1.0).asDiagonal();
    Eigen::Matrix2d rot;
    rot << std::cos(alpha), -std::sin(alpha), std::sin(alpha), std::cos(alpha);
    return m * flip * rot;
  }
};

// Gaussian and its first two derivatives at u.
struct Gauss {
  double sigma;
  double g(double u) const {
    return std::exp(-0.5 * u * u / (sigma * sigma)) / (std::sqrt(2.0 * kPi) * sigma);
  }
  double g1(double u) const { return -u / (sigma * sigma) * g(u); }
  double g2(double u) const { return (u * u / (sigma * sigma) - 1.0) / (sigma * sigma) * g(u); }
};

struct Derivatives {
  double l = 0, lx = 0, ly = 0, lxx = 0, lxy = 0, lyy = 0;
};

// Gaussian-derivative responses of the image at a continuous position (the quadratic
// polynomial of Eq. 75 around q): L_* (q) = sum_i I(i) G_*(q - i).
std::optional<Derivatives> DerivativesAt(const Image8& image, const Eigen::Vector2d& q,
                                         const Gauss& gauss) {
  const int r = static_cast<int>(std::ceil(3.5 * gauss.sigma));
  const int x0 = static_cast<int>(std::floor(q.x())) - r;
  const int y0 = static_cast<int>(std::floor(q.y())) - r;
  const int n = 2 * r + 2;
  if (x0 < 0 || y0 < 0 || x0 + n > image.width || y0 + n > image.height) return std::nullopt;
  std::array<double, 64> wx0{}, wx1{}, wx2{}, wy0{}, wy1{}, wy2{};
  if (n > 64) return std::nullopt;
  for (int k = 0; k < n; ++k) {
    const double ux = q.x() - (x0 + k);
    const double uy = q.y() - (y0 + k);
    wx0[k] = gauss.g(ux);
    wx1[k] = gauss.g1(ux);
    wx2[k] = gauss.g2(ux);
    wy0[k] = gauss.g(uy);
    wy1[k] = gauss.g1(uy);
    wy2[k] = gauss.g2(uy);
  }
  Derivatives d;
  for (int j = 0; j < n; ++j) {
    const std::uint8_t* row = image.pixels.data() + static_cast<std::size_t>(y0 + j) * image.width;
    double h0 = 0, h1 = 0, h2 = 0;
    for (int k = 0; k < n; ++k) {
      const double v = row[x0 + k];
      h0 += v * wx0[k];
      h1 += v * wx1[k];
      h2 += v * wx2[k];
    }
    d.l += h0 * wy0[j];
    d.lx += h1 * wy0[j];
    d.ly += h0 * wy1[j];
    d.lxx += h2 * wy0[j];
    d.lxy += h1 * wy1[j];
    d.lyy += h0 * wy2[j];
  }
  return d;
}

struct SaddleResult {
  std::optional<Eigen::Vector2d> position;
  std::string failure;
};

// Eq. 75: exactly one strong saddle point within `radius` of `guess`, refined to subpixel.
SaddleResult FindSaddle(const Image8& image, const Eigen::Vector2d& guess, double radius,
                        double sigma) {
  SaddleResult result;
  const Gauss gauss{sigma};
  const int r = static_cast<int>(std::ceil(3.5 * sigma));
  const int cx = static_cast<int>(std::lround(guess.x()));
  const int cy = static_cast<int>(std::lround(guess.y()));
  const int w = static_cast<int>(std::ceil(radius));
  const int px0 = cx - w - r, py0 = cy - w - r;
  const int pn = 2 * (w + r) + 1;
  if (px0 < 0 || py0 < 0 || px0 + pn > image.width || py0 + pn > image.height) {
    result.failure = "too close to the image border";
    return result;
  }
  // Separable filtering of the patch: horizontal passes with G, G', G'' on all rows, vertical
  // passes only for the search window.
  std::vector<double> k0(2 * r + 1), k1(2 * r + 1), k2(2 * r + 1);
  for (int k = -r; k <= r; ++k) {
    // out(x) = sum_k I(x + k) G(-k)
    k0[k + r] = gauss.g(-k);
    k1[k + r] = gauss.g1(-k);
    k2[k + r] = gauss.g2(-k);
  }
  const int wn = 2 * w + 1;
  std::vector<double> h0(static_cast<std::size_t>(pn * wn)), h1(h0.size()), h2(h0.size());
  for (int y = 0; y < pn; ++y) {
    const std::uint8_t* row = image.pixels.data() + static_cast<std::size_t>(py0 + y) * image.width;
    for (int x = 0; x < wn; ++x) {
      double s0 = 0, s1 = 0, s2 = 0;
      const int base = px0 + r + x;
      for (int k = -r; k <= r; ++k) {
        const double v = row[base + k];
        s0 += v * k0[k + r];
        s1 += v * k1[k + r];
        s2 += v * k2[k + r];
      }
      const std::size_t i = static_cast<std::size_t>(y * wn + x);
      h0[i] = s0;
      h1[i] = s1;
      h2[i] = s2;
    }
  }
  struct Hit {
    Eigen::Vector2d p;
    double det;
  };
  std::vector<Hit> hits;
  std::vector<Derivatives> field(static_cast<std::size_t>(wn * wn));
  double l_min = 1e300, l_max = -1e300;
  for (int y = 0; y < wn; ++y) {
    for (int x = 0; x < wn; ++x) {
      Derivatives d;
      for (int k = -r; k <= r; ++k) {
        const std::size_t i = static_cast<std::size_t>((y + r + k) * wn + x);
        d.l += h0[i] * k0[k + r];
        d.lx += h1[i] * k0[k + r];
        d.ly += h0[i] * k1[k + r];
        d.lxx += h2[i] * k0[k + r];
        d.lxy += h1[i] * k1[k + r];
        d.lyy += h0[i] * k2[k + r];
      }
      field[static_cast<std::size_t>(y * wn + x)] = d;
      l_min = std::min(l_min, d.l);
      l_max = std::max(l_max, d.l);
    }
  }
  // An ideal saddle of contrast C smoothed by sigma has |L_xy| = C / (pi sigma^2) at its centre;
  // a strong saddle keeps at least 30 % of that (lens blur lowers it).
  const double h_ideal = (l_max - l_min) / (kPi * sigma * sigma);
  const double det_floor = -(0.3 * h_ideal) * (0.3 * h_ideal);
  for (int y = 0; y < wn; ++y) {
    for (int x = 0; x < wn; ++x) {
      if ((x - w) * (x - w) + (y - w) * (y - w) > w * w) continue;
      const Derivatives& d = field[static_cast<std::size_t>(y * wn + x)];
      const double det = d.lxx * d.lyy - d.lxy * d.lxy;
      if (det >= det_floor) continue;
      // Stationary point of the quadratic: H d = -grad.
      const double dx = -(d.lyy * d.lx - d.lxy * d.ly) / det;
      const double dy = -(-d.lxy * d.lx + d.lxx * d.ly) / det;
      // The Gaussian-smoothed step is not exactly quadratic: half a pixel away the model's
      // stationary point can land just past 0.5 from both neighbours. Accept up to 0.7 (the
      // clustering below merges neighbours).
      if (std::abs(dx) > 0.7 || std::abs(dy) > 0.7) continue;
      const Eigen::Vector2d at(px0 + r + x + dx, py0 + r + y + dy);
      if ((at - guess).norm() > radius) continue;
      hits.push_back({at, det});
    }
  }
  if (hits.empty()) {
    result.failure = "no saddle point at the centre (propeller not found)";
    return result;
  }
  // Distinct saddles: hits further apart than max(1.5 px, 2 sigma), at least a fifth as strong as
  // the strongest (weak junction-like responses where a blade ends are not saddles of the pattern).
  std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.det < b.det; });
  int distinct = 0;
  std::vector<Eigen::Vector2d> reps;
  for (const Hit& h : hits) {
    if (h.det > 0.2 * hits.front().det) continue;
    bool near = false;
    for (const auto& rep : reps) near = near || (rep - h.p).norm() < std::max(1.5, 2.0 * sigma);
    if (!near) {
      reps.push_back(h.p);
      ++distinct;
    }
  }
  if (distinct != 1) {
    result.failure = std::to_string(distinct) + " saddle points in the centre (need exactly one)";
    return result;
  }
  // Newton steps with the filters evaluated at the subpixel position.
  Eigen::Vector2d q = hits.front().p;
  for (int it = 0; it < 6; ++it) {
    const auto d = DerivativesAt(image, q, gauss);
    if (!d) break;
    const double det = d->lxx * d->lyy - d->lxy * d->lxy;
    if (det >= 0.0) break;
    const Eigen::Vector2d step(-(d->lyy * d->lx - d->lxy * d->ly) / det,
                               -(-d->lxy * d->lx + d->lxx * d->ly) / det);
    if (step.norm() > 1.0) break;
    q += step;
    if (step.norm() < 1e-4) break;
  }
  if ((q - hits.front().p).norm() > 1.0) {
    result.failure = "saddle refinement did not converge";
    return result;
  }
  result.position = q;
  return result;
}

struct RimResult {
  std::optional<RimEllipse> ellipse;
  std::string failure;
};

// The disc's rim: the steepest light-to-dark step along rays from the saddle, ellipse fit.
RimResult FitRim(const Image8& image, const Eigen::Vector2d& saddle, const Candidate& c) {
  RimResult result;
  constexpr int kRays = 48;
  std::vector<cv::Point2f> points;
  const double step = 0.5;
  std::vector<double> profile;
  for (int k = 0; k < kRays; ++k) {
    const double ang = 2.0 * kPi * k / kRays;
    const Eigen::Vector2d dir(std::cos(ang), std::sin(ang));
    // Rim distance along this ray on the candidate's moment ellipse; the search starts above the
    // code ring's outer edge (0.78) and ends inside the black square (corner discs: 1.43).
    const double cu = std::cos(ang - c.angle_rad), cv_ = std::sin(ang - c.angle_rad);
    const double rho = 1.0 / std::sqrt(cu * cu / (c.a_px * c.a_px) + cv_ * cv_ / (c.b_px * c.b_px));
    const double r0 = 0.84 * rho;
    const double r1 = 1.25 * rho + 1.0;
    profile.clear();
    bool inside = true;
    for (double rr = r0 - step; rr <= r1 + step; rr += step) {
      const Eigen::Vector2d p = saddle + rr * dir;
      const double v = Sample(image, p.x(), p.y());
      if (std::isnan(v)) {
        inside = false;
        break;
      }
      profile.push_back(v);
    }
    if (!inside || profile.size() < 5) continue;
    int best = -1;
    double best_slope = 0.0;
    for (std::size_t i = 1; i + 1 < profile.size(); ++i) {
      const double slope = profile[i + 1] - profile[i - 1];
      if (slope < best_slope) {
        best_slope = slope;
        best = static_cast<int>(i);
      }
    }
    if (best < 2 || best + 2 >= static_cast<int>(profile.size())) continue;
    // Parabola through the slopes around the steepest sample.
    const double sm = profile[best] - profile[best - 2];
    const double s0 = profile[best + 1] - profile[best - 1];
    const double sp = profile[best + 2] - profile[best];
    const double denom = sm - 2.0 * s0 + sp;
    const double off =
        std::abs(denom) > 1e-12 ? std::clamp(0.5 * (sm - sp) / denom, -0.5, 0.5) : 0.0;
    const double rr = r0 - step + (best + off) * step;
    const Eigen::Vector2d p = saddle + rr * dir;
    points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  if (points.size() < kRays / 2) {
    result.failure = "rim of the disc not found (" + std::to_string(points.size()) + " of " +
                     std::to_string(kRays) + " rays)";
    return result;
  }
  cv::RotatedRect box = cv::fitEllipse(points);
  // One pass of outlier removal (a ray that hit a neighbour or a blemish).
  {
    const double a = 0.5 * std::max(box.size.width, box.size.height);
    const double b = 0.5 * std::min(box.size.width, box.size.height);
    const double phi = RadFromDeg(box.angle) + (box.size.width >= box.size.height ? 0.0 : kPi / 2);
    std::vector<cv::Point2f> kept;
    for (const auto& p : points) {
      const double dx = p.x - box.center.x, dy = p.y - box.center.y;
      const double u = dx * std::cos(phi) + dy * std::sin(phi);
      const double v = -dx * std::sin(phi) + dy * std::cos(phi);
      const double rho = std::sqrt(u * u / (a * a) + v * v / (b * b));
      if (std::abs(rho - 1.0) < 0.06) kept.push_back(p);
    }
    if (kept.size() < kRays / 2) {
      result.failure = "rim of the disc is not an ellipse (" + std::to_string(kept.size()) +
                       " of " + std::to_string(points.size()) + " edge points fit)";
      return result;
    }
    if (kept.size() < points.size()) box = cv::fitEllipse(kept);
  }
  RimEllipse e;
  e.centre = {box.center.x, box.center.y};
  e.saddle = saddle;
  e.a = 0.5 * std::max(box.size.width, box.size.height);
  e.b = 0.5 * std::min(box.size.width, box.size.height);
  e.phi = RadFromDeg(box.angle) + (box.size.width >= box.size.height ? 0.0 : kPi / 2.0);
  if ((e.centre - saddle).norm() > 0.3 * e.b) {
    result.failure = "saddle point lies off the disc centre";
    return result;
  }
  result.ellipse = e;
  return result;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct DecodeResult {
  std::optional<FpmSubmarker> submarker;
  std::string failure;
};

// Eq. 76-78: sample the ring on the ellipse, read the propeller phase and the 16 bits.
DecodeResult Decode(const Image8& image, const RimEllipse& e, const FpmDetectorOptions& o) {
  DecodeResult result;
  constexpr int kRefSamples = 64;
  std::vector<double> white, black;
  for (int i = 0; i < kRefSamples; ++i) {
    const double th = 2.0 * kPi * i / kRefSamples;
    // White from the margin ring (the gap inside the code ring is too narrow to be clean),
    // black from the square just outside the disc.
    const Eigen::Vector2d pw = e.At(0.89, th);
    white.push_back(Sample(image, pw.x(), pw.y()));
    const Eigen::Vector2d pb = e.At(1.15, th);
    black.push_back(Sample(image, pb.x(), pb.y()));
  }
  for (const double v : white) {
    if (std::isnan(v)) {
      result.failure = "too close to the image border";
      return result;
    }
  }
  for (const double v : black) {
    if (std::isnan(v)) {
      result.failure = "too close to the image border";
      return result;
    }
  }
  const double white_level = Median(white);
  const double black_level = Median(black);
  const double contrast = white_level - black_level;
  if (contrast < o.min_contrast_dn) {
    result.failure = "contrast " + Fixed(contrast, 0) + " DN below " + Fixed(o.min_contrast_dn, 0);
    return result;
  }
  const double threshold = 0.5 * (white_level + black_level);
  // Propeller phase: the blades are a square wave of period pi in theta'; its fundamental
  // -B sin(2 (theta' - psi)) gives psi, the start of a black blade.
  constexpr int kPhaseSamples = 72;
  double sum_sin = 0.0, sum_cos = 0.0;
  int n = 0;
  for (int i = 0; i < kPhaseSamples; ++i) {
    const double th = 2.0 * kPi * i / kPhaseSamples;
    for (const double s : {0.18, 0.25, 0.32}) {
      const Eigen::Vector2d p = e.At(s, th);
      const double v = Sample(image, p.x(), p.y()) - threshold;
      sum_sin += v * std::sin(2.0 * th);
      sum_cos += v * std::cos(2.0 * th);
      ++n;
    }
  }
  const double psi = 0.5 * std::atan2(sum_cos, -sum_sin);
  const double amplitude = 2.0 * std::hypot(sum_sin, sum_cos) / n;
  const double propeller_score = amplitude / (4.0 / kPi * 0.5 * contrast);
  if (propeller_score < o.min_propeller_score) {
    result.failure = "propeller score " + Fixed(propeller_score, 2) + " below " +
                     Fixed(o.min_propeller_score, 2);
    return result;
  }
  // Bits: 5 angles x 3 radii inside each sector.
  const double bit_step = 2.0 * kPi / G::kCodeBits;
  std::uint16_t word = 0;
  double min_probability = 1.0;
  for (int bit = 0; bit < G::kCodeBits; ++bit) {
    int dark = 0, total = 0;
    for (const double f : {-0.3, -0.15, 0.0, 0.15, 0.3}) {
      const double th = psi + (bit + 0.5 + f) * bit_step;
      for (const double s : {0.56, 0.63, 0.70}) {
        const Eigen::Vector2d p = e.At(s, th);
        const double v = Sample(image, p.x(), p.y());
        if (std::isnan(v)) {
          result.failure = "too close to the image border";
          return result;
        }
        dark += v < threshold ? 1 : 0;
        ++total;
      }
    }
    const double fraction = static_cast<double>(dark) / total;
    if (fraction > 0.5) word = static_cast<std::uint16_t>(word | (1u << bit));
    min_probability = std::min(min_probability, std::max(fraction, 1.0 - fraction));
  }
  if (min_probability < o.min_code_probability) {
    result.failure = "code unreadable: probability " + Fixed(min_probability, 2) + " below " +
                     Fixed(o.min_code_probability, 2);
    return result;
  }
  FpmSubmarker m;
  if (const auto id = pattern::FpmIdOfCode(word)) {
    m.id = *id;
    m.reading_offset_rad = psi;
  } else if (const auto turned = pattern::FpmIdOfCode(pattern::FpmTurnCode(word))) {
    m.id = *turned;
    m.reading_offset_rad = psi + kPi;
  } else {
    int nearest = 99, nearest_id = 0;
    const auto& table = pattern::FpmCodeTable();
    for (std::size_t i = 0; i < table.size(); ++i) {
      for (const std::uint16_t w : {word, pattern::FpmTurnCode(word)}) {
        const int dist = std::popcount(static_cast<unsigned>(w ^ table[i]));
        if (dist < nearest) {
          nearest = dist;
          nearest_id = static_cast<int>(i) + 1;
        }
      }
    }
    std::ostringstream s;
    s << "code 0x" << std::hex << word << std::dec << " not in the table (nearest: id "
      << nearest_id << ", " << nearest << " bits off)";
    result.failure = s.str();
    return result;
  }
  m.centre_px = e.saddle;
  m.ellipse_centre_px = e.centre;
  m.ellipse_a_px = e.a;
  m.ellipse_b_px = e.b;
  m.ellipse_angle_rad = e.phi;
  m.code_probability = min_probability;
  result.submarker = m;
  return result;
}

std::vector<Candidate> FindCandidates(const Image8& image, const FpmDetectorOptions& o,
                                      std::vector<RejectedCandidate>& rejected) {
  const int factor = o.downsample > 0
                         ? o.downsample
                         : std::clamp(static_cast<int>(o.min_submarker_diameter_px / 12.0), 1, 8);
  const cv::Mat full(image.height, image.width, CV_8U,
                     const_cast<std::uint8_t*>(image.pixels.data()));
  cv::Mat small;
  if (factor > 1) {
    const int w = image.width / factor, h = image.height / factor;
    cv::resize(full(cv::Rect(0, 0, w * factor, h * factor)), small, cv::Size(w, h), 0, 0,
               cv::INTER_AREA);
  } else {
    small = full;
  }
  const double min_d = o.min_submarker_diameter_px / factor;
  const double max_d = o.max_submarker_diameter_px / factor;
  int block = static_cast<int>(std::lround(2.5 * min_d)) | 1;
  block = std::max(block, 5);
  cv::Mat binary;
  cv::adaptiveThreshold(small, binary, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY, block,
                        -o.threshold_offset_dn);
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(binary, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  const double area_min = kPi * 0.25 * min_d * min_d * o.min_circularity;
  const double area_max = kPi * 0.25 * max_d * max_d;
  const auto to_full = [factor](double x) { return x * factor + 0.5 * (factor - 1); };
  std::vector<Candidate> out;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    if (hierarchy[i][3] >= 0) continue;  // holes
    const auto& contour = contours[i];
    if (contour.size() < 8) continue;
    const cv::Moments m = cv::moments(contour);
    const double area = m.m00;
    if (area < area_min || area > area_max) continue;
    const Eigen::Vector2d centroid(m.m10 / m.m00, m.m01 / m.m00);
    double r_max = 0.0;
    for (const auto& p : contour) {
      r_max = std::max(r_max, (Eigen::Vector2d(p.x, p.y) - centroid).norm());
    }
    // Contour points are pixel centres of the region's border: half a pixel inside its edge.
    r_max += 0.5;
    const double circularity = std::min(1.0, area / (kPi * r_max * r_max));
    Candidate c;
    c.centroid_px = {to_full(centroid.x()), to_full(centroid.y())};
    for (const auto& p : contour) c.outline_px.emplace_back(to_full(p.x), to_full(p.y));
    if (circularity < o.min_circularity) {
      rejected.push_back(
          {c.centroid_px, c.outline_px,
           "circularity " + Fixed(circularity, 2) + " below " + Fixed(o.min_circularity, 2)});
      continue;
    }
    // Semi-axes of the ellipse with the same second moments (solid ellipse: lambda = a^2 / 4).
    const double mu20 = m.mu20 / m.m00, mu02 = m.mu02 / m.m00, mu11 = m.mu11 / m.m00;
    const double tr = 0.5 * (mu20 + mu02);
    const double disc =
        std::sqrt(std::max(0.0, 0.25 * (mu20 - mu02) * (mu20 - mu02) + mu11 * mu11));
    const double ea = 2.0 * std::sqrt(tr + disc);
    const double eb = 2.0 * std::sqrt(std::max(tr - disc, 1e-9));
    const double angle = 0.5 * std::atan2(2.0 * mu11, mu20 - mu02);
    // The outline must follow that ellipse (a square has C = 0.64, but its corners lie 22 %
    // outside its moment ellipse).
    double worst = 0.0;
    for (const auto& p : contour) {
      const double dx = p.x - centroid.x(), dy = p.y - centroid.y();
      const double u = dx * std::cos(angle) + dy * std::sin(angle);
      const double v = -dx * std::sin(angle) + dy * std::cos(angle);
      worst = std::max(worst, std::abs(std::sqrt(u * u / (ea * ea) + v * v / (eb * eb)) - 1.0));
    }
    if (worst > 0.15) {
      rejected.push_back(
          {c.centroid_px, c.outline_px,
           "outline is not an ellipse (off by " + Fixed(100.0 * worst, 0) + " % of the radius)"});
      continue;
    }
    // Border pixel centres lie half a pixel inside the region's edge.
    c.a_px = (ea + 0.5) * factor;
    c.b_px = (eb + 0.5) * factor;
    c.angle_rad = angle;
    c.circularity = circularity;
    out.push_back(std::move(c));
  }
  return out;
}

// Homography from 4 plane points to 4 image points (DLT with h33 = 1).
std::optional<Eigen::Matrix3d> Homography4(const std::array<Eigen::Vector2d, 4>& from,
                                           const std::array<Eigen::Vector2d, 4>& to) {
  Eigen::Matrix<double, 8, 8> a;
  Eigen::Matrix<double, 8, 1> rhs;
  for (int i = 0; i < 4; ++i) {
    const double x = from[i].x(), y = from[i].y(), u = to[i].x(), v = to[i].y();
    a.row(2 * i) << x, y, 1, 0, 0, 0, -u * x, -u * y;
    a.row(2 * i + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
    rhs(2 * i) = u;
    rhs(2 * i + 1) = v;
  }
  Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>> lu(a);
  if (!lu.isInvertible()) return std::nullopt;
  const Eigen::Matrix<double, 8, 1> h = lu.solve(rhs);
  Eigen::Matrix3d hm;
  hm << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0;
  return hm;
}

Eigen::Vector2d Apply(const Eigen::Matrix3d& h, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = h * p.homogeneous();
  return q.hnormalized();
}

}  // namespace

std::vector<std::string> FpmDetectorOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(marker_size_m > 0.0, "marker_size_m", marker_size_m, "must be > 0");
  check(min_submarker_diameter_px >= 12.0, "min_submarker_diameter_px", min_submarker_diameter_px,
        "must be >= 12 (the ring code needs about 2 px per bit)");
  check(max_submarker_diameter_px > min_submarker_diameter_px, "max_submarker_diameter_px",
        max_submarker_diameter_px, "must exceed min_submarker_diameter_px");
  check(downsample >= 0 && downsample <= 8, "downsample", downsample, "must be 0 (auto) .. 8");
  check(downsample == 0 || min_submarker_diameter_px / std::max(downsample, 1) >= 8.0, "downsample",
        downsample, "leaves the smallest disc below 8 px in the search image");
  check(min_circularity > 0.0 && min_circularity <= 1.0, "min_circularity", min_circularity,
        "must be in (0, 1]");
  check(threshold_offset_dn >= 0.0, "threshold_offset_dn", threshold_offset_dn, "must be >= 0");
  check(min_contrast_dn > 0.0, "min_contrast_dn", min_contrast_dn, "must be > 0");
  check(saddle_sigma_fraction > 0.0 && saddle_sigma_fraction <= 0.12, "saddle_sigma_fraction",
        saddle_sigma_fraction, "must be in (0, 0.12] (the filter must fit in the propeller)");
  check(min_code_probability > 0.5 && min_code_probability <= 1.0, "min_code_probability",
        min_code_probability, "must be in (0.5, 1]");
  check(min_propeller_score > 0.0 && min_propeller_score <= 1.0, "min_propeller_score",
        min_propeller_score, "must be in (0, 1]");
  check(min_corner_submarkers >= 3 && min_corner_submarkers <= 4, "min_corner_submarkers",
        min_corner_submarkers, "must be 3 or 4");
  check(max_centre_error_fraction > 0.0, "max_centre_error_fraction", max_centre_error_fraction,
        "must be > 0");
  return problems;
}

FpmDetector::FpmDetector(FpmDetectorOptions options) : options_(options) {
  ThrowIfProblems("FpmDetectorOptions", options_.Validate());
}

MarkerLayout FpmDetector::Layout(int id) const {
  MarkerLayout layout;
  layout.type = MarkerType::kFpm;
  layout.id = id;
  layout.size_m = options_.marker_size_m;
  for (int index = 1; index <= 5; ++index) {
    layout.points.push_back({pattern::FpmPointNames()[static_cast<std::size_t>(index - 1)],
                             pattern::FpmSubmarkerCentre(index, options_.marker_size_m)});
  }
  return layout;
}

ImageDetections FpmDetector::Detect(const Image8& image, const CameraModel& /*camera*/) const {
  return DetectWithSubmarkers(image).image;
}

FpmDetections FpmDetector::DetectWithSubmarkers(const Image8& image) const {
  Require(!image.empty() && image.width >= 16 && image.height >= 16 &&
              image.pixels.size() == static_cast<std::size_t>(image.width) * image.height,
          "FPM detection needs a non-empty 8-bit image of at least 16 x 16 pixels");
  const FpmDetectorOptions& o = options_;
  FpmDetections out;
  auto& rejected = out.image.rejected;
  const std::vector<Candidate> candidates = FindCandidates(image, o, rejected);

  for (const Candidate& c : candidates) {
    const auto reject = [&](const std::string& reason) {
      rejected.push_back({c.centroid_px, c.outline_px, reason});
    };
    // A light region enclosed by a ring of black bits can repeat a sub-marker already read.
    bool repeated = false;
    for (const auto& m : out.submarkers) {
      repeated = repeated || (m.ellipse_centre_px - c.centroid_px).norm() < 0.3 * m.ellipse_b_px;
    }
    if (repeated) continue;
    // Below 1.2 px the second-derivative filters pick up pixel noise as saddles.
    const double sigma = std::clamp(o.saddle_sigma_fraction * c.b_px, 1.2, 6.0);
    // The propeller reaches 0.38 R; the search stays well inside it (where a blade ends, the
    // blurred junction of its edges responds like a weaker saddle).
    const SaddleResult saddle = FindSaddle(image, c.centroid_px, 0.15 * c.b_px + 1.0, sigma);
    if (!saddle.position) {
      reject(saddle.failure);
      continue;
    }
    const RimResult rim = FitRim(image, *saddle.position, c);
    if (!rim.ellipse) {
      reject(rim.failure);
      continue;
    }
    DecodeResult decoded = Decode(image, *rim.ellipse, o);
    if (!decoded.submarker) {
      reject(decoded.failure);
      continue;
    }
    decoded.submarker->circularity = c.circularity;
    out.submarkers.push_back(*decoded.submarker);
  }

  // Group: each centre sub-marker takes the corner sub-markers nearest to where its own ellipse
  // (the local affine map of the sheet) predicts them.
  const auto& subs = out.submarkers;
  std::vector<bool> used(subs.size(), false);
  std::vector<int> centres;
  for (std::size_t i = 0; i < subs.size(); ++i) {
    if (subs[i].id >= G::kFirstMarkerId) centres.push_back(static_cast<int>(i));
  }
  std::sort(centres.begin(), centres.end(), [&](int a, int b) {
    return subs[static_cast<std::size_t>(a)].code_probability >
           subs[static_cast<std::size_t>(b)].code_probability;
  });
  std::vector<Detection2d> found;
  for (const int ci : centres) {
    const FpmSubmarker& centre = subs[static_cast<std::size_t>(ci)];
    RimEllipse e;
    e.a = centre.ellipse_a_px;
    e.b = centre.ellipse_b_px;
    e.phi = centre.ellipse_angle_rad;
    const Eigen::Matrix2d affine = e.Affine(centre.reading_offset_rad);
    std::array<std::optional<int>, 4> corner;
    int n_corners = 0;
    for (int k = 1; k <= 4; ++k) {
      const Eigen::Vector2d v = pattern::FpmSubmarkerCentre(k, 1.0) / G::kDiscRadius;
      const Eigen::Vector2d predicted = centre.centre_px + affine * v;
      const double reach = 0.5 * (affine * v).norm();
      double best = reach;
      for (std::size_t j = 0; j < subs.size(); ++j) {
        if (used[j] || subs[j].id != k) continue;
        const double dist = (subs[j].centre_px - predicted).norm();
        if (dist < best) {
          best = dist;
          corner[static_cast<std::size_t>(k - 1)] = static_cast<int>(j);
        }
      }
      if (corner[static_cast<std::size_t>(k - 1)]) ++n_corners;
    }
    const auto reject_centre = [&](const std::string& reason) {
      rejected.push_back(
          {centre.centre_px, {}, "marker " + std::to_string(centre.id) + ": " + reason});
    };
    if (n_corners < o.min_corner_submarkers) {
      reject_centre("only " + std::to_string(n_corners) + " corner sub-markers found (need " +
                    std::to_string(o.min_corner_submarkers) + ")");
      continue;
    }
    // Geometry check: the corners must predict the centre.
    const auto pos = [&](int k) {
      return subs[static_cast<std::size_t>(*corner[static_cast<std::size_t>(k - 1)])].centre_px;
    };
    std::optional<Eigen::Matrix3d> homography;
    Eigen::Vector2d predicted_centre;
    double tolerance = std::max(1.0, o.max_centre_error_fraction * centre.ellipse_a_px);
    if (n_corners == 4) {
      std::array<Eigen::Vector2d, 4> from, to;
      for (int k = 1; k <= 4; ++k) {
        from[static_cast<std::size_t>(k - 1)] = pattern::FpmSubmarkerCentre(k, 1.0);
        to[static_cast<std::size_t>(k - 1)] = pos(k);
      }
      homography = Homography4(from, to);
      if (!homography) {
        reject_centre("corner sub-markers are degenerate");
        continue;
      }
      predicted_centre = Apply(*homography, Eigen::Vector2d::Zero());
    } else {
      // Three corners always hold one diagonal; the affine centre is its midpoint, which misses
      // the perspective centre by a few per cent of the marker: a looser check.
      const bool diag13 = corner[0] && corner[2];
      predicted_centre = diag13 ? 0.5 * (pos(1) + pos(3)) : 0.5 * (pos(2) + pos(4));
      tolerance *= 3.0;
    }
    const double centre_error = (predicted_centre - centre.centre_px).norm();
    if (centre_error > tolerance) {
      reject_centre("centre " + Fixed(centre_error, 1) + " px from where the corners put it (max " +
                    Fixed(tolerance, 1) + ")");
      continue;
    }
    Detection2d d;
    d.type = MarkerType::kFpm;
    d.id = centre.id;
    double confidence = centre.code_probability;
    for (int k = 1; k <= 4; ++k) {
      if (const auto j = corner[static_cast<std::size_t>(k - 1)]) {
        used[static_cast<std::size_t>(*j)] = true;
        d.points_px.emplace_back(subs[static_cast<std::size_t>(*j)].centre_px);
        confidence = std::min(confidence, subs[static_cast<std::size_t>(*j)].code_probability);
      } else {
        d.points_px.emplace_back(std::nullopt);
      }
    }
    d.points_px.emplace_back(centre.centre_px);
    used[static_cast<std::size_t>(ci)] = true;
    const std::array<Eigen::Vector2d, 4> square = {
        Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(0.5, -0.5), Eigen::Vector2d(0.5, 0.5),
        Eigen::Vector2d(-0.5, 0.5)};
    for (const auto& sq : square) {
      d.outline_px.push_back(
          homography ? Apply(*homography, sq)
                     : Eigen::Vector2d(centre.centre_px + affine * (sq / G::kDiscRadius)));
    }
    d.confidence = confidence;
    found.push_back(std::move(d));
  }
  for (std::size_t j = 0; j < subs.size(); ++j) {
    if (!used[j] && subs[j].id < G::kFirstMarkerId) {
      rejected.push_back({subs[j].centre_px,
                          {},
                          "corner sub-marker " + std::to_string(subs[j].id) +
                              " belongs to no marker (no centre sub-marker where expected)"});
    }
  }
  // One detection per id: keep the most confident.
  std::sort(found.begin(), found.end(), [](const Detection2d& a, const Detection2d& b) {
    return a.id != b.id ? a.id < b.id : a.confidence > b.confidence;
  });
  for (std::size_t i = 0; i < found.size(); ++i) {
    if (i > 0 && found[i].id == found[i - 1].id) {
      rejected.push_back(
          {*found[i].points_px.back(), found[i].outline_px,
           "marker " + std::to_string(found[i].id) + " seen twice; kept the more confident one"});
      continue;
    }
    out.image.markers.push_back(found[i]);
  }
  return out;
}

}  // namespace waymark::markers
