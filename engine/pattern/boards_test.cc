// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/boards.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "engine/core/units.h"

namespace waymark::pattern {
namespace {

bool HasProblem(const std::vector<std::string>& problems, const std::string& field) {
  for (const auto& p : problems) {
    if (p.rfind(field + ":", 0) == 0) return true;
  }
  return false;
}

TEST(Chessboard, SquaresAlternateWithTheDarkOneAtMinusXMinusY) {
  ChessboardOptions o;
  o.tolerance_mm = 0.0;
  const PlanarPattern b = MakeChessboard(o, 1);
  const double sq = MFromMm(o.square_mm);
  const Eigen::Vector2d origin(-4.5 * sq, -3.0 * sq);
  for (int r = 0; r < o.squares_y; ++r) {
    for (int c = 0; c < o.squares_x; ++c) {
      const auto v = b.Reflectance(origin + Eigen::Vector2d((c + 0.5) * sq, (r + 0.5) * sq));
      ASSERT_TRUE(v.has_value());
      EXPECT_DOUBLE_EQ(*v, (r + c) % 2 == 0 ? o.dark_reflectance : o.light_reflectance)
          << r << " " << c;
    }
  }
  // The margin is light, the extent ends after it.
  EXPECT_DOUBLE_EQ(*b.Reflectance(origin - Eigen::Vector2d(0.005, 0.005)), o.light_reflectance);
  EXPECT_FALSE(b.Reflectance(origin - Eigen::Vector2d(0.011, 0.0)).has_value());
  // Inner corners: 8 x 5, named by row and column, at the square corners.
  EXPECT_EQ(b.feature_points().size(), 40u);
  const auto corner = b.FindFeaturePoint("corner_4_7");
  ASSERT_TRUE(corner.has_value());
  EXPECT_NEAR(corner->nominal.x(), origin.x() + 8 * sq, 1e-12);
  EXPECT_NEAR(corner->nominal.y(), origin.y() + 5 * sq, 1e-12);
  const auto points = ChessboardCornerPoints(o.squares_x, o.squares_y, sq);
  EXPECT_NEAR((points[4 * 8 + 7].head<2>() - corner->nominal).norm(), 0.0, 1e-12);
}

TEST(Chessboard, ManufacturedCornersStayWithinTheToleranceAndSquaresStayClosed) {
  ChessboardOptions o;
  o.tolerance_mm = 0.2;  // large, so the offsets are measurable
  const PlanarPattern b = MakeChessboard(o, 7);
  double max_pair_error = 0.0;
  double max_offset = 0.0;
  const auto& f = b.feature_points();
  for (std::size_t i = 0; i < f.size(); ++i) {
    max_offset = std::max(max_offset, (f[i].truth - f[i].nominal).norm());
    for (std::size_t j = i + 1; j < f.size(); ++j) {
      const double nominal = (f[i].nominal - f[j].nominal).norm();
      const double truth = (f[i].truth - f[j].truth).norm();
      max_pair_error = std::max(max_pair_error, std::abs(truth - nominal));
    }
  }
  EXPECT_GT(max_offset, 0.01 * MFromMm(o.tolerance_mm));  // something moved
  EXPECT_LE(max_offset, 0.5 * MFromMm(o.tolerance_mm) + 1e-12);
  EXPECT_LE(max_pair_error, MFromMm(o.tolerance_mm) + 1e-12);
  // Each true corner is where four squares meet: two dark diagonal neighbours, two light.
  for (const auto& p : f) {
    const double e = 1e-4;
    const double a = *b.Reflectance(p.truth + Eigen::Vector2d(-e, -e));
    const double c = *b.Reflectance(p.truth + Eigen::Vector2d(e, e));
    const double d1 = *b.Reflectance(p.truth + Eigen::Vector2d(e, -e));
    const double d2 = *b.Reflectance(p.truth + Eigen::Vector2d(-e, e));
    EXPECT_EQ(a, c) << p.name;
    EXPECT_EQ(d1, d2) << p.name;
    EXPECT_NE(a, d1) << p.name;
  }
}

TEST(Chessboard, BadOptionsNameTheirFields) {
  ChessboardOptions o;
  o.squares_y = 2;  // fewer than 3 squares
  o.square_mm = -1.0;
  o.tolerance_mm = -0.1;
  const auto problems = o.Validate();
  EXPECT_TRUE(HasProblem(problems, "squares_y"));
  EXPECT_TRUE(HasProblem(problems, "square_mm"));
  EXPECT_TRUE(HasProblem(problems, "tolerance_mm"));
  try {
    MakeChessboard(o, 1);
    FAIL() << "bad options were accepted";
  } catch (const std::invalid_argument& e) {
    // Every problem in the one message, not only the first.
    const std::string what = e.what();
    EXPECT_NE(what.find("squares_y"), std::string::npos) << what;
    EXPECT_NE(what.find("square_mm"), std::string::npos) << what;
    EXPECT_NE(what.find("tolerance_mm"), std::string::npos) << what;
  }
}

TEST(Chessboard, SameParityBoardsAreAcceptedAndLookTheSameTurnedBy180Degrees) {
  ChessboardOptions o;
  o.squares_x = 12;
  o.squares_y = 8;
  o.tolerance_mm = 0.0;
  EXPECT_TRUE(o.Validate().empty());
  EXPECT_TRUE(ChessboardSymmetric(12, 8));
  EXPECT_TRUE(ChessboardSymmetric(7, 9));
  EXPECT_FALSE(ChessboardSymmetric(9, 6));
  const PlanarPattern b = MakeChessboard(o, 1);
  EXPECT_EQ(b.feature_points().size(), 77u);
  const double sq = MFromMm(o.square_mm);
  for (int r = 0; r < o.squares_y; ++r) {
    for (int c = 0; c < o.squares_x; ++c) {
      const Eigen::Vector2d p(-6.0 * sq + (c + 0.5) * sq, -4.0 * sq + (r + 0.5) * sq);
      EXPECT_EQ(*b.Reflectance(p), *b.Reflectance(-p)) << r << " " << c;
    }
  }
  // The 9 x 6 board does not: its (-x, -y) square is dark, the (+x, +y) one light.
  const PlanarPattern odd = MakeChessboard(ChessboardOptions{}, 1);
  const Eigen::Vector2d corner_square(-4.0 * sq, -2.5 * sq);
  EXPECT_NE(*odd.Reflectance(corner_square), *odd.Reflectance(-corner_square));
}

TEST(Charuco, MarkersSitInTheLightSquaresAndCornersAreShared) {
  CharucoOptions o;
  o.tolerance_mm = 0.0;
  const PlanarPattern b = MakeCharucoBoard(o, 1);
  const double sq = MFromMm(o.square_mm);
  const double ml = MFromMm(o.marker_mm);
  const Eigen::Vector2d origin(-2.5 * sq, -3.5 * sq);
  int dark_squares = 0;
  int marker_squares = 0;
  for (int r = 0; r < o.squares_y; ++r) {
    for (int c = 0; c < o.squares_x; ++c) {
      const Eigen::Vector2d lo = origin + Eigen::Vector2d(c * sq, r * sq);
      // Between the marker and the square edge: dark square or light surround of a marker.
      const double ring = *b.Reflectance(lo + Eigen::Vector2d(0.25 * (sq - ml), 0.5 * sq));
      // The marker's black border.
      const double border =
          *b.Reflectance(lo + Eigen::Vector2d(0.5 * (sq - ml) + 0.3 * ml / 6, 0.5 * sq));
      if (ring == o.dark_reflectance) {
        ++dark_squares;
        EXPECT_EQ(border, o.dark_reflectance);
        EXPECT_EQ((r + c) % 2, 0) << r << " " << c;  // OpenCV 4.6: dark where x % 2 == y % 2
      } else {
        ++marker_squares;
        EXPECT_EQ(border, o.dark_reflectance);
      }
    }
  }
  EXPECT_EQ(marker_squares, CharucoMarkerCount(o.squares_x, o.squares_y));
  EXPECT_EQ(dark_squares + marker_squares, o.squares_x * o.squares_y);
  EXPECT_EQ(b.feature_points().size(), 24u);
  // Each light cell of a 4x4 marker is one bit; 17 markers carry distinct codes, so the boards'
  // shape lists differ per marker (not all blank).
  EXPECT_GT(b.shapes().size(), static_cast<std::size_t>(dark_squares + 2 * marker_squares));
}

TEST(Charuco, BadOptionsNameTheirFields) {
  CharucoOptions o;
  o.dictionary = "DICT_9X9_1";
  o.marker_mm = 40.0;  // larger than the square
  auto problems = o.Validate();
  EXPECT_TRUE(HasProblem(problems, "dictionary"));
  EXPECT_TRUE(HasProblem(problems, "marker_mm"));
  CharucoOptions big;
  big.squares_x = 12;
  big.squares_y = 12;  // 72 markers, DICT_4X4_50 has 50
  problems = big.Validate();
  ASSERT_TRUE(HasProblem(problems, "dictionary")) << problems.size();
  EXPECT_THROW(MakeCharucoBoard(big, 1), std::invalid_argument);
  EXPECT_EQ(ArucoDictionarySize("DICT_4X4_50"), 50);
  EXPECT_EQ(ArucoDictionarySize("nonsense"), 0);
  CharucoOptions april;
  april.squares_x = 8;
  april.squares_y = 9;  // 36 markers, DICT_APRILTAG_25h9 has 35
  april.dictionary = "DICT_APRILTAG_25h9";
  problems = april.Validate();
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("DICT_APRILTAG_25h9 has too few markers for the board (needs 36)"),
            std::string::npos)
      << problems[0];
}

TEST(Charuco, AprilTagDictionariesAreKnownAndRendered) {
  EXPECT_EQ(ArucoDictionarySize("DICT_APRILTAG_16h5"), 30);
  EXPECT_EQ(ArucoDictionarySize("DICT_APRILTAG_25h9"), 35);
  EXPECT_EQ(ArucoDictionarySize("DICT_APRILTAG_36h10"), 2320);
  EXPECT_EQ(ArucoDictionarySize("DICT_APRILTAG_36h11"), 587);
  CharucoOptions o;
  o.dictionary = "DICT_APRILTAG_36h11";
  o.tolerance_mm = 0.0;
  ASSERT_TRUE(o.Validate().empty());
  const PlanarPattern april = MakeCharucoBoard(o, 1);
  o.dictionary = "DICT_6X6_50";  // same bit count, other codes
  const PlanarPattern aruco = MakeCharucoBoard(o, 1);
  EXPECT_EQ(april.feature_points().size(), 24u);
  // The marker cells of 6 x 6-bit markers: a light cell of one and a dark one of the other
  // somewhere, so the AprilTag codes are really drawn.
  const double sq = MFromMm(o.square_mm);
  const double cell = MFromMm(o.marker_mm) / 8.0;
  int differing = 0;
  for (int r = 0; r < o.squares_y; ++r) {
    for (int c = 0; c < o.squares_x; ++c) {
      const Eigen::Vector2d centre(-2.5 * sq + (c + 0.5) * sq, -3.5 * sq + (r + 0.5) * sq);
      for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) {
          const Eigen::Vector2d p = centre + cell * Eigen::Vector2d(j - 2.5, i - 2.5);
          if (*april.Reflectance(p) != *aruco.Reflectance(p)) ++differing;
        }
      }
    }
  }
  EXPECT_GT(differing, 50);
}

}  // namespace
}  // namespace waymark::pattern
