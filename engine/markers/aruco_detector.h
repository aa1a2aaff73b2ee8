// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// OpenCV ArUco (contrib aruco module, 4.6) as a comparison baseline of the 3D markers: the
// library's detector (with subpixel corner refinement) behind the MarkerDetector interface. The
// marker's vector pattern, built from the same OpenCV dictionary, is in
// engine/pattern/baseline_markers.h (so the simulator renders it without this module).
//
// Layout: the four outer corners of the black border, "corner_0".."corner_3" counter-clockwise
// from (-x,-y) in the marker frame (x right, y up, metres); size_m is the border's side.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/markers/marker.h"
#include "engine/pattern/baseline_markers.h"
#include "engine/pattern/planar_pattern.h"

namespace waymark::markers {

using pattern::ArucoDictionary;  // k4x4_50, k5x5_100, k6x6_250

struct ArucoDetectorOptions {
  double marker_size_m = 0.06;                             // side of the black border, metres
  ArucoDictionary dictionary = ArucoDictionary::k6x6_250;  // the ids printed
  bool subpixel_corners = true;  // cornerRefinementMethod SUBPIX (else none)
  int max_corrected_bits = 0;    // errorCorrectionRate is set so at most this many bits are
                                 // corrected (0: exact codes only, never guessed)

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

class ArucoDetector : public MarkerDetector {
 public:
  explicit ArucoDetector(ArucoDetectorOptions options = {});
  ~ArucoDetector() override;
  ArucoDetector(const ArucoDetector&) = delete;
  ArucoDetector& operator=(const ArucoDetector&) = delete;

  MarkerType type() const override { return MarkerType::kAruco; }
  MarkerLayout Layout(int id) const override;
  ImageDetections Detect(const Image8& image, const CameraModel& camera) const override;

 private:
  struct Impl;
  ArucoDetectorOptions options_;
  std::unique_ptr<Impl> impl_;
};

// The dictionary's size and printed pattern (engine/pattern/baseline_markers.h).
using pattern::ArucoDictionarySize;
using pattern::MakeArucoPattern;

}  // namespace waymark::markers
