// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/marker_kits.h"

#include <algorithm>

#include "engine/markers/apriltag_detector.h"
#include "engine/markers/artm_detector.h"
#include "engine/markers/aruco_detector.h"
#include "engine/markers/fpm_detector.h"
#include "engine/markers/qrcm_detector.h"
#include "engine/pattern/artm_marker.h"
#include "engine/pattern/fpm_pattern.h"
#include "engine/pattern/qrcm_marker.h"

namespace waymark::experiments {
namespace {

constexpr double kMarkerSizeMm = 60.0;

MarkerKit FpmKit(int image_width_px) {
  markers::FpmDetectorOptions o;
  o.marker_size_m = kMarkerSizeMm / 1000.0;
  // A sub-marker disc is 0.28 S = 16.8 mm: ~93 px at 450 mm and ~47 px at 900 mm on the full
  // sensor; the default 40 px lower bound is kept in proportion on smaller images.
  o.min_submarker_diameter_px =
      std::max(12.0, o.min_submarker_diameter_px * image_width_px / 2560.0);
  o.max_submarker_diameter_px *= image_width_px / 2560.0;
  MarkerKit kit;
  kit.type = markers::MarkerType::kFpm;
  kit.detector = std::make_shared<markers::FpmDetector>(o);
  kit.make_marker = [](int id) { return pattern::MakeFpmMarker(id, kMarkerSizeMm, 0.0, 0); };
  kit.plate_ids = {5, 6, 7, 8};  // Figure 108
  return kit;
}

// ARTM-M and ARTM-B: one detector with the thesis's settings per type (ARToolKit's line-fit
// corners for the monocular pose, Eq. 65 refinement for the binocular one), trained with the
// four plate ids only, as the thesis trained its patterns A, B, F, G (ids 0, 1, 5, 6).
MarkerKit ArtmKit(markers::MarkerType type) {
  markers::ArtmDetectorOptions o = markers::ArtmDetectorOptions::ForType(type);
  o.marker_size_mm = kMarkerSizeMm;
  o.ids = {0, 1, 5, 6};
  MarkerKit kit;
  kit.type = type;
  kit.detector = std::make_shared<markers::ArtmDetector>(o);
  kit.make_marker = [](int id) {
    pattern::ArtmMarkerOptions m;
    m.size_mm = kMarkerSizeMm;
    return pattern::MakeArtmMarker(id, m, 0);
  };
  kit.plate_ids = o.ids;
  kit.binocular = type == markers::MarkerType::kArtmBinocular;
  return kit;
}

MarkerKit QrcmKit(int image_width_px) {
  markers::QrcmDetectorOptions o;
  o.marker_size_mm = kMarkerSizeMm;
  o.ids = {1, 2, 3, 4};  // Code1..Code4 (Figure 104)
  const double scale = image_width_px / 2560.0;
  o.min_area_px = std::max(100.0, o.min_area_px * scale * scale);
  MarkerKit kit;
  kit.type = markers::MarkerType::kQrcm;
  kit.detector = std::make_shared<markers::QrcmDetector>(o);
  kit.make_marker = [](int id) {
    pattern::QrcmMarkerOptions m;
    m.size_mm = kMarkerSizeMm;
    return pattern::MakeQrcmMarker(id, m, 0);
  };
  kit.plate_ids = o.ids;
  return kit;
}

MarkerKit AprilTagKit() {
  markers::AprilTagDetectorOptions o;
  o.marker_size_m = kMarkerSizeMm / 1000.0;
  MarkerKit kit;
  kit.type = markers::MarkerType::kAprilTag;
  kit.detector = std::make_shared<markers::AprilTagDetector>(o);
  kit.make_marker = [](int id) { return markers::MakeAprilTagPattern(id, kMarkerSizeMm, 0.0, 0); };
  kit.plate_ids = {0, 1, 2, 3};
  return kit;
}

MarkerKit ArucoKit() {
  markers::ArucoDetectorOptions o;
  o.marker_size_m = kMarkerSizeMm / 1000.0;
  MarkerKit kit;
  kit.type = markers::MarkerType::kAruco;
  kit.detector = std::make_shared<markers::ArucoDetector>(o);
  const markers::ArucoDictionary dictionary = o.dictionary;
  kit.make_marker = [dictionary](int id) {
    return markers::MakeArucoPattern(dictionary, id, kMarkerSizeMm, 0.0, 0);
  };
  kit.plate_ids = {0, 1, 2, 3};
  return kit;
}

}  // namespace

std::optional<MarkerKit> MakeMarkerKit(markers::MarkerType type, int image_width_px) {
  switch (type) {
    case markers::MarkerType::kArtmMono:
    case markers::MarkerType::kArtmBinocular:
      return ArtmKit(type);
    case markers::MarkerType::kQrcm:
      return QrcmKit(image_width_px);
    case markers::MarkerType::kFpm:
      return FpmKit(image_width_px);
    case markers::MarkerType::kAprilTag:
      return AprilTagKit();
    case markers::MarkerType::kAruco:
      return ArucoKit();
  }
  return std::nullopt;
}

std::vector<markers::MarkerType> AvailableMarkerTypes() {
  std::vector<markers::MarkerType> types;
  for (const markers::MarkerType t : markers::AllMarkerTypes()) {
    if (MakeMarkerKit(t)) types.push_back(t);
  }
  return types;
}

}  // namespace waymark::experiments
