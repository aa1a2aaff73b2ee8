// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/detector_factory.h"

#include <algorithm>
#include <set>
#include <utility>

#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/markers/apriltag_detector.h"
#include "engine/markers/artm_detector.h"
#include "engine/markers/aruco_detector.h"
#include "engine/markers/fpm_detector.h"
#include "engine/markers/qrcm_detector.h"
#include "engine/pattern/artm_marker.h"
#include "engine/pattern/fpm_pattern.h"
#include "engine/pattern/qrcm_marker.h"

namespace waymark::markers {
namespace {

// The detectors' default pixel limits are for the thesis's 2560 x 2048 sensor (5 µm pixels).
constexpr double kDefaultImageWidthPx = 2560.0;

struct IdRange {
  int first = 0;
  int last = 0;
};

IdRange IdsOf(MarkerType type) {
  switch (type) {
    case MarkerType::kArtmMono:
    case MarkerType::kArtmBinocular:
      return {0, pattern::kArtmMaxId};
    case MarkerType::kQrcm:
      return {0, pattern::kQrcmMaxId};
    case MarkerType::kFpm:
      return {pattern::FpmGeometry::kFirstMarkerId, pattern::FpmMaxMarkerId()};
    case MarkerType::kAprilTag:
      return {0, AprilTag36h11Count() - 1};
    case MarkerType::kAruco:
      return {0, ArucoDictionarySize(ArucoDetectorOptions{}.dictionary) - 1};
  }
  return {0, -1};
}

// A detector of a type whose library finds every id: markers of ids not asked for become
// rejected candidates, so the caller sees them and why they were left out.
class IdFilteredDetector : public MarkerDetector {
 public:
  IdFilteredDetector(std::unique_ptr<MarkerDetector> inner, const std::vector<int>& ids)
      : inner_(std::move(inner)), ids_(ids.begin(), ids.end()) {}

  MarkerType type() const override { return inner_->type(); }
  MarkerLayout Layout(int id) const override { return inner_->Layout(id); }

  ImageDetections Detect(const Image8& image, const CameraModel& camera) const override {
    ImageDetections all = inner_->Detect(image, camera);
    ImageDetections kept;
    kept.rejected = std::move(all.rejected);
    for (Detection2d& d : all.markers) {
      if (ids_.count(d.id) != 0) {
        kept.markers.push_back(std::move(d));
        continue;
      }
      RejectedCandidate r;
      r.outline_px = d.outline_px;
      if (!d.outline_px.empty()) {
        Eigen::Vector2d sum = Eigen::Vector2d::Zero();
        for (const auto& p : d.outline_px) sum += p;
        r.position_px = sum / static_cast<double>(d.outline_px.size());
      }
      r.reason = "id " + std::to_string(d.id) + " is not among the requested ids";
      kept.rejected.push_back(std::move(r));
    }
    return kept;
  }

 private:
  std::unique_ptr<MarkerDetector> inner_;
  std::set<int> ids_;
};

// `detector` itself when no ids are asked for (so it can be cast to its own class), else the
// filter around it.
std::unique_ptr<MarkerDetector> Filtered(std::unique_ptr<MarkerDetector> detector,
                                         const std::vector<int>& ids) {
  if (ids.empty()) return detector;
  return std::make_unique<IdFilteredDetector>(std::move(detector), ids);
}

std::unique_ptr<MarkerDetector> Build(const DetectorRequest& request) {
  const double scale = request.image_width_px / kDefaultImageWidthPx;
  switch (request.type) {
    case MarkerType::kArtmMono:
    case MarkerType::kArtmBinocular: {
      ArtmDetectorOptions o = ArtmDetectorOptions::ForType(request.type);
      o.marker_size_mm = request.size_mm;
      o.ids = request.ids;
      return std::make_unique<ArtmDetector>(o);
    }
    case MarkerType::kQrcm: {
      QrcmDetectorOptions o;
      o.marker_size_mm = request.size_mm;
      o.ids = request.ids;
      o.min_area_px = std::max(100.0, o.min_area_px * scale * scale);
      return std::make_unique<QrcmDetector>(o);
    }
    case MarkerType::kFpm: {
      FpmDetectorOptions o;
      o.marker_size_m = MFromMm(request.size_mm);
      o.min_submarker_diameter_px = std::max(12.0, o.min_submarker_diameter_px * scale);
      o.max_submarker_diameter_px *= scale;
      return Filtered(std::make_unique<FpmDetector>(o), request.ids);
    }
    case MarkerType::kAprilTag: {
      AprilTagDetectorOptions o;
      o.marker_size_m = MFromMm(request.size_mm);
      return Filtered(std::make_unique<AprilTagDetector>(o), request.ids);
    }
    case MarkerType::kAruco: {
      ArucoDetectorOptions o;
      o.marker_size_m = MFromMm(request.size_mm);
      return Filtered(std::make_unique<ArucoDetector>(o), request.ids);
    }
  }
  return nullptr;
}

}  // namespace

std::vector<std::string> DetectorRequest::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(size_mm > 0.0, "size_mm", size_mm, "must be > 0");
  check(image_width_px > 0, "image_width_px", image_width_px, "must be > 0");
  const IdRange range = IdsOf(type);
  for (const int id : ids) {
    check(id >= range.first && id <= range.last, "ids", id,
          "must be in [" + std::to_string(range.first) + ", " + std::to_string(range.last) +
              "] for " + std::string(MarkerTypeName(type)));
  }
  return problems;
}

DetectorResult MakeDetector(const DetectorRequest& request) {
  DetectorResult r;
  const std::vector<std::string> problems = request.Validate();
  if (!problems.empty()) {
    r.failure = Join(problems, "; ");
    return r;
  }
  r.detector = Build(request);
  return r;
}

}  // namespace waymark::markers
