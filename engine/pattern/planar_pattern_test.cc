// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/planar_pattern.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/units.h"

namespace waymark::pattern {
namespace {

TEST(ShapeTest, ContainmentOfEveryKind) {
  const Shape disc = Circle({0.01, 0.0}, 0.005, 0.1);
  EXPECT_TRUE(disc.Contains({0.014, 0.0}));
  EXPECT_FALSE(disc.Contains({0.0151, 0.0}));
  const Shape ring = Ring({0.0, 0.0}, 0.002, 0.004, 0.1);
  EXPECT_FALSE(ring.Contains({0.001, 0.0}));
  EXPECT_TRUE(ring.Contains({0.003, 0.0}));
  EXPECT_FALSE(ring.Contains({0.0041, 0.0}));
  // Quarter sector from 90° to 180° (second quadrant), wrapping handled.
  const Shape sector = Sector({0.0, 0.0}, 0.0, 0.01, kPi / 2.0, kPi, 0.1);
  EXPECT_TRUE(sector.Contains({-0.005, 0.005}));
  EXPECT_FALSE(sector.Contains({0.005, 0.005}));
  EXPECT_FALSE(sector.Contains({-0.005, -0.005}));
  const Shape wrap = Sector({0.0, 0.0}, 0.0, 0.01, 1.5 * kPi, 0.25 * kPi, 0.1);
  EXPECT_TRUE(wrap.Contains({0.005, -0.001}));
  EXPECT_TRUE(wrap.Contains({0.005, 0.001}));
  EXPECT_FALSE(wrap.Contains({-0.005, 0.001}));
  // Non-convex polygon (an L).
  const Shape l = Polygon({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}, 0.5);
  EXPECT_TRUE(l.Contains({0.5, 1.5}));
  EXPECT_FALSE(l.Contains({1.5, 1.5}));
  EXPECT_TRUE(l.Contains({1.5, 0.5}));
}

TEST(ShapeTest, BadShapesAreRejected) {
  EXPECT_THROW(Circle({0, 0}, -1.0, 0.5), std::invalid_argument);
  EXPECT_THROW(Circle({0, 0}, 1.0, 1.5), std::invalid_argument);
  EXPECT_THROW(Ring({0, 0}, 2.0, 1.0, 0.5), std::invalid_argument);
  EXPECT_THROW(Polygon({{0, 0}, {1, 0}}, 0.5), std::invalid_argument);
}

TEST(PlanarPatternTest, LaterShapesPaintOverEarlierOnesAndExtentIsRespected) {
  PlanarPattern p("p", {-1, -1}, {1, 1}, 0.9);
  p.Add(Circle({0, 0}, 0.5, 0.1));
  p.Add(Circle({0, 0}, 0.2, 0.7));
  int region = -2;
  EXPECT_DOUBLE_EQ(*p.Evaluate({0.0, 0.0}, region), 0.7);
  EXPECT_EQ(region, 1);
  EXPECT_DOUBLE_EQ(*p.Evaluate({0.3, 0.0}, region), 0.1);
  EXPECT_EQ(region, 0);
  EXPECT_DOUBLE_EQ(*p.Evaluate({0.8, 0.0}, region), 0.9);
  EXPECT_EQ(region, -1);
  EXPECT_FALSE(p.Reflectance({1.2, 0.0}).has_value());
  // The acceleration grid gives the same answers as the linear scan.
  PlanarPattern grid = p;
  grid.Prepare();
  for (double x = -0.99; x < 1.0; x += 0.0137) {
    for (double y = -0.99; y < 1.0; y += 0.0191) {
      EXPECT_EQ(*grid.Reflectance({x, y}), *p.Reflectance({x, y}));
    }
  }
}

TEST(CalibrationPlateTest, LayoutMatchesTheThesisPlate) {
  CalibrationPlateOptions o;
  o.tolerance_mm = 0.0;
  const PlanarPattern plate = MakeCalibrationPlate(o, 1);
  // 49 marks + 4 plate points.
  EXPECT_EQ(plate.feature_points().size(), 53U);
  const auto p0 = *plate.FindFeaturePoint("P0");
  const auto p1 = *plate.FindFeaturePoint("P1");
  const auto p3 = *plate.FindFeaturePoint("P3");
  EXPECT_NEAR(MmFromM((p1.truth - p0.truth).norm()), 112.5, 1e-9);
  EXPECT_NEAR(MmFromM((p3.truth - p1.truth).norm()), 112.5, 1e-9);
  const auto m00 = *plate.FindFeaturePoint("mark_0_0");
  const auto m01 = *plate.FindFeaturePoint("mark_0_1");
  EXPECT_NEAR(MmFromM((m01.truth - m00.truth).norm()), 12.5, 1e-9);
  // Mark centre is dark, between marks is light, frame is dark, orientation triangle only at P0.
  EXPECT_LT(*plate.Reflectance(m00.truth), 0.1);
  EXPECT_GT(*plate.Reflectance((m00.truth + m01.truth) / 2.0), 0.8);
  EXPECT_LT(*plate.Reflectance({0.0, MFromMm(-56.0)}), 0.1);
  const double inside = MFromMm(56.25 - 3.125 - 1.0);
  EXPECT_LT(*plate.Reflectance({-inside, -inside}), 0.1);  // triangle at P0
  EXPECT_GT(*plate.Reflectance({inside, inside}), 0.8);    // no triangle at P3
  EXPECT_GT(*plate.Reflectance({inside, -inside}), 0.8);
}

TEST(CalibrationPlateTest, ToleranceMovesFeaturesWithinBoundAndKeepsTruth) {
  CalibrationPlateOptions o;  // ±0.03 mm
  const PlanarPattern a = MakeCalibrationPlate(o, 7);
  const PlanarPattern b = MakeCalibrationPlate(o, 7);
  const PlanarPattern c = MakeCalibrationPlate(o, 8);
  double max_pair_error = 0.0;
  double max_offset = 0.0;
  bool any_difference = false;
  const auto& pa = a.feature_points();
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pa[i].truth, b.feature_points()[i].truth);  // deterministic
    if (pa[i].truth != c.feature_points()[i].truth) any_difference = true;
    max_offset = std::max(max_offset, (pa[i].truth - pa[i].nominal).norm());
    for (std::size_t j = 0; j < i; ++j) {
      const double nominal = (pa[i].nominal - pa[j].nominal).norm();
      const double truth = (pa[i].truth - pa[j].truth).norm();
      max_pair_error = std::max(max_pair_error, std::abs(truth - nominal));
    }
  }
  EXPECT_TRUE(any_difference);
  EXPECT_LE(MmFromM(max_pair_error), 0.03);
  EXPECT_GT(MmFromM(max_pair_error), 0.015);  // the tolerance is actually used
  EXPECT_LE(MmFromM(max_offset), 0.015 + 1e-12);
  // The drawn mark sits at the true position, not at the nominal one.
  const auto m = *a.FindFeaturePoint("mark_3_3");
  const auto& disc = a.shapes()[static_cast<std::size_t>(5 + 3 * 7 + 3)];
  EXPECT_EQ(disc.center, m.truth);
  EXPECT_EQ(a.nominal_shapes()[static_cast<std::size_t>(5 + 3 * 7 + 3)].center, m.nominal);
}

TEST(CalibrationPlateTest, BadOptionsNameTheField) {
  CalibrationPlateOptions o;
  o.pitch_mm = -1.0;
  o.rows = 1;
  const auto problems = o.Validate();
  ASSERT_GE(problems.size(), 2U);
  EXPECT_NE(problems[0].find("rows"), std::string::npos);
  EXPECT_NE(problems[1].find("pitch_mm: must be > 0, got -1"), std::string::npos);
  EXPECT_THROW(MakeCalibrationPlate(o, 1), std::invalid_argument);
}

TEST(SquareMarkerTest, HasCornersAndIdDependentCell) {
  const PlanarPattern a = MakeSquareMarker(5, 60.0, 0.0, 1);
  const PlanarPattern b = MakeSquareMarker(6, 60.0, 0.0, 1);
  EXPECT_NEAR(
      MmFromM(
          (a.FindFeaturePoint("corner_1")->truth - a.FindFeaturePoint("corner_0")->truth).norm()),
      60.0, 1e-9);
  int differing = 0;
  for (double x = -0.017; x < 0.018; x += 0.002) {
    for (double y = -0.017; y < 0.018; y += 0.002) {
      if (*a.Reflectance({x, y}) != *b.Reflectance({x, y})) ++differing;
    }
  }
  EXPECT_GT(differing, 0);
}

}  // namespace
}  // namespace waymark::pattern
