// SPDX-License-Identifier: GPL-3.0-or-later
// Target extrapolation (thesis 4.5.3, Eq. 93–95) and the robust and learned fits beyond it.
#include "engine/servoing/extrapolation.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/validation.h"
#include "engine/geometry/line_fit.h"
#include "engine/geometry/pose_stats.h"
#include "engine/geometry/rotation.h"

namespace waymark::servoing {
namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;

// Smallest variance a coordinate may have (1e-7 m or rad): keeps weights finite for noiseless
// (perfect-robot) data without changing any realistic fit.
constexpr double kVarianceFloor = 1e-14;

// The samples in the fit's coordinates: per sample [X Y Z rx ry rz] (translation in the base
// frame; rotation vector of R_i R_ref^T) and the detection variance of each coordinate.
struct Coordinates {
  Eigen::Matrix3d reference_rotation = Eigen::Matrix3d::Identity();
  std::vector<double> x;          // offsets, m
  std::vector<Vector6> y;         // per sample
  std::vector<Vector6> variance;  // per sample; zero when the sample has none
  std::vector<double> markers;    // markers used per sample
};

Coordinates ToCoordinates(const std::vector<ExtrapolationSample>& samples) {
  Coordinates c;
  std::vector<Pose> poses;
  for (const ExtrapolationSample& s : samples)
    poses.push_back(s.base_from_object.WithFrames({}, {}));
  c.reference_rotation = MeanPose(poses).mean.rotation();
  for (const ExtrapolationSample& s : samples) {
    const Eigen::Matrix3d r = s.base_from_object.rotation();
    Vector6 y;
    y.head<3>() = s.base_from_object.translation();
    y.tail<3>() = RotationVectorFromRotation(r * c.reference_rotation.transpose());
    // Right perturbation [w; v] in OCS: the base-frame rotation changes by R w, the translation
    // by R v, so the covariance in [t; w] (base) is B Sigma B^T with B = [[0, R], [R, 0]].
    Eigen::Matrix<double, 6, 6> b = Eigen::Matrix<double, 6, 6>::Zero();
    b.topRightCorner<3, 3>() = r;
    b.bottomLeftCorner<3, 3>() = r;
    const Eigen::Matrix<double, 6, 6> cov = b * s.covariance * b.transpose();
    c.x.push_back(s.offset_m);
    c.y.push_back(y);
    c.variance.push_back(cov.diagonal().cwiseMax(0.0));
    c.markers.push_back(std::max(1, s.markers_used));
  }
  return c;
}

Pose FromCoordinates(const Coordinates& c, const Vector6& y, const Pose& frames_from) {
  const Eigen::Matrix3d r = RotationFromRotationVector(y.tail<3>()) * c.reference_rotation;
  return Pose(NearestRotation(r), y.head<3>(), frames_from.target(), frames_from.source());
}

// Offsets scaled to about [-1, 1] for a well-conditioned polynomial basis.
struct Scale {
  double centre = 0.0, half_range = 1.0;
  double operator()(double x) const { return (x - centre) / half_range; }
};
Scale ScaleOf(const std::vector<double>& x) {
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  Scale s;
  s.centre = 0.5 * (*lo + *hi);
  s.half_range = std::max(0.5 * (*hi - *lo), 1e-9);
  return s;
}

Eigen::VectorXd Basis(double u, int order) {
  Eigen::VectorXd b(order + 1);
  double p = 1.0;
  for (int k = 0; k <= order; ++k, p *= u) b(k) = p;
  return b;
}

// Weighted least-squares polynomial in the scaled offset; `skip` leaves one sample out.
// nullopt when the normal equations are singular (too few distinct offsets for the order).
std::optional<Eigen::VectorXd> FitPolynomial(const std::vector<double>& u,
                                             const std::vector<double>& y,
                                             const std::vector<double>& w, int order,
                                             int skip = -1) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(order + 1, order + 1);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(order + 1);
  int used = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (static_cast<int>(i) == skip || w[i] <= 0.0) continue;
    const Eigen::VectorXd b = Basis(u[i], order);
    a += w[i] * b * b.transpose();
    rhs += w[i] * b * y[i];
    ++used;
  }
  if (used < order + 1) return std::nullopt;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(a);
  if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-12) return std::nullopt;
  return Eigen::VectorXd(ldlt.solve(rhs));
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  double m = *mid;
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), mid));
  return m;
}

// One coordinate's robust fit of one order: IRLS with weights 1 / (detection variance + the
// variance the detection does not explain), outliers down-weighted by (c / |z|)^2 beyond c sigmas.
struct CoordinateFit {
  bool ok = false;
  int order = 0;
  Eigen::VectorXd coefficients;
  std::vector<double> weights;  // final absolute weights (1 / variance, times the outlier factor)
  std::vector<bool> outlier;
  double rms = 0.0;       // unweighted RMS residual of the inliers
  double cv_score = 0.0;  // leave-one-out: weighted mean squared prediction error
  double cv_se = 0.0;     // its standard error
};

CoordinateFit RobustFit(const std::vector<double>& u, const std::vector<double>& y,
                        const std::vector<double>& detection_variance,
                        const std::vector<double>& markers, int order, double c) {
  const std::size_t n = u.size();
  const bool has_variance = std::any_of(detection_variance.begin(), detection_variance.end(),
                                        [](double v) { return v > 0; });
  // Without a covariance the marker count stands in: variance proportional to 1 / markers.
  std::vector<double> v_det(n);
  for (std::size_t i = 0; i < n; ++i) {
    v_det[i] = has_variance ? detection_variance[i] : 0.0;
  }
  std::vector<double> relative(n, 1.0);
  if (!has_variance) {
    for (std::size_t i = 0; i < n; ++i) relative[i] = 1.0 / markers[i];
  }
  CoordinateFit fit;
  fit.order = order;
  std::vector<double> robust(n, 1.0), w(n, 1.0);
  double extra = 0.0;  // variance the detection covariance does not explain
  for (int iteration = 0; iteration < 30; ++iteration) {
    for (std::size_t i = 0; i < n; ++i) {
      const double variance = has_variance ? v_det[i] + extra : relative[i] * std::max(extra, 0.0);
      w[i] = robust[i] / std::max(variance, kVarianceFloor);
    }
    const auto coefficients = FitPolynomial(u, y, w, order);
    if (!coefficients) return fit;
    fit.coefficients = *coefficients;
    std::vector<double> r(n), abs_r(n);
    for (std::size_t i = 0; i < n; ++i) {
      r[i] = y[i] - Basis(u[i], order).dot(*coefficients);
      abs_r[i] = std::abs(r[i]) / std::sqrt(relative[i]);
    }
    // Robust residual scale (MAD), corrected for the fitted parameters.
    const double dof = std::max(1.0, static_cast<double>(n) - (order + 1));
    const double scale = 1.4826 * Median(abs_r) * std::sqrt(static_cast<double>(n) / dof);
    const double new_extra =
        has_variance ? std::max(0.0, scale * scale - Median(v_det)) : scale * scale;
    double change = std::abs(new_extra - extra) / std::max(new_extra, kVarianceFloor);
    extra = new_extra;
    for (std::size_t i = 0; i < n; ++i) {
      const double variance = has_variance ? v_det[i] + extra : relative[i] * extra;
      const double z = std::abs(r[i]) / std::sqrt(std::max(variance, kVarianceFloor));
      const double next = z <= c ? 1.0 : (c / z) * (c / z);
      change = std::max(change, std::abs(next - robust[i]));
      robust[i] = next;
    }
    if (change < 1e-6) break;
  }
  fit.ok = true;
  for (std::size_t i = 0; i < n; ++i) {
    const double variance = has_variance ? v_det[i] + extra : relative[i] * extra;
    w[i] = robust[i] / std::max(variance, kVarianceFloor);
  }
  fit.weights = w;
  fit.outlier.assign(n, false);
  double sum_sq = 0.0;
  int inliers = 0;
  for (std::size_t i = 0; i < n; ++i) {
    fit.outlier[i] = robust[i] < 1.0;
    if (fit.outlier[i]) continue;
    const double r = y[i] - Basis(u[i], order).dot(fit.coefficients);
    sum_sq += r * r;
    ++inliers;
  }
  fit.rms = inliers > 0 ? std::sqrt(sum_sq / inliers) : 0.0;
  // Leave-one-out with the converged weights (outliers keep their small weight, so they
  // neither drive the fits nor the score).
  std::vector<double> contribution;
  double weight_sum = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const auto loo = FitPolynomial(u, y, w, order, static_cast<int>(k));
    if (!loo) {
      fit.cv_score = std::numeric_limits<double>::infinity();
      return fit;
    }
    const double e = y[k] - Basis(u[k], order).dot(*loo);
    const double wk = robust[k] / std::max(relative[k], 1e-12);
    contribution.push_back(wk * e * e);
    weight_sum += wk;
  }
  const double mean_w = weight_sum / static_cast<double>(n);
  double mean = 0.0;
  for (double& x : contribution) {
    x /= mean_w;
    mean += x;
  }
  mean /= static_cast<double>(n);
  double var = 0.0;
  for (const double x : contribution) var += (x - mean) * (x - mean);
  var /= std::max<double>(1.0, static_cast<double>(n) - 1.0);
  fit.cv_score = mean;
  fit.cv_se = std::sqrt(var / static_cast<double>(n));
  return fit;
}

// Orders 0..max (as far as the samples allow), the simplest one within one standard error of
// the best leave-one-out score (the "one-standard-error rule": an extrapolation far outside the
// data punishes a needless order much more than the interpolating score shows).
CoordinateFit SelectOrder(const std::vector<double>& u, const std::vector<double>& y,
                          const std::vector<double>& variance, const std::vector<double>& markers,
                          int max_order, double c) {
  const int n = static_cast<int>(u.size());
  std::vector<CoordinateFit> fits;
  for (int order = 0; order <= std::min(max_order, n - 2); ++order) {
    CoordinateFit f = RobustFit(u, y, variance, markers, order, c);
    if (f.ok) fits.push_back(std::move(f));
  }
  if (fits.empty()) return {};
  std::size_t best = 0;
  for (std::size_t k = 1; k < fits.size(); ++k) {
    if (fits[k].cv_score < fits[best].cv_score) best = k;
  }
  for (std::size_t k = 0; k < best; ++k) {
    if (fits[k].cv_score <= fits[best].cv_score + fits[best].cv_se) return fits[k];
  }
  return fits[best];
}

// MAP quadratic in the unscaled offset with a Gaussian prior on the slope and curvature.
std::optional<Eigen::Vector3d> FitWithPrior(const std::vector<double>& x,
                                            const std::vector<double>& y,
                                            const std::vector<double>& w, double slope,
                                            double slope_sigma, double curvature,
                                            double curvature_sigma) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < x.size(); ++i) {
    const Eigen::Vector3d b(1.0, x[i], x[i] * x[i]);
    a += w[i] * b * b.transpose();
    rhs += w[i] * b * y[i];
  }
  const double ps = 1.0 / std::max(slope_sigma * slope_sigma, kVarianceFloor);
  const double pc = 1.0 / std::max(curvature_sigma * curvature_sigma, kVarianceFloor);
  a(1, 1) += ps;
  rhs(1) += ps * slope;
  a(2, 2) += pc;
  rhs(2) += pc * curvature;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(a);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  return Eigen::Vector3d(ldlt.solve(rhs));
}

bool Finite(const std::vector<ExtrapolationSample>& samples) {
  for (const ExtrapolationSample& s : samples) {
    if (!std::isfinite(s.offset_m) || !s.base_from_object.matrix().allFinite() ||
        !s.covariance.allFinite()) {
      return false;
    }
  }
  return true;
}

ExtrapolationResult Last(const std::vector<ExtrapolationSample>& samples, std::string message) {
  ExtrapolationResult r;
  const auto nearest =
      std::min_element(samples.begin(), samples.end(),
                       [](const ExtrapolationSample& a, const ExtrapolationSample& b) {
                         return a.offset_m < b.offset_m;
                       });
  r.ok = true;
  r.method = ExtrapolationMethod::kNone;
  r.base_from_object = nearest->base_from_object;
  r.order = 0;
  r.orders.fill(0);
  r.message = std::move(message);
  return r;
}

ExtrapolationResult ThesisLinear(const std::vector<ExtrapolationSample>& samples) {
  const Coordinates c = ToCoordinates(samples);
  const LineFit6 lines = FitLines(c.x, c.y);  // Eq. 93–95 per coordinate
  ExtrapolationResult r;
  r.ok = true;
  r.method = ExtrapolationMethod::kThesisLinear;
  r.base_from_object = FromCoordinates(c, lines.Evaluate(0.0), samples.front().base_from_object);
  for (int j = 0; j < 6; ++j) r.residual_rms(j) = lines.lines[j].rms;
  r.order = 1;
  r.message = "line fit (Eq. 93–95) per coordinate over " + std::to_string(samples.size()) +
              " support points, extrapolated to offset 0";
  return r;
}

struct RobustCoordinates {
  bool ok = true;
  Coordinates c;
  Scale scale;
  std::vector<double> u;
  std::array<CoordinateFit, 6> fits;
};

RobustCoordinates FitRobust(const std::vector<ExtrapolationSample>& samples,
                            const ExtrapolationOptions& options, int max_order) {
  RobustCoordinates rc;
  rc.c = ToCoordinates(samples);
  rc.scale = ScaleOf(rc.c.x);
  for (const double x : rc.c.x) rc.u.push_back(rc.scale(x));
  for (int j = 0; j < 6; ++j) {
    std::vector<double> y, v;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      y.push_back(rc.c.y[i](j));
      v.push_back(rc.c.variance[i](j));
    }
    rc.fits[j] = SelectOrder(rc.u, y, v, rc.c.markers, max_order, options.outlier_sigmas);
    if (!rc.fits[j].ok) rc.ok = false;
  }
  return rc;
}

ExtrapolationResult Robust(const std::vector<ExtrapolationSample>& samples,
                           const ExtrapolationOptions& options) {
  const RobustCoordinates rc = FitRobust(samples, options, options.max_order);
  ExtrapolationResult r;
  if (!rc.ok) {
    r.message = "the robust fit failed: the support points' offsets do not determine a curve";
    return r;
  }
  Vector6 at_zero;
  r.order = 0;
  std::vector<bool> outlier(samples.size(), false);
  for (int j = 0; j < 6; ++j) {
    const CoordinateFit& f = rc.fits[j];
    at_zero(j) = Basis(rc.scale(0.0), f.order).dot(f.coefficients);
    r.orders[j] = f.order;
    r.order = std::max(r.order, f.order);
    r.residual_rms(j) = f.rms;
    for (std::size_t i = 0; i < samples.size(); ++i) outlier[i] = outlier[i] || f.outlier[i];
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (outlier[i]) r.outliers.push_back(static_cast<int>(i));
  }
  r.ok = true;
  r.method = ExtrapolationMethod::kRobust;
  r.base_from_object = FromCoordinates(rc.c, at_zero, samples.front().base_from_object);
  std::vector<std::string> orders;
  for (const int o : r.orders) orders.push_back(std::to_string(o));
  r.message = "robust fit over " + std::to_string(samples.size()) + " support points, orders [" +
              Join(orders, " ") + "] by leave-one-out, " + std::to_string(r.outliers.size()) +
              " outlier(s) down-weighted";
  return r;
}

ExtrapolationResult Learned(const std::vector<ExtrapolationSample>& samples,
                            const ExtrapolationOptions& options,
                            const LearnedCorrection& correction) {
  // The data weights (and outliers) from the robust linear fit; the curve from the prior.
  const RobustCoordinates rc = FitRobust(samples, options, std::min(1, options.max_order));
  ExtrapolationResult r;
  if (!rc.ok) {
    r.message = "the robust fit failed: the support points' offsets do not determine a curve";
    return r;
  }
  const Vector6 slope_sigma = correction.SlopeSigma();
  const Vector6 curvature_sigma = correction.CurvatureSigma();
  Vector6 at_zero;
  std::vector<bool> outlier(samples.size(), false);
  for (int j = 0; j < 6; ++j) {
    std::vector<double> y;
    for (std::size_t i = 0; i < samples.size(); ++i) y.push_back(rc.c.y[i](j));
    const auto coefficients =
        FitWithPrior(rc.c.x, y, rc.fits[j].weights, correction.slope(j), slope_sigma(j),
                     correction.curvature(j), curvature_sigma(j));
    if (!coefficients) {
      r.message = "the learned fit failed (singular normal equations)";
      return r;
    }
    at_zero(j) = (*coefficients)(0);
    double sum_sq = 0.0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const double x = rc.c.x[i];
      const double e =
          y[i] - ((*coefficients)(0) + (*coefficients)(1) * x + (*coefficients)(2) * x * x);
      sum_sq += e * e;
      outlier[i] = outlier[i] || rc.fits[j].outlier[i];
    }
    r.residual_rms(j) = std::sqrt(sum_sq / static_cast<double>(samples.size()));
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (outlier[i]) r.outliers.push_back(static_cast<int>(i));
  }
  r.ok = true;
  r.method = ExtrapolationMethod::kLearned;
  r.order = 2;
  r.orders.fill(2);
  r.base_from_object = FromCoordinates(rc.c, at_zero, samples.front().base_from_object);
  r.message = "quadratic fit with the slope and curvature learned from " +
              std::to_string(correction.jobs) + " earlier jobs as prior, " +
              std::to_string(r.outliers.size()) + " outlier(s) down-weighted";
  return r;
}

nlohmann::json VectorJson(const Vector6& v) {
  nlohmann::json a = nlohmann::json::array();
  for (int j = 0; j < 6; ++j) a.push_back(v(j));
  return a;
}

Vector6 VectorFromJson(const nlohmann::json& j, const std::string& field,
                       std::vector<std::string>& problems) {
  Vector6 v = Vector6::Zero();
  if (!j.contains(field) || !j[field].is_array() || j[field].size() != 6) {
    problems.push_back(field + ": expected an array of 6 numbers");
    return v;
  }
  for (int k = 0; k < 6; ++k) {
    const auto& e = j[field][static_cast<std::size_t>(k)];
    if (!e.is_number() || !std::isfinite(e.get<double>())) {
      problems.push_back(field + "[" + std::to_string(k) + "]: expected a finite number");
    } else {
      v(k) = e.get<double>();
    }
  }
  return v;
}

}  // namespace

const char* ToString(ExtrapolationMethod method) {
  switch (method) {
    case ExtrapolationMethod::kNone:
      return "none";
    case ExtrapolationMethod::kThesisLinear:
      return "thesis-linear";
    case ExtrapolationMethod::kRobust:
      return "robust";
    case ExtrapolationMethod::kLearned:
      return "learned";
  }
  return "unknown";
}

std::vector<std::string> ExtrapolationOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(max_order >= 0 && max_order <= 2, "max_order", max_order, "must be 0, 1 or 2");
  check(std::isfinite(outlier_sigmas) && outlier_sigmas >= 1.0, "outlier_sigmas", outlier_sigmas,
        "must be >= 1");
  check(min_samples >= 2, "min_samples", min_samples, "must be >= 2");
  return problems;
}

Vector6 LearnedCorrection::SlopeSigma() const {
  if (jobs < 2) return Vector6::Zero();
  return (slope_m2 / (jobs - 1)).cwiseMax(0.0).cwiseSqrt();
}

Vector6 LearnedCorrection::CurvatureSigma() const {
  if (jobs < 2) return Vector6::Zero();
  return (curvature_m2 / (jobs - 1)).cwiseMax(0.0).cwiseSqrt();
}

std::string LearnedCorrection::ToJson() const {
  const nlohmann::json j = {{"jobs", jobs},
                            {"slope", VectorJson(slope)},
                            {"slope_m2", VectorJson(slope_m2)},
                            {"curvature", VectorJson(curvature)},
                            {"curvature_m2", VectorJson(curvature_m2)}};
  return j.dump();
}

LearnedCorrection LearnedCorrection::FromJson(const std::string& json) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json);
  } catch (const nlohmann::json::parse_error& e) {
    ThrowBadInput(std::string("learned correction: not valid JSON: ") + e.what());
  }
  if (!j.is_object()) ThrowBadInput("learned correction: expected a JSON object");
  std::vector<std::string> problems;
  LearnedCorrection c;
  if (!j.contains("jobs") || !j["jobs"].is_number_integer() || j["jobs"].get<int>() < 0) {
    problems.push_back("jobs: expected an integer >= 0");
  } else {
    c.jobs = j["jobs"].get<int>();
  }
  c.slope = VectorFromJson(j, "slope", problems);
  c.slope_m2 = VectorFromJson(j, "slope_m2", problems);
  c.curvature = VectorFromJson(j, "curvature", problems);
  c.curvature_m2 = VectorFromJson(j, "curvature_m2", problems);
  if ((c.slope_m2.array() < 0).any() || (c.curvature_m2.array() < 0).any()) {
    problems.push_back("slope_m2, curvature_m2: must be >= 0");
  }
  ThrowIfProblems("learned correction", problems);
  return c;
}

LearnedCorrection Learn(const LearnedCorrection& previous,
                        const std::vector<ExtrapolationSample>& samples,
                        const ExtrapolationOptions& options) {
  ThrowIfProblems("extrapolation options", options.Validate());
  if (samples.size() < 4 || !Finite(samples)) return previous;
  const Coordinates c = ToCoordinates(samples);
  const Scale scale = ScaleOf(c.x);
  if (scale.half_range < 1e-6) return previous;
  std::vector<double> u;
  for (const double x : c.x) u.push_back(scale(x));
  Vector6 slope, curvature;
  for (int j = 0; j < 6; ++j) {
    std::vector<double> y, v;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      y.push_back(c.y[i](j));
      v.push_back(c.variance[i](j));
    }
    const CoordinateFit f = RobustFit(u, y, v, c.markers, 2, options.outlier_sigmas);
    if (!f.ok) return previous;
    // y = a0 + a1 u + a2 u^2 with u = (x - m) / h: dy/dx at 0 and the x^2 coefficient.
    const double m = scale.centre, h = scale.half_range;
    curvature(j) = f.coefficients(2) / (h * h);
    slope(j) = f.coefficients(1) / h - 2.0 * f.coefficients(2) * m / (h * h);
  }
  LearnedCorrection next = previous;
  next.jobs = previous.jobs + 1;
  const Vector6 ds = slope - previous.slope;
  next.slope = previous.slope + ds / next.jobs;
  next.slope_m2 = previous.slope_m2 + ds.cwiseProduct(slope - next.slope);
  const Vector6 dc = curvature - previous.curvature;
  next.curvature = previous.curvature + dc / next.jobs;
  next.curvature_m2 = previous.curvature_m2 + dc.cwiseProduct(curvature - next.curvature);
  return next;
}

ExtrapolationResult Extrapolate(const std::vector<ExtrapolationSample>& samples,
                                const ExtrapolationOptions& options,
                                const LearnedCorrection* correction) {
  ThrowIfProblems("extrapolation options", options.Validate());
  if (samples.empty()) {
    ExtrapolationResult r;
    r.message = "no support point was recorded: nothing to extrapolate";
    return r;
  }
  if (!Finite(samples)) {
    ExtrapolationResult r;
    r.message = "a support point holds a non-finite offset, pose or covariance";
    return r;
  }
  if (options.method == ExtrapolationMethod::kNone) {
    return Last(samples, "no extrapolation: the pose at the nearest support point");
  }
  if (static_cast<int>(samples.size()) < options.min_samples) {
    return Last(samples, std::to_string(samples.size()) + " support point(s), " +
                             std::to_string(options.min_samples) +
                             " needed to extrapolate: the pose at the nearest one is used");
  }
  const Scale scale = ScaleOf([&] {
    std::vector<double> x;
    for (const ExtrapolationSample& s : samples) x.push_back(s.offset_m);
    return x;
  }());
  if (scale.half_range < 1e-6) {
    return Last(samples,
                "every support point has the same offset: nothing to extrapolate over, "
                "the pose at the support points is used");
  }
  switch (options.method) {
    case ExtrapolationMethod::kThesisLinear:
      return ThesisLinear(samples);
    case ExtrapolationMethod::kRobust:
      return Robust(samples, options);
    case ExtrapolationMethod::kLearned:
      if (correction == nullptr || correction->jobs < 2) {
        ExtrapolationResult r = Robust(samples, options);
        r.message = std::string(correction == nullptr ? "no learned correction"
                                                      : "learned from fewer than 2 jobs") +
                    ": " + r.message;
        return r;
      }
      return Learned(samples, options, *correction);
    case ExtrapolationMethod::kNone:
      break;
  }
  return Last(samples, "no extrapolation");
}

}  // namespace waymark::servoing
