// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Internal to engine/markers: the first step the square-marker detectors (ARTM, QRCM) share —
// check the image against the camera, threshold it locally (dark = below the window mean) and
// trace the boundaries of the dark regions with their holes.

#include <opencv2/core.hpp>
#include <string_view>
#include <vector>

#include "engine/camera/camera_model.h"
#include "engine/camera/frame_pair.h"

namespace waymark::markers::detail {

struct DarkRegions {
  cv::Mat gray;  // wraps the image's pixels (no copy)
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;  // cv::RETR_CCOMP: outer boundaries and their holes
};

// Throws std::invalid_argument (naming `detector`) when the image is empty or its size differs
// from the camera's. window_px 0: the image's smaller side / 8 (odd, at least 15).
DarkRegions FindDarkRegions(const Image8& image, const CameraModel& camera,
                            std::string_view detector, int window_px, double offset_dn);

}  // namespace waymark::markers::detail
