// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One place that builds the detector of a marker type with its default settings (CLI, GUI,
// experiments). Types whose detector does not exist yet give a failure message instead.

#include <memory>
#include <string>
#include <vector>

#include "engine/markers/marker.h"

namespace waymark::markers {

struct DetectorRequest {
  MarkerType type = MarkerType::kArtmBinocular;
  double size_mm = 60.0;   // outer side of the marker's dark square, mm
  std::vector<int> ids;    // trained / expected ids; empty: every id the type has
};

struct DetectorResult {
  std::unique_ptr<MarkerDetector> detector;  // null on failure
  std::string failure;                       // "no detector for fpm yet"
};

DetectorResult MakeDetector(const DetectorRequest& request);

}  // namespace waymark::markers
