// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What an experiment needs to put one marker type in front of the simulated cameras: its
// detector (the MarkerDetector interface, the code under test), the vector pattern of one marker
// (the same geometry the detector expects and the sheet printer prints) and the four ids of the
// thesis's measurement plate (A, B, F, G for ARTM; Code1..4 for QRCM; 5..8 for FPM).

#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "engine/markers/marker.h"
#include "engine/pattern/planar_pattern.h"

namespace waymark::experiments {

struct MarkerKit {
  markers::MarkerType type = markers::MarkerType::kFpm;
  std::shared_ptr<const markers::MarkerDetector> detector;
  // Nominal (exactly printed) pattern of marker `id` in its marker frame MCS (centre at the
  // origin, z = 0, visible towards +z), metres.
  std::function<pattern::PlanarPattern(int id)> make_marker;
  std::vector<int> plate_ids;  // four ids, in plate order A, B, F, G (top-left, top-right,
                               // bottom-left, bottom-right)
  bool binocular = true;       // false: pose from the left image alone (ARTM-M, DetectMono)
};

// The kit of `type` when its detector is part of this build, nullopt otherwise. Pixel sizes in
// the detectors' options (smallest feature expected) are scaled from the full 2560-px sensor to
// `image_width_px` (experiments and tests at reduced resolution keep the field of view).
// Markers are 60 mm (outer black square), printed exactly: the plate adds the print error.
std::optional<MarkerKit> MakeMarkerKit(markers::MarkerType type, int image_width_px = 2560);
// Types whose detectors are part of this build.
std::vector<markers::MarkerType> AvailableMarkerTypes();

}  // namespace waymark::experiments
