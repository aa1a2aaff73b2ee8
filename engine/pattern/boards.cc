// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/boards.h"

#include <cmath>
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <utility>

#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::pattern {
namespace {

const std::vector<std::pair<std::string, int>>& Dictionaries() {
  static const std::vector<std::pair<std::string, int>> kAll = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
      {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
      {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
      {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
      {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
      {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
      {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},
      {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11},
  };
  return kAll;
}

// Per-vertex manufacturing offsets of a (nx + 1) x (ny + 1) grid of squares of side `square`
// whose (-x, -y) corner is `origin`, interpolated bilinearly inside each square (clamped to the
// nearest square outside the grid), so shared corners stay shared.
std::function<Eigen::Vector2d(const Eigen::Vector2d&)> GridWarp(int nx, int ny, double square,
                                                                const Eigen::Vector2d& origin,
                                                                double tolerance_m,
                                                                std::uint64_t seed) {
  std::vector<Eigen::Vector2d> offsets(static_cast<std::size_t>((nx + 1) * (ny + 1)));
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    Random rng(MixSeed(seed, i));
    const double r = 0.5 * tolerance_m * std::sqrt(rng.Uniform());
    const double a = rng.Uniform(0.0, 2.0 * kPi);
    offsets[i] = {r * std::cos(a), r * std::sin(a)};
  }
  return [=](const Eigen::Vector2d& p) -> Eigen::Vector2d {
    const Eigen::Vector2d g = (p - origin) / square;
    const int cx = std::clamp(static_cast<int>(std::floor(g.x())), 0, nx - 1);
    const int cy = std::clamp(static_cast<int>(std::floor(g.y())), 0, ny - 1);
    const double fx = std::clamp(g.x() - cx, 0.0, 1.0);
    const double fy = std::clamp(g.y() - cy, 0.0, 1.0);
    const auto at = [&](int x, int y) {
      return offsets[static_cast<std::size_t>(y * (nx + 1) + x)];
    };
    const Eigen::Vector2d o = (1 - fy) * ((1 - fx) * at(cx, cy) + fx * at(cx + 1, cy)) +
                              fy * ((1 - fx) * at(cx, cy + 1) + fx * at(cx + 1, cy + 1));
    return p + o;
  };
}

void AddCornerPoints(PlanarPattern& p, int squares_x, int squares_y, double square_m) {
  const auto corners = ChessboardCornerPoints(squares_x, squares_y, square_m);
  for (int r = 0; r + 1 < squares_y; ++r) {
    for (int c = 0; c + 1 < squares_x; ++c) {
      p.AddFeaturePoint("corner_" + std::to_string(r) + "_" + std::to_string(c),
                        corners[static_cast<std::size_t>(r * (squares_x - 1) + c)].head<2>(), -1);
    }
  }
}

}  // namespace

bool ChessboardSymmetric(int squares_x, int squares_y) { return (squares_x + squares_y) % 2 == 0; }

std::vector<std::string> ChessboardOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(squares_x >= 3 && squares_x <= 100, "squares_x", squares_x, "must be in [3, 100]");
  check(squares_y >= 3 && squares_y <= 100, "squares_y", squares_y, "must be in [3, 100]");
  check(square_mm > 0.0, "square_mm", square_mm, "must be > 0");
  check(margin_mm >= 0.0, "margin_mm", margin_mm, "must be >= 0");
  check(light_reflectance >= 0.0 && light_reflectance <= 1.0, "light_reflectance",
        light_reflectance, "must be in [0, 1]");
  check(dark_reflectance >= 0.0 && dark_reflectance <= 1.0, "dark_reflectance", dark_reflectance,
        "must be in [0, 1]");
  check(tolerance_mm >= 0.0, "tolerance_mm", tolerance_mm, "must be >= 0");
  return problems;
}

std::vector<Eigen::Vector3d> ChessboardCornerPoints(int squares_x, int squares_y, double square_m) {
  std::vector<Eigen::Vector3d> points;
  const double x0 = -0.5 * squares_x * square_m;
  const double y0 = -0.5 * squares_y * square_m;
  for (int r = 0; r + 1 < squares_y; ++r) {
    for (int c = 0; c + 1 < squares_x; ++c) {
      points.emplace_back(x0 + (c + 1) * square_m, y0 + (r + 1) * square_m, 0.0);
    }
  }
  return points;
}

PlanarPattern MakeChessboard(const ChessboardOptions& o, std::uint64_t seed,
                             const std::string& name) {
  ThrowIfProblems("chessboard", o.Validate());
  const double sq = MFromMm(o.square_mm);
  const double m = MFromMm(o.margin_mm);
  const Eigen::Vector2d half(0.5 * o.squares_x * sq, 0.5 * o.squares_y * sq);
  PlanarPattern board(name, -half - Eigen::Vector2d(m, m), half + Eigen::Vector2d(m, m),
                      o.light_reflectance);
  for (int r = 0; r < o.squares_y; ++r) {
    for (int c = 0; c < o.squares_x; ++c) {
      if ((r + c) % 2 != 0) continue;
      const Eigen::Vector2d lo = -half + Eigen::Vector2d(c * sq, r * sq);
      board.Add(Rectangle(lo, lo + Eigen::Vector2d(sq, sq), o.dark_reflectance));
    }
  }
  AddCornerPoints(board, o.squares_x, o.squares_y, sq);
  PlanarPattern built = board.MakeWarped(
      MFromMm(o.tolerance_mm),
      GridWarp(o.squares_x, o.squares_y, sq, -half, MFromMm(o.tolerance_mm), seed));
  built.Prepare();
  return built;
}

std::vector<std::string> ArucoDictionaryNames() {
  std::vector<std::string> names;
  for (const auto& [name, id] : Dictionaries()) names.push_back(name);
  return names;
}

std::optional<int> ArucoDictionaryId(const std::string& name) {
  for (const auto& [known, id] : Dictionaries()) {
    if (known == name) return id;
  }
  return std::nullopt;
}

int ArucoDictionarySize(const std::string& name) {
  const auto id = ArucoDictionaryId(name);
  if (!id) return 0;
  return cv::aruco::getPredefinedDictionary(*id)->bytesList.rows;
}

int CharucoMarkerCount(int squares_x, int squares_y) { return squares_x * squares_y / 2; }

std::vector<std::string> CharucoOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(squares_x >= 3 && squares_x <= 100, "squares_x", squares_x, "must be in [3, 100]");
  check(squares_y >= 3 && squares_y <= 100, "squares_y", squares_y, "must be in [3, 100]");
  check(square_mm > 0.0, "square_mm", square_mm, "must be > 0");
  check(marker_mm > 0.0 && marker_mm < square_mm, "marker_mm", marker_mm,
        "must be > 0 and smaller than square_mm");
  const int size = ArucoDictionarySize(dictionary);
  if (size == 0) {
    problems.push_back("dictionary: must be one of " + Join(ArucoDictionaryNames(), ", ") +
                       ", got \"" + dictionary + "\"");
  } else if (squares_x >= 3 && squares_y >= 3) {
    const int needed = CharucoMarkerCount(squares_x, squares_y);
    check(needed <= size, "dictionary", size,
          dictionary + " has too few markers for the board (needs " + std::to_string(needed) + ")");
  }
  check(margin_mm >= 0.0, "margin_mm", margin_mm, "must be >= 0");
  check(light_reflectance >= 0.0 && light_reflectance <= 1.0, "light_reflectance",
        light_reflectance, "must be in [0, 1]");
  check(dark_reflectance >= 0.0 && dark_reflectance <= 1.0, "dark_reflectance", dark_reflectance,
        "must be in [0, 1]");
  check(tolerance_mm >= 0.0, "tolerance_mm", tolerance_mm, "must be >= 0");
  return problems;
}

PlanarPattern MakeCharucoBoard(const CharucoOptions& o, std::uint64_t seed,
                               const std::string& name) {
  ThrowIfProblems("ChArUco board", o.Validate());
  const double sq = MFromMm(o.square_mm);
  const double ml = MFromMm(o.marker_mm);
  const double m = MFromMm(o.margin_mm);
  const Eigen::Vector2d half(0.5 * o.squares_x * sq, 0.5 * o.squares_y * sq);
  PlanarPattern board(name, -half - Eigen::Vector2d(m, m), half + Eigen::Vector2d(m, m),
                      o.light_reflectance);
  // OpenCV decides which light square holds which marker id; the geometry is computed here in
  // double precision from the square each marker lies in (OpenCV's frame: origin at the (-x, -y)
  // corner of the squares, same axes as ours).
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(*ArucoDictionaryId(o.dictionary));
  const cv::Ptr<cv::aruco::CharucoBoard> cv_board = cv::aruco::CharucoBoard::create(
      o.squares_x, o.squares_y, static_cast<float>(sq), static_cast<float>(ml), dictionary);
  std::vector<int> marker_of_square(static_cast<std::size_t>(o.squares_x * o.squares_y), -1);
  for (std::size_t i = 0; i < cv_board->objPoints.size(); ++i) {
    const auto& c = cv_board->objPoints[i];
    const double cx = 0.25 * (c[0].x + c[1].x + c[2].x + c[3].x);
    const double cy = 0.25 * (c[0].y + c[1].y + c[2].y + c[3].y);
    const int col = static_cast<int>(std::floor(cx / sq));
    const int row = static_cast<int>(std::floor(cy / sq));
    Require(col >= 0 && row >= 0 && col < o.squares_x && row < o.squares_y,
            "OpenCV's ChArUco layout put a marker outside the board");
    marker_of_square[static_cast<std::size_t>(row * o.squares_x + col)] = cv_board->ids[i];
  }
  const int bits = dictionary->markerSize;
  const double cell = ml / (bits + 2);
  for (int r = 0; r < o.squares_y; ++r) {
    for (int c = 0; c < o.squares_x; ++c) {
      const Eigen::Vector2d lo = -half + Eigen::Vector2d(c * sq, r * sq);
      const int id = marker_of_square[static_cast<std::size_t>(r * o.squares_x + c)];
      if (id < 0) {
        board.Add(Rectangle(lo, lo + Eigen::Vector2d(sq, sq), o.dark_reflectance));
        continue;
      }
      // The marker: a dark square with its light bits on top. Bit image row 0 is the marker's
      // top edge (its corners 0 and 1), which lies towards +y.
      const Eigen::Vector2d mlo = lo + Eigen::Vector2d(0.5 * (sq - ml), 0.5 * (sq - ml));
      board.Add(Rectangle(mlo, mlo + Eigen::Vector2d(ml, ml), o.dark_reflectance));
      cv::Mat image;
      cv::aruco::drawMarker(dictionary, id, bits + 2, image, 1);
      for (int i = 0; i < bits + 2; ++i) {
        for (int j = 0; j < bits + 2; ++j) {
          if (image.at<std::uint8_t>(i, j) < 128) continue;
          const Eigen::Vector2d cell_lo = mlo + Eigen::Vector2d(j * cell, ml - (i + 1) * cell);
          board.Add(Rectangle(cell_lo, cell_lo + Eigen::Vector2d(cell, cell), o.light_reflectance));
        }
      }
    }
  }
  AddCornerPoints(board, o.squares_x, o.squares_y, sq);
  PlanarPattern built = board.MakeWarped(
      MFromMm(o.tolerance_mm),
      GridWarp(o.squares_x, o.squares_y, sq, -half, MFromMm(o.tolerance_mm), seed));
  built.Prepare();
  return built;
}

}  // namespace waymark::pattern
