// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// AprilTag 3 (family tag36h11, libapriltag) as a comparison baseline of the 3D markers: the
// library's detector behind the MarkerDetector interface. The tag's vector pattern, built from
// the library's own family table (so the simulator renders exactly what the library decodes),
// is in engine/pattern/baseline_markers.h, below the simulator.
//
// Layout: the four corners of the black border, "corner_0".."corner_3" counter-clockwise from
// (-x,-y) in the marker frame (x right, y up, metres); size_m is the black border's side (the
// usual AprilTag "tag size"; the printed tag adds a white ring of one cell).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/markers/marker.h"
#include "engine/pattern/baseline_markers.h"
#include "engine/pattern/planar_pattern.h"

namespace waymark::markers {

struct AprilTagDetectorOptions {
  double marker_size_m = 0.06;  // side of the black border, metres
  double quad_decimate = 2.0;   // libapriltag's quad_decimate (speed vs small tags); >= 1
  double quad_sigma = 0.0;      // Gaussian blur before quad detection, px (0: none)
  bool refine_edges = true;     // libapriltag's edge refinement (subpixel corners)
  int max_hamming = 0;          // bit errors the decoder may correct (0..2); 0 never guesses
  int threads = 1;              // libapriltag worker threads

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

class AprilTagDetector : public MarkerDetector {
 public:
  explicit AprilTagDetector(AprilTagDetectorOptions options = {});
  ~AprilTagDetector() override;
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;

  MarkerType type() const override { return MarkerType::kAprilTag; }
  MarkerLayout Layout(int id) const override;
  // Thread-safe (calls into the library are serialised).
  ImageDetections Detect(const Image8& image, const CameraModel& camera) const override;

 private:
  struct Impl;
  AprilTagDetectorOptions options_;
  std::unique_ptr<Impl> impl_;
};

// The family's size and the printed tag (engine/pattern/baseline_markers.h).
using pattern::AprilTag36h11Count;
using pattern::MakeAprilTagPattern;

}  // namespace waymark::markers
