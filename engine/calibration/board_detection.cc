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
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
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
  const ProblemCollector check{problems};
  check(min_corners >= 4, "min_corners", min_corners, "must be >= 4");
  check(classic_max_side_px >= 320, "classic_max_side_px", classic_max_side_px, "must be >= 320");
  check(subpix_half_window_px >= 1 && subpix_half_window_px <= 50, "subpix_half_window_px",
        subpix_half_window_px, "must be in [1, 50]");
  check(orientation_margin_deg >= 0.0 && orientation_margin_deg < 45.0, "orientation_margin_deg",
        orientation_margin_deg, "must be in [0, 45)");
  check(min_charuco_markers >= 1 && min_charuco_markers <= 2, "min_charuco_markers",
        min_charuco_markers, "must be 1 or 2");
  return problems;
}

namespace {

// OpenCV's classic detector, on a copy downscaled by the smallest integer factor that brings the
// longer side to at most max_side (INTER_AREA: pixel centre x of the copy is (x + 0.5) f - 0.5
// here). Returns the corners in full-resolution pixels and the factor, or nothing.
std::optional<std::vector<cv::Point2f>> FindClassic(const cv::Mat& grey, cv::Size pattern,
                                                    int max_side, int& factor, bool& board_seen) {
  factor = std::max(1, (std::max(grey.cols, grey.rows) + max_side - 1) / max_side);
  cv::Mat small = grey;
  if (factor > 1) {
    cv::resize(grey, small, cv::Size(grey.cols / factor, grey.rows / factor), 0, 0, cv::INTER_AREA);
  }
  std::vector<cv::Point2f> corners;
  const int flags =
      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK;
  board_seen = true;
  if (!cv::findChessboardCorners(small, pattern, corners, flags) ||
      static_cast<int>(corners.size()) != pattern.area()) {
    board_seen = cv::checkChessboard(small, pattern);
    return std::nullopt;
  }
  if (factor > 1) {
    const float f = static_cast<float>(factor);
    for (cv::Point2f& p : corners) p = (p + cv::Point2f(0.5f, 0.5f)) * f - cv::Point2f(0.5f, 0.5f);
  }
  return corners;
}

// cornerSubPix on each corner of the w x h grid, the window a quarter of the local square size
// (distance to the nearest grid neighbour) so that it never reaches a neighbouring corner, at most
// max_half px.
void RefineCorners(const cv::Mat& grey, int w, int h, int max_half,
                   std::vector<cv::Point2f>& corners) {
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
      const int half = std::clamp(static_cast<int>(0.25 * square), 2, max_half);
      std::vector<cv::Point2f> one = {p};
      cv::cornerSubPix(grey, one, cv::Size(half, half), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
      refined[static_cast<std::size_t>(i * w + j)] = one[0];
    }
  }
  corners = refined;
}

// One way OpenCV's grid (h rows i of w points j) may map onto the board's corners (rows r along
// y, columns c along x): optionally transposed (square grids only), then flipped.
struct GridMap {
  bool transpose = false;
  bool flip_r = false;
  bool flip_c = false;
  // Board (row, column) of OpenCV's (i, j) in a grid of rows x cols board corners.
  std::pair<int, int> operator()(int i, int j, int rows, int cols) const {
    int r = transpose ? j : i;
    int c = transpose ? i : j;
    if (flip_r) r = rows - 1 - r;
    if (flip_c) c = cols - 1 - c;
    return {r, c};
  }
};

struct Orientation {
  GridMap map;
  cv::Mat homography;     // board plane (m) -> image (px)
  Eigen::Vector2d x_dir;  // image direction of the board's +x axis at its centre (unit)
  double contrast = 0.0;  // grey level of the light minus the dark (-x, -y) corner square
  int corner_colour = 0;  // parity of the board square in OpenCV's first cell (0: dark)
};

cv::Point2d Project(const cv::Mat& hmg, const Eigen::Vector2d& p) {
  std::vector<cv::Point2d> in{{p.x(), p.y()}}, out;
  cv::perspectiveTransform(in, out, hmg);
  return out[0];
}

double AngleDeg(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return DegFromRad(std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)));
}

Eigen::Vector2d StatedDirection(ChessboardOrientation o) {
  switch (o) {
    case ChessboardOrientation::kXLeft:
      return {-1.0, 0.0};
    case ChessboardOrientation::kXUp:
      return {0.0, -1.0};
    case ChessboardOrientation::kXDown:
      return {0.0, 1.0};
    default:
      return {1.0, 0.0};  // x_right, and the first view of first_view
  }
}

std::string DirectionWords(ChessboardOrientation o) {
  switch (o) {
    case ChessboardOrientation::kXLeft:
      return "to the left";
    case ChessboardOrientation::kXUp:
      return "up";
    case ChessboardOrientation::kXDown:
      return "down";
    default:
      return "to the right";
  }
}

}  // namespace

BoardDetection DetectChessboard(const Image8& image, const ChessboardPlate& plate,
                                const BoardDetectionOptions& options,
                                const std::optional<Eigen::Vector2d>& previous_x_direction) {
  ThrowIfProblems("chessboard description", plate.Validate());
  ThrowIfProblems("board detection options", options.Validate());
  BoardDetection result;
  if (!UsableImage(image, result)) return result;
  const cv::Mat grey = Wrap(image);
  const int w = plate.squares_x - 1;
  const int h = plate.squares_y - 1;
  std::vector<cv::Point2f> corners;
  int factor = 1;
  bool board_seen = true;
  if (options.classic_first) {
    if (auto classic =
            FindClassic(grey, cv::Size(w, h), options.classic_max_side_px, factor, board_seen)) {
      corners = std::move(*classic);
      result.classic = true;
    }
  }
  if (!result.classic && options.sb_needs_check && !board_seen) {
    result.message = "chessboard not found: OpenCV sees no chessboard pattern of " +
                     std::to_string(w) + " x " + std::to_string(h) +
                     " inner corners in the image. Make sure the whole board is in the image, "
                     "sharp and evenly lit.";
    return result;
  }
  if (!result.classic) {
    factor = 1;
    const bool found = cv::findChessboardCornersSB(
        grey, cv::Size(w, h), corners, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY);
    if (!found || static_cast<int>(corners.size()) != w * h) {
      result.message = "chessboard not found: OpenCV found no " + std::to_string(w) + " x " +
                       std::to_string(h) +
                       " grid of inner corners. Make sure the whole board is "
                       "in the image, sharp and evenly lit.";
      return result;
    }
  }
  if (options.corner_subpix) {
    // Corners found on a downscaled copy are a pixel or two off at full resolution: a first pass
    // with a window that reaches them.
    if (factor > 1) {
      RefineCorners(grey, w, h, std::max(options.subpix_half_window_px, 2 * factor), corners);
    }
    RefineCorners(grey, w, h, options.subpix_half_window_px, corners);
  }
  // OpenCV's grid to board ids. Keep the maps with the printed face's handedness, then the ones
  // with the dark square at the (-x, -y) corner; a symmetric board leaves several.
  const auto at = [&](int i, int j) { return corners[static_cast<std::size_t>(i * w + j)]; };
  const std::vector<Eigen::Vector3d> points = plate.CornerPoints();
  const double sq = plate.square_m;
  const Eigen::Vector2d dark_centre = points[0].head<2>() - Eigen::Vector2d(sq / 2, sq / 2);
  const Eigen::Vector2d light_centre = dark_centre + Eigen::Vector2d(sq, 0.0);
  std::vector<Orientation> handed;
  for (int k = 0; k < (w == h ? 8 : 4); ++k) {
    Orientation o;
    o.map = GridMap{k >= 4, (k & 1) != 0, (k & 2) != 0};
    std::vector<cv::Point2d> from;
    std::vector<cv::Point2d> to;
    for (int i = 0; i < h; ++i) {
      for (int j = 0; j < w; ++j) {
        const auto [r, c] = o.map(i, j, h, w);
        const Eigen::Vector3d& p = points[static_cast<std::size_t>(r * w + c)];
        from.emplace_back(p.x(), p.y());
        to.emplace_back(at(i, j).x, at(i, j).y);
      }
    }
    o.homography = cv::findHomography(from, to, 0);
    if (o.homography.empty()) continue;
    // Handedness: board x and y must appear mirrored (negative image-space cross product).
    const cv::Point2d origin = Project(o.homography, {0.0, 0.0});
    const cv::Point2d ex = Project(o.homography, {sq, 0.0}) - origin;
    const cv::Point2d ey = Project(o.homography, {0.0, sq}) - origin;
    if (ex.x * ey.y - ex.y * ey.x >= 0.0) continue;
    o.x_dir = Eigen::Vector2d(ex.x, ex.y).normalized();
    const double pixels_per_square = std::sqrt(std::abs(ex.x * ey.y - ex.y * ey.x));
    const double dark =
        MeanGrey(grey, Project(o.homography, dark_centre), 0.25 * pixels_per_square);
    const double light =
        MeanGrey(grey, Project(o.homography, light_centre), 0.25 * pixels_per_square);
    o.contrast = dark < 0.0 || light < 0.0 ? 0.0 : light - dark;
    // The square between OpenCV's first four corners: board square (c_min + 1, r_min + 1), dark
    // when r_min + c_min is even (boards.h).
    const auto [r0, c0] = o.map(0, 0, h, w);
    const auto [r1, c1] = o.map(1, 1, h, w);
    o.corner_colour = (std::min(r0, r1) + std::min(c0, c1)) % 2;
    handed.push_back(o);
  }
  // Maps that colour the grid alike cannot be told apart by the squares.
  std::vector<Orientation> candidates;
  bool all_alike = !handed.empty();
  for (const Orientation& o : handed) all_alike &= o.corner_colour == handed[0].corner_colour;
  if (all_alike) {
    candidates = handed;
  } else {
    const Orientation* best = nullptr;
    for (const Orientation& o : handed) {
      if (o.contrast > 0.0 && (best == nullptr || o.contrast > best->contrast)) best = &o;
    }
    if (best != nullptr) {
      for (const Orientation& o : handed) {
        if (o.corner_colour == best->corner_colour) candidates.push_back(o);
      }
    }
  }
  if (candidates.empty()) {
    result.message =
        "chessboard grid found, but its orientation is ambiguous (the corner squares "
        "are not visible or show no contrast); keep the board's border in the image";
    result.rejected.push_back({Eigen::Vector2d(corners[0].x, corners[0].y),
                               "corner grid whose dark (-x, -y) square was not found"});
    return result;
  }
  std::size_t chosen = 0;
  if (candidates.size() > 1) {
    // Symmetric board: the orientation whose x axis is closest to the reference direction.
    const ChessboardOrientation rule = plate.EffectiveOrientation();
    Eigen::Vector2d reference = StatedDirection(rule);
    // The first view of first_view has nothing to agree with, so any x axis will do there.
    bool must_agree = true;
    if (rule != ChessboardOrientation::kFirstView) {
      result.orientation = "the plate file (x axis " + DirectionWords(rule) + ")";
    } else if (previous_x_direction && previous_x_direction->norm() > 0.5) {
      reference = *previous_x_direction;
      result.orientation = "the previous view";
    } else {
      result.orientation = "the first view (x axis taken towards the image's right)";
      must_agree = false;
    }
    std::vector<double> angles;
    for (const Orientation& o : candidates) angles.push_back(AngleDeg(o.x_dir, reference));
    chosen =
        static_cast<std::size_t>(std::min_element(angles.begin(), angles.end()) - angles.begin());
    // Halfway between two orientations: 90 degrees (180° symmetry) or 45 (90°).
    const double halfway = 0.5 * plate.SymmetryDeg();
    if (must_agree && angles[chosen] > halfway - options.orientation_margin_deg) {
      result.message =
          "chessboard found, but its orientation is undecided: the board looks the same turned "
          "by " +
          std::to_string(plate.SymmetryDeg()) + " degrees and its x axis is " +
          Fixed(angles[chosen], 0) + " degrees off the reference (" + result.orientation +
          "; undecided beyond " + Fixed(halfway - options.orientation_margin_deg, 0) +
          "). Left out; turn the board less between views, or state \"orientation\" in the "
          "plate file.";
      result.rejected.push_back(
          {Eigen::Vector2d(corners[0].x, corners[0].y), "corner grid of undecided orientation"});
      return result;
    }
  } else {
    result.orientation = "the printed dark corner square";
  }
  const Orientation& o = candidates[chosen];
  result.x_direction = o.x_dir;
  for (int i = 0; i < h; ++i) {
    for (int j = 0; j < w; ++j) {
      const auto [r, c] = o.map(i, j, h, w);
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
  if (candidates.size() > 1) result.message += "; oriented by " + result.orientation;
  return result;
}

BoardDetection DetectCharuco(const Image8& image, const CharucoPlate& plate,
                             const BoardDetectionOptions& options) {
  ThrowIfProblems("ChArUco description", plate.Validate());
  ThrowIfProblems("board detection options", options.Validate());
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
                           const PlateDetectionOptions& circle_options,
                           const std::optional<Eigen::Vector2d>& previous_x_direction) {
  switch (plate.kind) {
    case PlateKind::kChessboard:
      return DetectChessboard(image, plate.chessboard, board_options, previous_x_direction);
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

PlateDetector::PlateDetector(PlateDescription plate, BoardDetectionOptions board_options,
                             PlateDetectionOptions circle_options)
    : plate_(std::move(plate)),
      board_options_(std::move(board_options)),
      circle_options_(std::move(circle_options)) {}

BoardDetection PlateDetector::Detect(const Image8& image) {
  BoardDetection d =
      DetectPlate(image, plate_, board_options_, circle_options_, previous_x_direction_);
  if (d.found && plate_.kind == PlateKind::kChessboard) previous_x_direction_ = d.x_direction;
  return d;
}

std::string PlateDetector::OrientationText() const {
  return plate_.kind == PlateKind::kChessboard ? plate_.chessboard.OrientationText() : "";
}

}  // namespace waymark::calibration
