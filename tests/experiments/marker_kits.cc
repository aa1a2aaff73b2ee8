// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/marker_kits.h"

#include <algorithm>

#include "engine/core/errors.h"
#include "engine/markers/apriltag_detector.h"
#include "engine/markers/artm_detector.h"
#include "engine/markers/aruco_detector.h"
#include "engine/markers/detector_factory.h"
#include "engine/markers/fpm_detector.h"
#include "engine/markers/qrcm_detector.h"
#include "engine/pattern/artm_marker.h"
#include "engine/pattern/fpm_pattern.h"
#include "engine/pattern/qrcm_marker.h"

namespace waymark::experiments {
namespace {

constexpr double kMarkerSizeMm = 60.0;

// The one place that builds a marker type's detector (its pixel limits scaled to the image).
std::shared_ptr<markers::MarkerDetector> Detector(markers::MarkerType type, std::vector<int> ids,
                                                  int image_width_px) {
  markers::DetectorRequest request;
  request.type = type;
  request.size_mm = kMarkerSizeMm;
  request.ids = std::move(ids);
  request.image_width_px = image_width_px;
  markers::DetectorResult made = markers::MakeDetector(request);
  if (!made.detector) ThrowInvalidArgument("marker kit: " + made.failure);
  return std::move(made.detector);
}

MarkerKit FpmKit(int image_width_px) {
  MarkerKit kit;
  kit.type = markers::MarkerType::kFpm;
  kit.detector = Detector(kit.type, {}, image_width_px);
  kit.make_marker = [](int id) { return pattern::MakeFpmMarker(id, kMarkerSizeMm, 0.0, 0); };
  kit.plate_ids = {5, 6, 7, 8};  // Figure 108
  return kit;
}

// ARTM-M and ARTM-B: one detector with the thesis's settings per type (ARToolKit's line-fit
// corners for the monocular pose, Eq. 65 refinement for the binocular one), trained with the
// four plate ids only, as the thesis trained its patterns A, B, F, G (ids 0, 1, 5, 6).
MarkerKit ArtmKit(markers::MarkerType type, int image_width_px) {
  MarkerKit kit;
  kit.type = type;
  kit.plate_ids = {0, 1, 5, 6};
  kit.detector = Detector(type, kit.plate_ids, image_width_px);
  kit.make_marker = [](int id) {
    pattern::ArtmMarkerOptions m;
    m.size_mm = kMarkerSizeMm;
    return pattern::MakeArtmMarker(id, m, 0);
  };
  kit.binocular = type == markers::MarkerType::kArtmBinocular;
  return kit;
}

MarkerKit QrcmKit(int image_width_px) {
  MarkerKit kit;
  kit.type = markers::MarkerType::kQrcm;
  kit.plate_ids = {1, 2, 3, 4};  // Code1..Code4 (Figure 104)
  kit.detector = Detector(kit.type, kit.plate_ids, image_width_px);
  kit.make_marker = [](int id) {
    pattern::QrcmMarkerOptions m;
    m.size_mm = kMarkerSizeMm;
    return pattern::MakeQrcmMarker(id, m, 0);
  };
  return kit;
}

MarkerKit AprilTagKit(int image_width_px) {
  MarkerKit kit;
  kit.type = markers::MarkerType::kAprilTag;
  kit.detector = Detector(kit.type, {}, image_width_px);
  kit.make_marker = [](int id) { return markers::MakeAprilTagPattern(id, kMarkerSizeMm, 0.0, 0); };
  kit.plate_ids = {0, 1, 2, 3};
  return kit;
}

MarkerKit ArucoKit(int image_width_px) {
  MarkerKit kit;
  kit.type = markers::MarkerType::kAruco;
  kit.detector = Detector(kit.type, {}, image_width_px);
  const markers::ArucoDictionary dictionary = markers::ArucoDetectorOptions{}.dictionary;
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
      return ArtmKit(type, image_width_px);
    case markers::MarkerType::kQrcm:
      return QrcmKit(image_width_px);
    case markers::MarkerType::kFpm:
      return FpmKit(image_width_px);
    case markers::MarkerType::kAprilTag:
      return AprilTagKit(image_width_px);
    case markers::MarkerType::kAruco:
      return ArucoKit(image_width_px);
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
