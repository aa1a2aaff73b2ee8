// SPDX-License-Identifier: GPL-3.0-or-later
// Target extrapolation: the thesis's line fit (Eq. 93–95) against the closed form, the robust
// fit against an outlier, the order selection, the learned prior, bad input.
#include "engine/servoing/extrapolation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::servoing {
namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;

// A drifting object pose: per coordinate y = d + k x + c x^2 (+ noise), translation in metres,
// rotation as angles about the base axes (small), offsets `n` evenly over [x0, x1].
struct Drift {
  Vector6 d = Vector6::Zero(), k = Vector6::Zero(), c = Vector6::Zero();
  Vector6 At(double x) const { return d + k * x + c * x * x; }
};

Pose PoseOf(const Vector6& y) {
  const Eigen::Matrix3d r = Eigen::Matrix3d(Eigen::AngleAxisd(y(3), Eigen::Vector3d::UnitX())) *
                            Eigen::AngleAxisd(y(4), Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(y(5), Eigen::Vector3d::UnitZ());
  // A base object pose far from identity, as on the table in front of the robot.
  const Eigen::Matrix3d base(
      Eigen::AngleAxisd(RadFromDeg(170.0), Eigen::Vector3d(0.1, 1, 0.2).normalized()));
  return Pose(r * base, Eigen::Vector3d(-0.02, 0.65, 0.02) + y.head<3>(), Frame::Base(),
              Frame::Object());
}

std::vector<ExtrapolationSample> Samples(const Drift& drift, int n, double x0, double x1,
                                         double sigma_m, double sigma_rad, std::uint64_t seed,
                                         bool with_covariance = true) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<ExtrapolationSample> out;
  for (int i = 0; i < n; ++i) {
    const double x = x0 + (x1 - x0) * i / (n - 1.0);
    Vector6 y = drift.At(x);
    for (int j = 0; j < 3; ++j) y(j) += sigma_m * g(rng);
    for (int j = 3; j < 6; ++j) y(j) += sigma_rad * g(rng);
    ExtrapolationSample s;
    s.offset_m = x;
    s.base_from_object = PoseOf(y);
    if (with_covariance) {
      Vector6 v;
      v << sigma_rad, sigma_rad, sigma_rad, sigma_m, sigma_m, sigma_m;
      s.covariance = v.cwiseProduct(v).asDiagonal();
    }
    s.markers_used = 4;
    out.push_back(s);
  }
  return out;
}

Drift LinearDrift() {
  Drift d;
  d.k << 0.004, -0.003, 0.002, RadFromDeg(0.4), RadFromDeg(-0.3), RadFromDeg(0.2);  // per m
  return d;
}

// Closed form of Eq. 95's minimum: k = (n Sxy - Sx Sy) / (n Sxx - Sx^2), d = (Sy - k Sx) / n.
double ClosedFormIntercept(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  const double k = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return (sy - k * sx) / n;
}

TEST(ExtrapolationTest, ThesisLinearMatchesTheClosedFormLineFit) {
  // Translation: per coordinate. Rotation: about one fixed axis the angles add, so the fitted
  // rotation must be the closed-form line of the angles.
  Drift drift = LinearDrift();
  drift.k(3) = drift.k(4) = 0.0;
  const auto samples = Samples(drift, 15, 0.35, 0.20, MFromMm(0.05), RadFromDeg(0.02), 3);
  std::vector<ExtrapolationSample> z_only = samples;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, RadFromDeg(0.02));
  std::vector<double> x, angle;
  for (auto& s : z_only) {
    const double a = RadFromDeg(10.0) + drift.k(5) * s.offset_m + g(rng);
    s.base_from_object = Pose(Eigen::Matrix3d(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ())),
                              s.base_from_object.translation(), Frame::Base(), Frame::Object());
    x.push_back(s.offset_m);
    angle.push_back(a);
  }
  ExtrapolationOptions o;
  o.method = ExtrapolationMethod::kThesisLinear;
  const ExtrapolationResult r = Extrapolate(z_only, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.method, ExtrapolationMethod::kThesisLinear);
  for (int j = 0; j < 3; ++j) {
    std::vector<double> y;
    for (const auto& s : z_only) y.push_back(s.base_from_object.translation()(j));
    EXPECT_NEAR(r.base_from_object.translation()(j), ClosedFormIntercept(x, y), 1e-12) << j;
  }
  const Eigen::AngleAxisd fitted(r.base_from_object.rotation());
  EXPECT_NEAR(fitted.angle() * fitted.axis().z(), ClosedFormIntercept(x, angle), 1e-12);
  EXPECT_NEAR(std::abs(fitted.axis().z()), 1.0, 1e-9);
  EXPECT_EQ(r.base_from_object.target(), Frame::Base());
  EXPECT_EQ(r.base_from_object.source(), Frame::Object());
}

TEST(ExtrapolationTest, NoiselessLinearDriftIsExtrapolatedExactlyByEveryMethod) {
  const Drift drift = LinearDrift();
  const auto samples = Samples(drift, 15, 0.35, 0.20, 0.0, 0.0, 1);
  for (const auto method : {ExtrapolationMethod::kThesisLinear, ExtrapolationMethod::kRobust}) {
    ExtrapolationOptions o;
    o.method = method;
    const ExtrapolationResult r = Extrapolate(samples, o);
    ASSERT_TRUE(r.ok) << ToString(method) << ": " << r.message;
    const PoseDifference d = Difference(r.base_from_object, PoseOf(drift.At(0.0)));
    // Rotation: the per-axis linear drift composes (not exactly linear in the tangent space).
    EXPECT_LT(MmFromM(d.translation_m), 1e-6) << ToString(method);
    EXPECT_LT(DegFromRad(d.rotation_rad), 2e-3) << ToString(method);
  }
}

TEST(ExtrapolationTest, RobustIgnoresAnInjectedOutlier) {
  const Drift drift = LinearDrift();
  const double sigma = MFromMm(0.02);
  auto samples = Samples(drift, 15, 0.35, 0.20, sigma, RadFromDeg(0.005), 11);
  // Support point 13 (near the end, where an outlier hurts a line fit most): 1.5 mm off in X.
  Pose& p = samples[13].base_from_object;
  p = Pose(p.rotation(), p.translation() + Eigen::Vector3d(MFromMm(1.5), 0.0, 0.0), p.target(),
           p.source());
  const Pose truth = PoseOf(drift.At(0.0));
  ExtrapolationOptions thesis;
  thesis.method = ExtrapolationMethod::kThesisLinear;
  const ExtrapolationResult line = Extrapolate(samples, thesis);
  const ExtrapolationResult robust = Extrapolate(samples, {});
  ASSERT_TRUE(robust.ok) << robust.message;
  const double line_err =
      MmFromM(std::abs(line.base_from_object.translation().x() - truth.translation().x()));
  const double robust_err =
      MmFromM(std::abs(robust.base_from_object.translation().x() - truth.translation().x()));
  // A line through 15 points extrapolated 200 mm beyond the nearest: the noise alone gives
  // about 1.6 sigma = 0.03 mm at offset 0; the outlier pulls the line by far more.
  EXPECT_GT(line_err, 0.2);
  EXPECT_LT(robust_err, 4.0 * 1.6 * MmFromM(sigma));
  EXPECT_NE(std::find(robust.outliers.begin(), robust.outliers.end(), 13), robust.outliers.end());
  EXPECT_LE(robust.outliers.size(), 2u);
}

TEST(ExtrapolationTest, OrderSelectionPicksOneForLinearAndTwoForQuadraticDrift) {
  const double sigma = MFromMm(0.01), sigma_rad = RadFromDeg(0.002);
  const auto linear = Samples(LinearDrift(), 15, 0.35, 0.20, sigma, sigma_rad, 21);
  const ExtrapolationResult r1 = Extrapolate(linear, {});
  ASSERT_TRUE(r1.ok) << r1.message;
  EXPECT_EQ(r1.order, 1) << r1.message;
  for (const int o : r1.orders) EXPECT_EQ(o, 1) << r1.message;

  Drift q = LinearDrift();
  // 0.5 mm (0.2°) of curvature over the 150 mm range: 50 sigma, unmistakable.
  q.c << 0.09, -0.09, 0.09, RadFromDeg(35.0), RadFromDeg(-35.0), RadFromDeg(35.0);
  const auto quadratic = Samples(q, 15, 0.35, 0.20, sigma, sigma_rad, 22);
  const ExtrapolationResult r2 = Extrapolate(quadratic, {});
  ASSERT_TRUE(r2.ok) << r2.message;
  EXPECT_EQ(r2.order, 2) << r2.message;
  for (const int o : r2.orders) EXPECT_EQ(o, 2) << r2.message;
  // And the quadratic then predicts offset 0 far better than the thesis's line.
  ExtrapolationOptions thesis;
  thesis.method = ExtrapolationMethod::kThesisLinear;
  const Pose truth = PoseOf(q.At(0.0));
  const double line_err =
      Difference(Extrapolate(quadratic, thesis).base_from_object, truth).translation_m;
  EXPECT_LT(Difference(r2.base_from_object, truth).translation_m, 0.2 * line_err);
}

TEST(ExtrapolationTest, WithoutCovarianceTheMarkerCountWeights) {
  // Samples seen by one marker are noisier; without covariances the marker count must still let
  // the fit prefer the four-marker samples: a one-marker sample 0.3 mm off moves the result
  // less than the same error on a four-marker sample would.
  auto samples = Samples(LinearDrift(), 9, 0.35, 0.20, 0.0, 0.0, 1, /*with_covariance=*/false);
  ExtrapolationOptions o;
  o.max_order = 1;
  o.outlier_sigmas = 100.0;  // no outlier handling: the weights alone
  auto shifted = [&](int markers) {
    auto s = samples;
    s[4].markers_used = markers;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (i != 4) s[i].markers_used = 4;
    }
    // Small noise everywhere so the residual scale is not zero.
    for (std::size_t i = 0; i < s.size(); ++i) {
      Pose& p = s[i].base_from_object;
      const double e = (i == 4 ? 0.3 : 0.01 * ((i % 2) ? 1 : -1));
      p = Pose(p.rotation(), p.translation() + Eigen::Vector3d(MFromMm(e), 0, 0), p.target(),
               p.source());
    }
    return Extrapolate(s, o).base_from_object.translation().x();
  };
  const double truth = PoseOf(LinearDrift().At(0.0)).translation().x();
  EXPECT_LT(std::abs(shifted(1) - truth), std::abs(shifted(4) - truth));
}

TEST(ExtrapolationTest, FewerSamplesThanTheMinimumGiveTheNearestSupportPoint) {
  const auto samples = Samples(LinearDrift(), 2, 0.35, 0.20, 0.0, 0.0, 1);
  const ExtrapolationResult r = Extrapolate(samples, {});
  EXPECT_TRUE(r.ok);
  EXPECT_EQ(r.method, ExtrapolationMethod::kNone);
  EXPECT_TRUE(r.base_from_object.IsApprox(samples[1].base_from_object));
  EXPECT_NE(r.message.find("3 needed"), std::string::npos) << r.message;
  EXPECT_FALSE(Extrapolate({}, {}).ok);
}

TEST(ExtrapolationTest, BadOptionsAreBadInput) {
  const auto samples = Samples(LinearDrift(), 5, 0.35, 0.20, 0.0, 0.0, 1);
  ExtrapolationOptions o;
  o.max_order = 3;
  o.outlier_sigmas = 0.5;
  o.min_samples = 1;
  EXPECT_EQ(o.Validate().size(), 3u);
  try {
    Extrapolate(samples, o);
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("max_order"), std::string::npos) << m;
    EXPECT_NE(m.find("outlier_sigmas"), std::string::npos) << m;
    EXPECT_NE(m.find("min_samples"), std::string::npos) << m;
  }
  EXPECT_THROW(Learn({}, samples, o), BadInput);
}

TEST(ExtrapolationTest, LearnedCorrectionRoundTripsThroughJsonAndRejectsBadJson) {
  LearnedCorrection c;
  for (int k = 0; k < 5; ++k) {
    Drift d = LinearDrift();
    d.k *= 1.0 + 0.1 * k;
    c = Learn(c, Samples(d, 15, 0.35, 0.20, MFromMm(0.01), RadFromDeg(0.002), 40 + k));
  }
  EXPECT_EQ(c.jobs, 5);
  EXPECT_NEAR(c.slope(0), 0.004 * 1.2, 0.0005);
  EXPECT_GT(c.SlopeSigma()(0), 0.0);
  const LearnedCorrection back = LearnedCorrection::FromJson(c.ToJson());
  EXPECT_EQ(back.jobs, c.jobs);
  EXPECT_TRUE(back.slope.isApprox(c.slope));
  EXPECT_TRUE(back.curvature_m2.isApprox(c.curvature_m2));
  EXPECT_THROW(LearnedCorrection::FromJson("{"), BadInput);
  EXPECT_THROW(LearnedCorrection::FromJson("[1, 2]"), BadInput);
  EXPECT_THROW(LearnedCorrection::FromJson(R"({"jobs": 2, "slope": [1, 2]})"), BadInput);
  try {
    LearnedCorrection::FromJson(R"({"jobs": -1})");
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("jobs"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("curvature"), std::string::npos) << e.what();
  }
}

TEST(ExtrapolationTest, LearnedPriorLetsSevenSupportPointsBeatTheRobustFitAlone) {
  // One workstation: every job sees the same drift curve (the robot's error field along the
  // same approach path) up to a small job-to-job change, with noise of the robot's
  // repeatability. Learned from 10 jobs with 15 support points, then 7-point jobs.
  const double sigma = MFromMm(0.06), sigma_rad = RadFromDeg(0.003);
  std::mt19937_64 rng(99);
  std::normal_distribution<double> g(0.0, 1.0);
  auto job_drift = [&] {
    Drift d = LinearDrift();
    for (int j = 0; j < 6; ++j) d.k(j) *= 1.0 + 0.05 * g(rng);
    d.d(0) = MFromMm(0.5) * g(rng);  // the object lies elsewhere each job: the intercept is free
    return d;
  };
  LearnedCorrection c;
  for (int k = 0; k < 10; ++k)
    c = Learn(c, Samples(job_drift(), 15, 0.35, 0.20, sigma, sigma_rad, 100 + k));
  ExtrapolationOptions learned;
  learned.method = ExtrapolationMethod::kLearned;
  double robust_sq = 0.0, learned_sq = 0.0, robust15_sq = 0.0;
  const int trials = 60;
  for (int t = 0; t < trials; ++t) {
    const Drift d = job_drift();
    const Pose truth = PoseOf(d.At(0.0));
    const auto seven = Samples(d, 7, 0.35, 0.20, sigma, sigma_rad, 500 + t);
    const auto fifteen = Samples(d, 15, 0.35, 0.20, sigma, sigma_rad, 900 + t);
    const ExtrapolationResult rl = Extrapolate(seven, learned, &c);
    ASSERT_EQ(rl.method, ExtrapolationMethod::kLearned) << rl.message;
    robust_sq +=
        std::pow(Difference(Extrapolate(seven, {}).base_from_object, truth).translation_m, 2);
    learned_sq += std::pow(Difference(rl.base_from_object, truth).translation_m, 2);
    robust15_sq +=
        std::pow(Difference(Extrapolate(fifteen, {}).base_from_object, truth).translation_m, 2);
  }
  const double robust7 = MmFromM(std::sqrt(robust_sq / trials));
  const double learned7 = MmFromM(std::sqrt(learned_sq / trials));
  const double robust15 = MmFromM(std::sqrt(robust15_sq / trials));
  std::printf(
      "RMS error at offset 0: robust 7 points %.3f mm, robust 15 points %.3f mm, "
      "learned 7 points %.3f mm\n",
      robust7, robust15, learned7);
  EXPECT_LT(learned7, 0.8 * robust7);
  EXPECT_LT(learned7, robust15);
}

TEST(ExtrapolationTest, LearnedWithoutACorrectionFallsBackToRobust) {
  const auto samples = Samples(LinearDrift(), 7, 0.35, 0.20, MFromMm(0.01), 0.0, 3);
  ExtrapolationOptions o;
  o.method = ExtrapolationMethod::kLearned;
  const ExtrapolationResult r = Extrapolate(samples, o, nullptr);
  EXPECT_TRUE(r.ok);
  EXPECT_EQ(r.method, ExtrapolationMethod::kRobust);
  EXPECT_NE(r.message.find("no learned correction"), std::string::npos) << r.message;
}

}  // namespace
}  // namespace waymark::servoing
