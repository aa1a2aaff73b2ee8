// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The one place that builds the detector of a marker type with its default settings (CLI, GUI,
// experiments): every MarkerType has one. The detectors' pixel-size limits are set for the
// thesis's 2560 px wide sensor and scale with the width of the images to be searched, so the
// same request works on a smaller simulator rendering.

#include <memory>
#include <string>
#include <vector>

#include "engine/markers/marker.h"

namespace waymark::markers {

struct DetectorRequest {
  MarkerType type = MarkerType::kArtmBinocular;  // which detector
  double size_mm = 60.0;                         // outer side of the marker's dark square, mm
  std::vector<int> ids;       // trained / expected ids; empty: every id the type has
  int image_width_px = 2560;  // width of the images to be searched, px (pixel limits scale)

  // Every problem of the request, "field: rule, got value" (ids outside the type's range too).
  std::vector<std::string> Validate() const;
};

struct DetectorResult {
  std::unique_ptr<MarkerDetector> detector;  // null when the request is not valid
  std::string failure;  // every problem of the request, "; "-joined; empty on success
};

// The detector of `request.type`. ARTM and QRCM are trained with `ids` (their detectors take
// them); for FPM, AprilTag and ArUco a marker of another id is reported as a rejected candidate
// ("id 9 is not among the requested ids"). Without ids the detector is the type's own class
// (FpmDetector, ...), so it can be cast to it.
DetectorResult MakeDetector(const DetectorRequest& request);

}  // namespace waymark::markers
