// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/apriltag_detector.h"

#include <algorithm>
#include <mutex>
#include <sstream>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::markers {
namespace {

// libapriltag reports pixel positions with pixel corners at integers (a pixel's centre at +0.5);
// Waymark puts pixel centres at integers (camera_model.h).
constexpr double kPixelCentreOffset = 0.5;

}  // namespace

std::vector<std::string> AprilTagDetectorOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(marker_size_m > 0.0, "marker_size_m", marker_size_m, "must be > 0");
  check(quad_decimate >= 1.0, "quad_decimate", quad_decimate, "must be >= 1");
  check(quad_sigma >= 0.0, "quad_sigma", quad_sigma, "must be >= 0");
  check(max_hamming >= 0 && max_hamming <= 2, "max_hamming", max_hamming, "must be 0..2");
  check(threads >= 1, "threads", threads, "must be >= 1");
  return problems;
}

struct AprilTagDetector::Impl {
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
  std::mutex mutex;  // libapriltag's detector keeps state per call
  ~Impl() {
    if (detector) apriltag_detector_destroy(detector);
    if (family) tag36h11_destroy(family);
  }
};

AprilTagDetector::AprilTagDetector(AprilTagDetectorOptions options)
    : options_(options), impl_(std::make_unique<Impl>()) {
  ThrowIfProblems("AprilTagDetectorOptions", options_.Validate());
  impl_->family = tag36h11_create();
  impl_->detector = apriltag_detector_create();
  apriltag_detector_add_family_bits(impl_->detector, impl_->family, options_.max_hamming);
  impl_->detector->quad_decimate = static_cast<float>(options_.quad_decimate);
  impl_->detector->quad_sigma = static_cast<float>(options_.quad_sigma);
  impl_->detector->refine_edges = options_.refine_edges;
  impl_->detector->nthreads = options_.threads;
}

AprilTagDetector::~AprilTagDetector() = default;

MarkerLayout AprilTagDetector::Layout(int id) const {
  return SquareCornerLayout(MarkerType::kAprilTag, id, options_.marker_size_m);
}

ImageDetections AprilTagDetector::Detect(const Image8& image, const CameraModel& /*camera*/) const {
  Require(
      !image.empty() && image.pixels.size() == static_cast<std::size_t>(image.width) * image.height,
      "AprilTag detection needs a non-empty 8-bit image");
  image_u8_t im{image.width, image.height, image.width,
                const_cast<std::uint8_t*>(image.pixels.data())};
  ImageDetections out;
  std::lock_guard<std::mutex> lock(impl_->mutex);
  zarray_t* detections = apriltag_detector_detect(impl_->detector, &im);
  for (int i = 0; i < zarray_size(detections); ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(detections, i, &det);
    Detection2d d;
    d.type = MarkerType::kAprilTag;
    d.id = det->id;
    // The library's corners wrap counter-clockwise in its tag frame starting at (-1, +1) with y
    // pointing down the printed tag, i.e. bottom-left first: the order of corner_0..corner_3.
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d p(det->p[k][0] - kPixelCentreOffset, det->p[k][1] - kPixelCentreOffset);
      d.points_px.emplace_back(p);
      d.outline_px.push_back(p);
    }
    // Decision margin: the library's confidence, mapped to 0..1.
    d.confidence = std::clamp(static_cast<double>(det->decision_margin) / 100.0, 0.0, 1.0);
    out.markers.push_back(std::move(d));
  }
  apriltag_detections_destroy(detections);
  std::sort(out.markers.begin(), out.markers.end(), [](const Detection2d& a, const Detection2d& b) {
    return a.id != b.id ? a.id < b.id : a.confidence > b.confidence;
  });
  std::vector<Detection2d> unique;
  for (auto& m : out.markers) {
    if (!unique.empty() && unique.back().id == m.id) {
      out.rejected.push_back(
          {*m.points_px[0], m.outline_px,
           "tag " + std::to_string(m.id) + " seen twice; kept the more confident one"});
      continue;
    }
    unique.push_back(std::move(m));
  }
  out.markers = std::move(unique);
  return out;
}

}  // namespace waymark::markers
