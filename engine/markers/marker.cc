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

const std::vector<MarkerType>& AllMarkerTypes() {
  static const std::vector<MarkerType> types = [] {
    std::vector<MarkerType> v;
    for (const auto& entry : kNames) v.push_back(entry.first);
    return v;
  }();
  return types;
}

}  // namespace waymark::markers
