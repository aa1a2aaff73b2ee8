// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/dark_regions.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <string>

#include "engine/core/errors.h"

namespace waymark::markers::detail {

DarkRegions FindDarkRegions(const Image8& image, const CameraModel& camera,
                            std::string_view detector, int window_px, double offset_dn) {
  Require(!image.empty() && image.width == camera.width() && image.height == camera.height(),
          std::string(detector) + "::Detect: image " + std::to_string(image.width) + "x" +
              std::to_string(image.height) + " does not match the camera " +
              std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
  DarkRegions out;
  out.gray =
      cv::Mat(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()));
  int window = window_px;
  if (window == 0) window = std::max(15, std::min(image.width, image.height) / 8) | 1;
  cv::Mat dark;
  cv::adaptiveThreshold(out.gray, dark, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV,
                        window, offset_dn);
  cv::findContours(dark, out.contours, out.hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  return out;
}

}  // namespace waymark::markers::detail
