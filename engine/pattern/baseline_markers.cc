// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/pattern/baseline_markers.h"

#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include "engine/core/errors.h"
#include "engine/pattern/bit_grid_pattern.h"
#include "engine/pattern/boards.h"

namespace waymark::pattern {
namespace {

struct Family {
  apriltag_family_t* family = tag36h11_create();
  Family() = default;
  Family(const Family&) = delete;
  Family& operator=(const Family&) = delete;
  ~Family() { tag36h11_destroy(family); }
};

const apriltag_family_t* SharedTag36h11() {
  static const Family family;
  return family.family;
}

// The OpenCV dictionary of that name (boards.h holds the one name table of OpenCV's).
cv::Ptr<cv::aruco::Dictionary> OpenCvDictionary(ArucoDictionary d) {
  const std::optional<int> id = ArucoDictionaryId(std::string(ArucoDictionaryName(d)));
  Require(id.has_value(), "ArUco dictionary without an OpenCV id");
  return cv::aruco::getPredefinedDictionary(*id);
}

constexpr ArucoDictionary kArucoDictionaries[] = {
    ArucoDictionary::k4x4_50, ArucoDictionary::k5x5_100, ArucoDictionary::k6x6_250};

}  // namespace

std::string_view AprilTagFamilyName(AprilTagFamily /*family*/) { return "tag36h11"; }

std::optional<AprilTagFamily> ParseAprilTagFamily(std::string_view name) {
  if (name == "tag36h11") return AprilTagFamily::kTag36h11;
  return std::nullopt;
}

std::vector<std::string> AprilTagFamilyNames() {
  return {std::string(AprilTagFamilyName(AprilTagFamily::kTag36h11))};
}

int AprilTagFamilySize(AprilTagFamily /*family*/) { return AprilTag36h11Count(); }

int AprilTag36h11Count() { return static_cast<int>(SharedTag36h11()->ncodes); }

PlanarPattern MakeAprilTagPattern(int id, double size_mm, double tolerance_mm, std::uint64_t seed) {
  const apriltag_family_t* family = SharedTag36h11();
  Require(id >= 0 && id < static_cast<int>(family->ncodes), "AprilTag 36h11 id must be 0.." +
                                                                std::to_string(family->ncodes - 1) +
                                                                ", got " + std::to_string(id));
  Require(size_mm > 0.0, "AprilTag size_mm must be > 0, got " + std::to_string(size_mm));
  // The cells as libapriltag's apriltag_to_image() lays them out (its image functions are not
  // exported): black everywhere, a one-cell white ring of side width_at_border + 2 (inside the
  // border for reversed-border families), and the code's bits (MSB first) white where set, at
  // (bit_x, bit_y) inside the black border.
  BitGrid grid;
  const int n = static_cast<int>(family->total_width);
  grid.cells = n;
  grid.black.assign(static_cast<std::size_t>(n * n), true);
  const int ring = static_cast<int>(family->width_at_border) + (family->reversed_border ? 0 : 2);
  const int ring_start = (n - ring) / 2;
  const auto set_white = [&](int row, int col) {
    grid.black[static_cast<std::size_t>(row * n + col)] = false;
  };
  for (int i = 0; i < ring - 1; ++i) {
    set_white(ring_start, ring_start + i);
    set_white(ring_start + i, ring_start + ring - 1);
    set_white(ring_start + ring - 1, ring_start + ring - 1 - i);
    set_white(ring_start + ring - 1 - i, ring_start);
  }
  const int border_start = (n - static_cast<int>(family->width_at_border)) / 2;
  const std::uint64_t code = family->codes[id];
  for (unsigned i = 0; i < family->nbits; ++i) {
    if ((code >> (family->nbits - i - 1)) & 1u) {
      set_white(static_cast<int>(family->bit_y[i]) + border_start,
                static_cast<int>(family->bit_x[i]) + border_start);
    }
  }
  // tag36h11: 10 cells, the black border spans the inner 8 (width_at_border).
  const int border_offset = (family->total_width - family->width_at_border) / 2;
  const double grid_side_mm = size_mm * family->total_width / family->width_at_border;
  return MakeBitGridMarker("apriltag_" + std::to_string(id), grid, grid_side_mm, border_offset, 1.0,
                           tolerance_mm, seed);
}

std::string_view ArucoDictionaryName(ArucoDictionary dictionary) {
  switch (dictionary) {
    case ArucoDictionary::k4x4_50:
      return "DICT_4X4_50";
    case ArucoDictionary::k5x5_100:
      return "DICT_5X5_100";
    case ArucoDictionary::k6x6_250:
      break;
  }
  return "DICT_6X6_250";
}

std::optional<ArucoDictionary> ParseArucoDictionary(std::string_view name) {
  for (const ArucoDictionary d : kArucoDictionaries) {
    if (ArucoDictionaryName(d) == name) return d;
  }
  return std::nullopt;
}

std::vector<std::string> SupportedArucoDictionaryNames() {
  std::vector<std::string> names;
  for (const ArucoDictionary d : kArucoDictionaries) names.emplace_back(ArucoDictionaryName(d));
  return names;
}

int ArucoDictionarySize(ArucoDictionary dictionary) {
  return OpenCvDictionary(dictionary)->bytesList.rows;
}

PlanarPattern MakeArucoPattern(ArucoDictionary dictionary, int id, double size_mm,
                               double tolerance_mm, std::uint64_t seed) {
  const auto dict = OpenCvDictionary(dictionary);
  Require(id >= 0 && id < dict->bytesList.rows, "ArUco id must be 0.." +
                                                    std::to_string(dict->bytesList.rows - 1) +
                                                    ", got " + std::to_string(id));
  Require(size_mm > 0.0, "ArUco size_mm must be > 0, got " + std::to_string(size_mm));
  const int n = dict->markerSize;
  const cv::Mat bits =
      cv::aruco::Dictionary::getBitsFromByteList(dict->bytesList.rowRange(id, id + 1), n);
  BitGrid grid;
  grid.cells = n + 2;  // one black border cell on each side
  for (int row = 0; row < n + 2; ++row) {
    for (int col = 0; col < n + 2; ++col) {
      const bool border = row == 0 || col == 0 || row == n + 1 || col == n + 1;
      grid.black.push_back(border || bits.at<unsigned char>(row - 1, col - 1) == 0);
    }
  }
  // Two cells of white quiet zone: with one, the sheet's own edge on a darker table is a square
  // so close to the marker's border that OpenCV keeps only the outer one of the two candidates
  // (minMarkerDistanceRate) and then fails to decode it.
  return MakeBitGridMarker("aruco_" + std::to_string(id), grid, size_mm, 0, 2.0, tolerance_mm,
                           seed);
}

}  // namespace waymark::pattern
