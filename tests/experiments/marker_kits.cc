// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/marker_kits.h"

namespace waymark::experiments {

std::optional<MarkerKit> MakeMarkerKit(markers::MarkerType type) {
  switch (type) {
    default:
      return std::nullopt;
  }
}

std::vector<markers::MarkerType> AvailableMarkerTypes() {
  std::vector<markers::MarkerType> types;
  for (const markers::MarkerType t : markers::AllMarkerTypes()) {
    if (MakeMarkerKit(t)) types.push_back(t);
  }
  return types;
}

}  // namespace waymark::experiments
