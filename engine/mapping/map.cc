// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/mapping/map.h"

#include <algorithm>

namespace waymark::mapping {

std::string MarkerKey::ToString() const {
  return std::string(markers::MarkerTypeName(type)) + " " + std::to_string(id);
}

const char* ToString(MapKind kind) {
  switch (kind) {
    case MapKind::kMarkerToObject:
      return "m2o";
    case MapKind::kMarkerToMarker:
      return "m2m";
  }
  return "?";
}

const char* ToString(RelationMethod method) {
  switch (method) {
    case RelationMethod::kViewMean:
      return "view-mean";
    case RelationMethod::kJoint:
      return "joint";
  }
  return "?";
}

const MarkerRelation* MarkerMap::Find(const MarkerKey& marker) const {
  const auto it = std::lower_bound(
      relations.begin(), relations.end(), marker,
      [](const MarkerRelation& r, const MarkerKey& key) { return r.marker < key; });
  return it != relations.end() && it->marker == marker ? &*it : nullptr;
}

std::vector<MarkerKey> MarkerMap::Markers() const {
  std::vector<MarkerKey> keys;
  keys.reserve(relations.size());
  for (const MarkerRelation& r : relations) keys.push_back(r.marker);
  return keys;
}

}  // namespace waymark::mapping
