// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/aruco_detector.h"

#include <algorithm>
#include <cmath>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/validation.h"
#include "engine/pattern/boards.h"

namespace waymark::markers {
namespace {

// OpenCV's dictionary of the one name table (engine/pattern/boards.h).
cv::Ptr<cv::aruco::Dictionary> OpenCvDictionary(ArucoDictionary d) {
  const std::optional<int> id =
      pattern::ArucoDictionaryId(std::string(pattern::ArucoDictionaryName(d)));
  Require(id.has_value(), "ArUco dictionary without an OpenCV id");
  return cv::aruco::getPredefinedDictionary(*id);
}

}  // namespace

std::vector<std::string> ArucoDetectorOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(marker_size_m > 0.0, "marker_size_m", marker_size_m, "must be > 0");
  const int max_bits = OpenCvDictionary(dictionary)->maxCorrectionBits;
  check(max_corrected_bits >= 0 && max_corrected_bits <= max_bits, "max_corrected_bits",
        max_corrected_bits, "must be 0 .. the dictionary's correction capacity");
  return problems;
}

struct ArucoDetector::Impl {
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::DetectorParameters> parameters;
};

ArucoDetector::ArucoDetector(ArucoDetectorOptions options)
    : options_(options), impl_(std::make_unique<Impl>()) {
  ThrowIfProblems("ArucoDetectorOptions", options_.Validate());
  impl_->dictionary = OpenCvDictionary(options_.dictionary);
  impl_->parameters = cv::aruco::DetectorParameters::create();
  impl_->parameters->cornerRefinementMethod =
      options_.subpixel_corners ? cv::aruco::CORNER_REFINE_SUBPIX : cv::aruco::CORNER_REFINE_NONE;
  impl_->parameters->errorCorrectionRate =
      impl_->dictionary->maxCorrectionBits > 0
          ? static_cast<double>(options_.max_corrected_bits) / impl_->dictionary->maxCorrectionBits
          : 0.0;
}

ArucoDetector::~ArucoDetector() = default;

MarkerLayout ArucoDetector::Layout(int id) const {
  return SquareCornerLayout(MarkerType::kAruco, id, options_.marker_size_m);
}

ImageDetections ArucoDetector::Detect(const Image8& image, const CameraModel& /*camera*/) const {
  Require(
      !image.empty() && image.pixels.size() == static_cast<std::size_t>(image.width) * image.height,
      "ArUco detection needs a non-empty 8-bit image");
  const cv::Mat mat(image.height, image.width, CV_8U,
                    const_cast<std::uint8_t*>(image.pixels.data()));
  std::vector<std::vector<cv::Point2f>> corners, rejected;
  std::vector<int> ids;
  cv::aruco::detectMarkers(mat, impl_->dictionary, corners, ids, impl_->parameters, rejected);
  ImageDetections out;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    Detection2d d;
    d.type = MarkerType::kAruco;
    d.id = ids[i];
    // OpenCV: clockwise in the image from the top-left corner, i.e. (-,+), (+,+), (+,-), (-,-)
    // in the marker frame; corner_k is OpenCV's corner 3 - k.
    for (int k = 0; k < 4; ++k) {
      const cv::Point2f& p = corners[i][static_cast<std::size_t>(3 - k)];
      d.points_px.emplace_back(Eigen::Vector2d(p.x, p.y));
      d.outline_px.emplace_back(p.x, p.y);
    }
    d.confidence = 1.0;  // OpenCV reports no score for accepted markers
    out.markers.push_back(std::move(d));
  }
  for (const auto& r : rejected) {
    RejectedCandidate c;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : r) {
      c.outline_px.emplace_back(p.x, p.y);
      mean += Eigen::Vector2d(p.x, p.y);
    }
    c.position_px = r.empty() ? mean : Eigen::Vector2d(mean / static_cast<double>(r.size()));
    c.reason = "square without a valid code";
    out.rejected.push_back(std::move(c));
  }
  std::sort(out.markers.begin(), out.markers.end(),
            [](const Detection2d& a, const Detection2d& b) { return a.id < b.id; });
  std::vector<Detection2d> unique;
  for (auto& m : out.markers) {
    if (!unique.empty() && unique.back().id == m.id) {
      out.rejected.push_back({*m.points_px[0], m.outline_px,
                              "marker " + std::to_string(m.id) + " seen twice; kept the first"});
      continue;
    }
    unique.push_back(std::move(m));
  }
  out.markers = std::move(unique);
  return out;
}

}  // namespace waymark::markers
