// SPDX-License-Identifier: GPL-3.0-or-later
// Unit tests of the parts of plate detection that need no rendered image: the ellipse fit and the
// perspective-bias correction. Detection on simulated images is tested in tests/integration.

#include "engine/calibration/plate_detection.h"

#include <gtest/gtest.h>

#include <random>

#include "engine/core/units.h"
#include "engine/geometry/rotation.h"

namespace waymark::calibration {
namespace {

std::vector<Eigen::Vector2d> EllipsePoints(const Ellipse& e, int n, double noise,
                                           std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, noise);
  std::vector<Eigen::Vector2d> points;
  const Eigen::Rotation2Dd r(e.angle_rad);
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * kPi * k / n;
    points.push_back(e.centre +
                     r * Eigen::Vector2d(e.semi_major * std::cos(a), e.semi_minor * std::sin(a)) +
                     Eigen::Vector2d(g(rng), g(rng)));
  }
  return points;
}

TEST(FitEllipse, ExactPointsGiveTheEllipse) {
  Ellipse truth;
  truth.centre = {1283.417, 991.209};  // far from the origin: conditioning matters
  truth.semi_major = 17.3;
  truth.semi_minor = 11.8;
  truth.angle_rad = 0.61;
  const auto fit = FitEllipse(EllipsePoints(truth, 64, 0.0, 1));
  ASSERT_TRUE(fit.has_value());
  EXPECT_LT((fit->centre - truth.centre).norm(), 1e-9);
  EXPECT_NEAR(fit->semi_major, truth.semi_major, 1e-9);
  EXPECT_NEAR(fit->semi_minor, truth.semi_minor, 1e-9);
  EXPECT_NEAR(std::remainder(fit->angle_rad - truth.angle_rad, kPi), 0.0, 1e-9);
  EXPECT_LT(fit->rms, 1e-9);
}

TEST(FitEllipse, NoisyPointsCentreErrorMatchesNoise) {
  Ellipse truth;
  truth.centre = {400.0, 300.0};
  truth.semi_major = 9.0;
  truth.semi_minor = 7.0;
  double sum2 = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const auto fit = FitEllipse(EllipsePoints(truth, 64, 0.05, 100 + trial));
    ASSERT_TRUE(fit.has_value());
    sum2 += (fit->centre - truth.centre).squaredNorm();
  }
  // Centre of a circle fit from n points with noise sigma: ~sigma * sqrt(2/n) per axis.
  const double rms = std::sqrt(sum2 / 200 / 2.0);
  EXPECT_LT(rms, 2.0 * 0.05 * std::sqrt(2.0 / 64));
  EXPECT_GT(rms, 0.3 * 0.05 * std::sqrt(2.0 / 64));
}

TEST(FitEllipse, DegenerateInputIsRejected) {
  EXPECT_FALSE(FitEllipse({{0, 0}, {1, 1}, {2, 2}}).has_value());
  std::vector<Eigen::Vector2d> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(i, 2.0 * i);
  EXPECT_FALSE(FitEllipse(line).has_value());
}

TEST(PerspectiveBias, CorrectionRecoversTheProjectedCentre) {
  // A tilted plate: the ellipse centre of a mark's image is off its projected centre.
  const CameraModel camera(2560, 2048, Intrinsics{2500, 2500, 1279.5, 1023.5},
                           Distortion{-0.12, 0.09, 0, 0, 0});
  const CirclePlate plate;
  const Pose camera_from_plate(RotationFromEuler({RadFromDeg(35), RadFromDeg(-20), 0.3}),
                               Eigen::Vector3d(0.08, -0.05, 0.45));
  PlateDetection detection;
  const auto centres = plate.MarkCentres();
  double worst_bias = 0.0;
  for (int id = 0; id < plate.MarkCount(); ++id) {
    // What a perfect detector measures: the centre of the projected rim's ellipse.
    std::vector<Eigen::Vector2d> rim;
    for (int k = 0; k < 256; ++k) {
      const double a = 2.0 * kPi * k / 256;
      rim.push_back(
          *camera.Project(camera_from_plate *
                          (centres[id] + 0.003125 * Eigen::Vector3d(std::cos(a), std::sin(a), 0))));
    }
    DetectedMark mark;
    mark.id = id;
    mark.ellipse_centre_px = FitEllipse(rim)->centre;
    mark.centre_px = mark.ellipse_centre_px;
    worst_bias = std::max(
        worst_bias,
        (mark.ellipse_centre_px - *camera.Project(camera_from_plate * centres[id])).norm());
    detection.marks.push_back(mark);
  }
  EXPECT_GT(worst_bias, 0.02);  // the bias is real at this tilt
  CorrectMarkCentres(detection, plate, camera, camera_from_plate);
  for (const DetectedMark& m : detection.marks) {
    EXPECT_TRUE(m.perspective_corrected);
    EXPECT_LT((m.centre_px - *camera.Project(camera_from_plate * centres[m.id])).norm(), 2e-3)
        << m.id;
  }
}

TEST(PlateDetection, BlankImageIsNotAPlate) {
  const Image8 blank(320, 256, 200);
  const PlateDetection d = DetectCirclePlate(blank, CirclePlate{});
  EXPECT_FALSE(d.found);
  EXPECT_NE(d.message.find("no dark square frame"), std::string::npos) << d.message;
  EXPECT_FALSE(DetectCirclePlate(Image8(), CirclePlate{}).found);
  PlateDetectionOptions bad;
  bad.rays = 3;
  EXPECT_THROW(DetectCirclePlate(blank, CirclePlate{}, bad), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::calibration
