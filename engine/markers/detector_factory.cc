// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/detector_factory.h"

#include "engine/markers/artm_detector.h"
#include "engine/markers/qrcm_detector.h"

namespace waymark::markers {

DetectorResult MakeDetector(const DetectorRequest& request) {
  DetectorResult r;
  switch (request.type) {
    case MarkerType::kArtmMono:
    case MarkerType::kArtmBinocular: {
      ArtmDetectorOptions o = ArtmDetectorOptions::ForType(request.type);
      o.marker_size_mm = request.size_mm;
      o.ids = request.ids;
      r.detector = std::make_unique<ArtmDetector>(o);
      return r;
    }
    case MarkerType::kQrcm: {
      QrcmDetectorOptions o;
      o.marker_size_mm = request.size_mm;
      o.ids = request.ids;
      r.detector = std::make_unique<QrcmDetector>(o);
      return r;
    }
    case MarkerType::kFpm:
    case MarkerType::kAprilTag:
    case MarkerType::kAruco:
      break;
  }
  r.failure = "no detector for " + std::string(MarkerTypeName(request.type)) + " yet";
  return r;
}

}  // namespace waymark::markers
