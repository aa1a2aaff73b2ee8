// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/marker.h"

#include <array>
#include <utility>

namespace waymark::markers {
namespace {

constexpr std::array<std::pair<MarkerType, std::string_view>, 6> kNames = {{
    {MarkerType::kArtmMono, "artm-m"},
    {MarkerType::kArtmBinocular, "artm-b"},
    {MarkerType::kQrcm, "qrcm"},
    {MarkerType::kFpm, "fpm"},
    {MarkerType::kAprilTag, "apriltag"},
    {MarkerType::kAruco, "aruco"},
}};

}  // namespace

std::string_view MarkerTypeName(MarkerType type) {
  for (const auto& [t, name] : kNames) {
    if (t == type) return name;
  }
  return "unknown";
}

std::optional<MarkerType> ParseMarkerType(std::string_view name) {
  for (const auto& [t, n] : kNames) {
    if (n == name) return t;
  }
  return std::nullopt;
}

MarkerLayout SquareCornerLayout(MarkerType type, int id, double size_m) {
  MarkerLayout layout;
  layout.type = type;
  layout.id = id;
  layout.size_m = size_m;
  const double h = 0.5 * size_m;
  layout.points = {
      {"corner_0", {-h, -h}}, {"corner_1", {h, -h}}, {"corner_2", {h, h}}, {"corner_3", {-h, h}}};
  return layout;
}

const std::vector<MarkerType>& AllMarkerTypes() {
  static const std::vector<MarkerType> types = [] {
    std::vector<MarkerType> v;
    for (const auto& entry : kNames) v.push_back(entry.first);
    return v;
  }();
  return types;
}

}  // namespace waymark::markers
