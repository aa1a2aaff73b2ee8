// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/board_detection.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/pattern/boards.h"

namespace waymark::calibration {
namespace {

cv::Mat Wrap(const Image8& image) {
  return cv::Mat(image.height, image.width, CV_8UC1,
                 const_cast<std::uint8_t*>(image.pixels.data()));
}

bool UsableImage(const Image8& image, BoardDetection& result) {
  if (image.width < 16 || image.height < 16 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height) {
    result.message = "the image is empty or its size does not match its pixel buffer";
    return false;
  }
  return true;
}

// Mean grey level in a small disc around p (bilinear samples); -1 outside the image.
double MeanGrey(const cv::Mat& grey, const cv::Point2d& p, double radius) {
  double sum = 0.0;
  int n = 0;
  for (int dy = -2; dy <= 2; ++dy) {
    for (int dx = -2; dx <= 2; ++dx) {
      const double x = p.x + radius * dx / 2.0;
      const double y = p.y + radius * dy / 2.0;
      const int x0 = static_cast<int>(std::floor(x));
      const int y0 = static_cast<int>(std::floor(y));
      if (x0 < 0 || y0 < 0 || x0 + 1 >= grey.cols || y0 + 1 >= grey.rows) continue;
      const double fx = x - x0;
      const double fy = y - y0;
      const auto at = [&](int u, int v) {
        return static_cast<double>(grey.at<std::uint8_t>(v, u));
      };
      sum += (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
             fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
      ++n;
    }
  }
  return n > 0 ? sum / n : -1.0;
}

std::string Position(const cv::Point2f& p) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << "(" << p.x << ", " << p.y << ")";
  return s.str();
}

void SortById(PlateObservation& obs) {
  std::vector<std::size_t> order(obs.point_ids.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return obs.point_ids[a] < obs.point_ids[b]; });
  PlateObservation sorted;
  for (const std::size_t i : order) {
    sorted.point_ids.push_back(obs.point_ids[i]);
    sorted.pixels.push_back(obs.pixels[i]);
  }
  obs = std::move(sorted);
}

}  // namespace

std::vector<std::string> BoardDetectionOptions::Validate() const {
  std::vector<std::string> problems;
  if (min_corners < 4) {
    problems.push_back("min_corners = " + std::to_string(min_corners) + ": must be >= 4");
  }
  if (subpix_half_window_px < 1 || subpix_half_window_px > 50) {
    problems.push_back("subpix_half_window_px = " + std::to_string(subpix_half_window_px) +
                       ": must be in [1, 50]");
  }
  if (min_charuco_markers < 1 || min_charuco_markers > 2) {
    problems.push_back("min_charuco_markers = " + std::to_string(min_charuco_markers) +
                       ": must be 1 or 2");
  }
  return problems;
}

BoardDetection DetectChessboard(const Image8& image, const ChessboardPlate& plate,
                                const BoardDetectionOptions& options) {
  if (const auto problems = plate.Validate(); !problems.empty()) {
    ThrowInvalidArgument("chessboard description: " + problems.front());
  }
  if (const auto problems = options.Validate(); !problems.empty()) {
    ThrowInvalidArgument("board detection options: " + problems.front());
  }
  BoardDetection result;
  if (!UsableImage(image, result)) return result;
  const cv::Mat grey = Wrap(image);
  const int w = plate.squares_x - 1;
  const int h = plate.squares_y - 1;
  std::vector<cv::Point2f> corners;
  const bool found = cv::findChessboardCornersSB(
      grey, cv::Size(w, h), corners, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY);
  if (!found || static_cast<int>(corners.size()) != w * h) {
    result.message = "chessboard not found: OpenCV found no " + std::to_string(w) + " x " +
                     std::to_string(h) +
                     " grid of inner corners. Make sure the whole board is "
                     "in the image, sharp and evenly lit.";
    return result;
  }
  if (options.corner_subpix) {
    // Window: a quarter of the local square size (distance to the nearest grid neighbour), so
    // that it never reaches a neighbouring corner.
    std::vector<cv::Point2f> refined = corners;
    for (int i = 0; i < h; ++i) {
      for (int j = 0; j < w; ++j) {
        const cv::Point2f p = corners[static_cast<std::size_t>(i * w + j)];
        double square = 1e300;
        for (const auto& [di, dj] :
             {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
          if (i + di < 0 || i + di >= h || j + dj < 0 || j + dj >= w) continue;
          square = std::min(
              square, static_cast<double>(
                          cv::norm(corners[static_cast<std::size_t>((i + di) * w + j + dj)] - p)));
        }
        const int half =
            std::clamp(static_cast<int>(0.25 * square), 2, options.subpix_half_window_px);
        std::vector<cv::Point2f> one = {p};
        cv::cornerSubPix(
            grey, one, cv::Size(half, half), cv::Size(-1, -1),
            cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
        refined[static_cast<std::size_t>(i * w + j)] = one[0];
      }
    }
    corners = refined;
  }
  // OpenCV's grid (i along its rows of w points, j along them) to board ids. Keep the
  // hypotheses with the printed face's handedness, then pick the one with the dark square at
  // the (-x, -y) corner.
  const auto at = [&](int i, int j) { return corners[static_cast<std::size_t>(i * w + j)]; };
  const std::vector<Eigen::Vector3d> points = plate.CornerPoints();
  struct Hypothesis {
    bool flip_i;
    bool flip_j;
  };
  const Hypothesis hypotheses[4] = {{false, false}, {true, true}, {true, false}, {false, true}};
  const double sq = plate.square_m;
  const Eigen::Vector2d dark_centre = points[0].head<2>() - Eigen::Vector2d(sq / 2, sq / 2);
  const Eigen::Vector2d light_centre = dark_centre + Eigen::Vector2d(sq, 0.0);
  int chosen = -1;
  double chosen_contrast = 0.0;
  for (int k = 0; k < 4; ++k) {
    // Board id of OpenCV's (i, j): row R along y, column C along x.
    const auto id = [&](int i, int j) {
      const int r = hypotheses[k].flip_i ? h - 1 - i : i;
      const int c = hypotheses[k].flip_j ? w - 1 - j : j;
      return r * w + c;
    };
    std::vector<cv::Point2d> from;
    std::vector<cv::Point2d> to;
    for (int i = 0; i < h; ++i) {
      for (int j = 0; j < w; ++j) {
        const Eigen::Vector3d& p = points[static_cast<std::size_t>(id(i, j))];
        from.emplace_back(p.x(), p.y());
        to.emplace_back(at(i, j).x, at(i, j).y);
      }
    }
    const cv::Mat hmg = cv::findHomography(from, to, 0);
    if (hmg.empty()) continue;
    // Handedness: board x and y must appear mirrored (negative image-space cross product).
    const auto project = [&](const Eigen::Vector2d& p) {
      std::vector<cv::Point2d> in{{p.x(), p.y()}}, out;
      cv::perspectiveTransform(in, out, hmg);
      return out[0];
    };
    const cv::Point2d o = project({0.0, 0.0});
    const cv::Point2d ex = project({sq, 0.0}) - o;
    const cv::Point2d ey = project({0.0, sq}) - o;
    if (ex.x * ey.y - ex.y * ey.x >= 0.0) continue;
    const double pixels_per_square = std::sqrt(std::abs(ex.x * ey.y - ex.y * ey.x));
    const double dark = MeanGrey(grey, project(dark_centre), 0.25 * pixels_per_square);
    const double light = MeanGrey(grey, project(light_centre), 0.25 * pixels_per_square);
    if (dark < 0.0 || light < 0.0) continue;
    if (light - dark > chosen_contrast) {
      chosen_contrast = light - dark;
      chosen = k;
    }
  }
  if (chosen < 0) {
    result.message =
        "chessboard grid found, but its orientation is ambiguous (the corner squares "
        "are not visible or show no contrast); keep the board's border in the image";
    result.rejected.push_back({Eigen::Vector2d(corners[0].x, corners[0].y),
                               "corner grid whose dark (-x, -y) square was not found"});
    return result;
  }
  for (int i = 0; i < h; ++i) {
    for (int j = 0; j < w; ++j) {
      const int r = hypotheses[chosen].flip_i ? h - 1 - i : i;
      const int c = hypotheses[chosen].flip_j ? w - 1 - j : j;
      result.observation.point_ids.push_back(r * w + c);
      result.observation.pixels.emplace_back(at(i, j).x, at(i, j).y);
    }
  }
  SortById(result.observation);
  if (static_cast<int>(result.observation.point_ids.size()) < options.min_corners) {
    result.message = "chessboard too small: " + std::to_string(w * h) + " corners (need " +
                     std::to_string(options.min_corners) + ")";
    result.observation = {};
    return result;
  }
  result.found = true;
  result.message = "chessboard found: " + std::to_string(w * h) + " of " +
                   std::to_string(plate.CornerCount()) + " corners";
  return result;
}

BoardDetection DetectCharuco(const Image8& image, const CharucoPlate& plate,
                             const BoardDetectionOptions& options) {
  if (const auto problems = plate.Validate(); !problems.empty()) {
    ThrowInvalidArgument("ChArUco description: " + problems.front());
  }
  if (const auto problems = options.Validate(); !problems.empty()) {
    ThrowInvalidArgument("board detection options: " + problems.front());
  }
  BoardDetection result;
  if (!UsableImage(image, result)) return result;
  const cv::Mat grey = Wrap(image);
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(*pattern::ArucoDictionaryId(plate.dictionary));
  const cv::Ptr<cv::aruco::CharucoBoard> board = cv::aruco::CharucoBoard::create(
      plate.squares_x, plate.squares_y, static_cast<float>(plate.square_m),
      static_cast<float>(plate.marker_m), dictionary);
  const int board_markers = static_cast<int>(board->ids.size());
  const cv::Ptr<cv::aruco::DetectorParameters> parameters = cv::aruco::DetectorParameters::create();
  parameters->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;  // the corners are refined
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<std::vector<cv::Point2f>> not_markers;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(grey, dictionary, marker_corners, marker_ids, parameters, not_markers);
  for (const auto& quad : not_markers) {
    const cv::Point2f c = 0.25f * (quad[0] + quad[1] + quad[2] + quad[3]);
    result.rejected.push_back(
        {Eigen::Vector2d(c.x, c.y),
         "square at " + Position(c) + " whose bits match no marker of " + plate.dictionary});
  }
  // Markers of the dictionary that this board does not carry (another board, a stray marker).
  std::vector<std::vector<cv::Point2f>> kept_corners;
  std::vector<int> kept_ids;
  for (std::size_t i = 0; i < marker_ids.size(); ++i) {
    if (marker_ids[i] >= 0 && marker_ids[i] < board_markers) {
      kept_corners.push_back(marker_corners[i]);
      kept_ids.push_back(marker_ids[i]);
    } else {
      const auto& q = marker_corners[i];
      const cv::Point2f c = 0.25f * (q[0] + q[1] + q[2] + q[3]);
      result.rejected.push_back(
          {Eigen::Vector2d(c.x, c.y), "marker " + std::to_string(marker_ids[i]) + " at " +
                                          Position(c) + " is not on this board (ids 0.." +
                                          std::to_string(board_markers - 1) + ")"});
    }
  }
  result.markers = static_cast<int>(kept_ids.size());
  if (kept_ids.empty()) {
    result.message = "ChArUco board not found: no marker of " + plate.dictionary +
                     " with an id of this board was decoded. Check the dictionary in the plate "
                     "file and that the markers are sharp.";
    return result;
  }
  std::vector<cv::Point2f> charuco_corners;
  std::vector<int> charuco_ids;
  cv::aruco::interpolateCornersCharuco(kept_corners, kept_ids, grey, board, charuco_corners,
                                       charuco_ids, cv::noArray(), cv::noArray(),
                                       options.min_charuco_markers);
  // OpenCV 4.6's interpolateCornersCharuco shifts its cornerSubPix result by +0.5 px in x and y
  // (opencv_contrib PR 3024; opencv issue 25539, fixed upstream in PR 28380). cornerSubPix
  // converges to the saddle point in absolute coordinates, so the corners are refined again
  // here, each with a window that stays clear of the nearest marker corner (also a corner).
  for (std::size_t i = 0; i < charuco_corners.size(); ++i) {
    double nearest = 1e300;
    for (const auto& quad : kept_corners) {
      for (const cv::Point2f& q : quad) {
        nearest = std::min(nearest, static_cast<double>(cv::norm(q - charuco_corners[i])));
      }
    }
    const int half = std::clamp(static_cast<int>(0.5 * nearest), 2, options.subpix_half_window_px);
    std::vector<cv::Point2f> one = {charuco_corners[i]};
    cv::cornerSubPix(grey, one, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
    charuco_corners[i] = one[0];
  }
  for (std::size_t i = 0; i < charuco_ids.size(); ++i) {
    result.observation.point_ids.push_back(charuco_ids[i]);
    result.observation.pixels.emplace_back(charuco_corners[i].x, charuco_corners[i].y);
  }
  SortById(result.observation);
  const int n = static_cast<int>(result.observation.point_ids.size());
  if (n < options.min_corners) {
    result.message = "ChArUco board: " + std::to_string(result.markers) + " markers but only " +
                     std::to_string(n) + " corners (need " + std::to_string(options.min_corners) +
                     "); bring more of the board into the image";
    result.observation = {};
    return result;
  }
  result.found = true;
  result.message = "ChArUco board found: " + std::to_string(n) + " of " +
                   std::to_string(plate.CornerCount()) + " corners from " +
                   std::to_string(result.markers) + " markers";
  return result;
}

BoardDetection DetectPlate(const Image8& image, const PlateDescription& plate,
                           const BoardDetectionOptions& board_options,
                           const PlateDetectionOptions& circle_options) {
  switch (plate.kind) {
    case PlateKind::kChessboard:
      return DetectChessboard(image, plate.chessboard, board_options);
    case PlateKind::kCharuco:
      return DetectCharuco(image, plate.charuco, board_options);
    case PlateKind::kCircleMarks:
      break;
  }
  const PlateDetection d = DetectCirclePlate(image, plate.circle, circle_options);
  BoardDetection result;
  result.found = d.found;
  result.message = d.message;
  result.rejected = d.rejected;
  if (d.found) result.observation = d.ToObservation();
  return result;
}

}  // namespace waymark::calibration
