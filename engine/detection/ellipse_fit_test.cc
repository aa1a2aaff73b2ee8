// SPDX-License-Identifier: GPL-3.0-or-later
// FitEllipseDirect (Eq. 57–58) and the stereo geometry of SBM-ECT that needs no images: the
// image conic of a 3D circle, its centre offset, the rim fit with outlier rejection, Eq. 59.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "engine/detection/stereo_detection.h"
#include "engine/detection/stereo_geometry_impl.h"

namespace waymark::detection {
namespace {

constexpr double kPi = std::numbers::pi;

std::vector<Eigen::Vector2d> EllipsePoints(const Eigen::Vector2d& centre, double a, double b,
                                           double angle, int n, double from = 0.0,
                                           double to = 2 * kPi) {
  std::vector<Eigen::Vector2d> points;
  const Eigen::Rotation2Dd r(angle);
  for (int i = 0; i < n; ++i) {
    const double t = from + (to - from) * i / n;
    points.push_back(centre + r * Eigen::Vector2d(a * std::cos(t), b * std::sin(t)));
  }
  return points;
}

double AngleDiff(double a, double b) {
  double d = std::fmod(a - b, kPi);
  if (d > kPi / 2) d -= kPi;
  if (d < -kPi / 2) d += kPi;
  return d;
}

TEST(FitEllipseDirect, ExactOnSyntheticConicsAtPixelCoordinates) {
  struct Case {
    Eigen::Vector2d centre;
    double a, b, angle;
  };
  // Far from the origin (raw pixel coordinates of a 2560 px image), small and large, round and
  // flat, every orientation: normalisation keeps all of them exact to rounding.
  for (const Case& c :
       {Case{{1812.25, 1530.5}, 40.0, 25.0, 0.3}, Case{{3.0, -2.0}, 1.0, 0.999, -1.2},
        Case{{640.0, 512.0}, 300.0, 30.0, 1.5}, Case{{2500.0, 10.0}, 12.0, 11.0, -0.7}}) {
    const auto fit = FitEllipseDirect(EllipsePoints(c.centre, c.a, c.b, c.angle, 40));
    ASSERT_TRUE(fit.has_value());
    EXPECT_NEAR((fit->centre - c.centre).norm(), 0.0, 1e-7 * c.a);
    EXPECT_NEAR(fit->semi_major, c.a, 1e-7 * c.a);
    EXPECT_NEAR(fit->semi_minor, c.b, 1e-7 * c.a);
    if (c.a / c.b > 1.01) {
      EXPECT_NEAR(AngleDiff(fit->angle_rad, c.angle), 0.0, 1e-6);
    }
    EXPECT_NEAR(4 * fit->a * fit->c - fit->b * fit->b, 1.0, 1e-9);  // Eq. 58
    // Every input point is on the conic (Eq. 57).
    for (const auto& p : EllipsePoints(c.centre, c.a, c.b, c.angle, 7)) {
      EXPECT_NEAR(internal::SampsonDistance(*fit, p), 0.0, 1e-7 * c.a);
    }
  }
}

TEST(FitEllipseDirect, ExactFromSixPointsOnAnArc) {
  const auto fit = FitEllipseDirect(EllipsePoints({100, 80}, 30, 20, 0.4, 6, 0.2, 2.0));
  ASSERT_TRUE(fit.has_value());
  EXPECT_NEAR((fit->centre - Eigen::Vector2d(100, 80)).norm(), 0.0, 1e-6);
  EXPECT_NEAR(fit->semi_major, 30.0, 1e-6);
}

TEST(FitEllipseDirect, CentreUnbiasedUnderNoise) {
  // 0.1 px noise on 120 points of a 40 x 28 px ellipse: the centre's standard error is
  // about 0.1 * sqrt(2 / 120) ~ 0.013 px per trial; over 400 trials the mean is known to
  // ~0.0007 px, so a mean error above 0.003 px would be a bias.
  std::mt19937 rng(13);
  std::normal_distribution<double> noise(0.0, 0.1);
  const Eigen::Vector2d centre(812.3, 431.7);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double major_sum = 0.0, spread = 0.0;
  constexpr int kTrials = 400;
  for (int trial = 0; trial < kTrials; ++trial) {
    auto points = EllipsePoints(centre, 40, 28, 0.6, 120);
    for (auto& p : points) p += Eigen::Vector2d(noise(rng), noise(rng));
    const auto fit = FitEllipseDirect(points);
    ASSERT_TRUE(fit.has_value());
    sum += fit->centre - centre;
    spread += (fit->centre - centre).squaredNorm();
    major_sum += fit->semi_major - 40.0;
  }
  const Eigen::Vector2d bias = sum / kTrials;
  EXPECT_LT(bias.norm(), 0.003) << bias.transpose();
  EXPECT_LT(std::sqrt(spread / kTrials), 0.03);  // ~0.018 expected
  EXPECT_LT(std::abs(major_sum / kTrials), 0.01);
}

TEST(FitEllipseDirect, RefusesTooFewCollinearAndNonFinitePoints) {
  EXPECT_FALSE(FitEllipseDirect({}).has_value());
  EXPECT_FALSE(FitEllipseDirect(EllipsePoints({0, 0}, 5, 3, 0, 5)).has_value());
  std::vector<Eigen::Vector2d> line;
  for (int i = 0; i < 20; ++i) line.emplace_back(10.0 + i, 5.0 + 0.5 * i);
  EXPECT_FALSE(FitEllipseDirect(line).has_value());
  std::vector<Eigen::Vector2d> same(10, Eigen::Vector2d(3, 4));
  EXPECT_FALSE(FitEllipseDirect(same).has_value());
  auto points = EllipsePoints({0, 0}, 5, 3, 0, 10);
  points[3].x() = std::nan("");
  EXPECT_FALSE(FitEllipseDirect(points).has_value());
  // Points on a hyperbola: no ellipse satisfies them; the fit must not return one that
  // pretends to (it either refuses or returns a real ellipse).
  std::vector<Eigen::Vector2d> hyperbola;
  for (int i = -10; i <= 10; ++i) {
    if (i == 0) continue;
    hyperbola.emplace_back(i, 1.0 / i);
  }
  const auto fit = FitEllipseDirect(hyperbola);
  if (fit) {
    EXPECT_GT(fit->semi_minor, 0.0);
  }
}

// ---- The image of a 3D circle ---------------------------------------------------------------

TEST(ProjectedCircle, ConicMatchesProjectedRimAndItsCentreIsOffset) {
  const Eigen::Vector3d centre(0.03, -0.02, 0.45);
  const Eigen::Vector3d normal = Eigen::Vector3d(0.0, std::sin(0.5), -std::cos(0.5));  // 29° tilt
  const double r = 0.0045;
  const Eigen::Matrix3d q = internal::ProjectedCircleConic(centre, normal, r);
  const Eigen::Vector3d u = normal.unitOrthogonal();
  const Eigen::Vector3d v = normal.cross(u);
  std::vector<Eigen::Vector2d> image;
  for (int i = 0; i < 36; ++i) {
    const double t = 2 * kPi * i / 36;
    const Eigen::Vector3d x = centre + r * (std::cos(t) * u + std::sin(t) * v);
    const Eigen::Vector3d m(x.x() / x.z(), x.y() / x.z(), 1.0);
    EXPECT_NEAR(m.dot(q * m) / q.norm(), 0.0, 1e-12);
    image.push_back(m.head<2>());
  }
  const auto fit = FitEllipseDirect(image);
  ASSERT_TRUE(fit.has_value());
  const auto conic_centre = internal::ConicCentre(q);
  ASSERT_TRUE(conic_centre.has_value());
  EXPECT_NEAR((fit->centre - *conic_centre).norm(), 0.0, 1e-10);
  // The ellipse centre is not the projected circle centre. At f = 2500 px (the thesis camera),
  // this 4.5 mm rim at 450 mm tilted 29° is off by about f r^2 sin(2 tilt) / (2 Z^2) ~ 0.1 px.
  const Eigen::Vector2d offset = internal::EllipseCentreOffset(centre, normal, r);
  EXPECT_NEAR((*conic_centre - centre.head<2>() / centre.z() - offset).norm(), 0.0, 1e-15);
  const double offset_px = 2500.0 * offset.norm();
  EXPECT_GT(offset_px, 0.05);
  EXPECT_LT(offset_px, 0.2);
  // Facing the camera on the optical axis: no offset.
  EXPECT_LT(internal::EllipseCentreOffset({0, 0, 0.45}, {0, 0, -1}, r).norm(), 1e-15);
}

TEST(FitRimEllipse, RejectsOutliersAndWorksOnDistortedPoints) {
  const CameraModel camera(640, 512, Intrinsics{800, 800, 320, 256, 0},
                           Distortion{-0.2, 0.1, 0.0, 0.001, -0.0005});
  // A rim of ideal ellipse points, distorted to raw pixels, with 10 % gross outliers.
  const Eigen::Vector2d centre_ideal(450.0, 150.0);
  auto ideal = EllipsePoints(centre_ideal, 25, 18, 0.4, 90);
  std::vector<Eigen::Vector2d> raw;
  for (const auto& p : ideal) raw.push_back(internal::RawFromIdeal(camera, p));
  for (int i = 0; i < 9; ++i) {  // moved radially by 1..9 px: off the rim, never along it
    const Eigen::Vector2d p = ideal[i * 10];
    const Eigen::Vector2d moved =
        p + (p - centre_ideal).normalized() * (i % 2 ? 1.0 + i : -1.0 - i);
    raw[i * 10] = internal::RawFromIdeal(camera, moved);
  }
  const auto rim = internal::FitRimEllipse(camera, raw);
  ASSERT_TRUE(rim.has_value());
  EXPECT_EQ(rim->fit.points, 81);
  EXPECT_NEAR((rim->conic_ideal.centre - centre_ideal).norm(), 0.0, 1e-5);
  EXPECT_LT(rim->fit.residual_px, 1e-5);
  EXPECT_NEAR((rim->fit.centre_px - internal::RawFromIdeal(camera, centre_ideal)).norm(), 0.0,
              1e-5);
  // Round trip ideal <-> raw.
  EXPECT_NEAR((internal::IdealFromRaw(camera, raw[1]) - ideal[1]).norm(), 0.0, 1e-6);
  // Too few points.
  EXPECT_FALSE(internal::FitRimEllipse(camera, {raw.begin(), raw.begin() + 5}).has_value());
}

TEST(Eq59, WeightsFavourThePoseThatAgreesWithTheTriangulatedPoint) {
  const CameraModel camera(640, 512, Intrinsics{800, 800, 320, 256, 0});
  const StereoRig rig(camera, camera,
                      Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.1, 0, 0)));
  const Eigen::Vector3d p(0.01, 0.02, 0.45);
  const Pose a(Eigen::Matrix3d::Identity(), p + Eigen::Vector3d(0.0002, 0, 0));      // 0.2 mm off
  const Pose b_left(Eigen::Matrix3d::Identity(), p + Eigen::Vector3d(0, 0.001, 0));  // 1 mm off
  const Pose b = rig.right_from_left() * b_left;
  const internal::Eq59Weights w = internal::Eq59(rig, a, b, Eigen::Vector3d::Zero(), p);
  // 0.2 mm at 450 mm and f = 800 px: 0.356 px in each image.
  const double da = 2 * std::pow(800 * 0.0002 / 0.45, 2);
  const double db = 2 * std::pow(800 * 0.001 / 0.45, 2);
  EXPECT_NEAR(w.dist_a_px2, da, 1e-3 * da);
  EXPECT_NEAR(w.dist_b_px2, db, 1e-3 * db);
  EXPECT_NEAR(w.w_a / w.w_b, 25.0, 0.1);
}

TEST(Covariance, TriangulationJacobianAndComposition) {
  const CameraModel camera(640, 512, Intrinsics{800, 800, 320, 256, 0});
  const StereoRig rig(camera, camera,
                      Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.1, 0, 0)));
  const Eigen::Vector3d p(0.01, 0.02, 0.45);
  const auto l = rig.left().Project(p);
  const auto r = rig.right().Project(rig.right_from_left() * p);
  ASSERT_TRUE(l && r);
  const auto j = internal::TriangulationJacobian(rig, *l, *r);
  ASSERT_TRUE(j.has_value());
  // dZ / d(disparity) = -Z^2 / (f b) (Eq. 41): moving the right point right lowers the
  // disparity u_l - u_r and moves the point away.
  EXPECT_NEAR((*j)(2, 2), 0.45 * 0.45 / (800 * 0.1), 1e-3 * 0.45 * 0.45 / 80);
  // A pure rotation covariance moves a point at X by w x X.
  const Matrix6d c =
      internal::ComposeCovariance(Eigen::Matrix3d::Identity() * 1e-6, Eigen::Matrix3d::Zero(), p);
  const Pose pose(Eigen::Matrix3d::Identity(), p);
  const Eigen::Matrix2d projected =
      internal::ProjectedPointCovariance(camera, pose, c, Eigen::Vector3d::Zero());
  EXPECT_LT(projected.norm(), 1e-9);  // the anchor does not move
}

}  // namespace
}  // namespace waymark::detection
