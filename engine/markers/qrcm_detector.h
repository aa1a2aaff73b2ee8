// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Detector of the 3D QR-code marker (thesis 4.4.3) in one raw (distorted) image: dark regions
// from an adaptive threshold, kept when their area (Eq. 26), convexity (Eq. 70) and moment-based
// rectangularity (Eq. 71–72) fit a square. The light tiles inside (the region's holes) are
// cropped, given a white quiet zone and decoded by ZBar (Debian's OpenCV objdetect is built
// without its QUIRC decoder, so OpenCV's QRCodeDetector cannot decode there). The decoder only
// identifies a tile; its centre is geometric: four lines fitted to the tile's outline on
// undistorted coordinates and the intersection of the diagonals (the projective centre of the
// square, which is the QR symbol's centre), so its accuracy does not depend on the decoder's
// corner estimates. A marker whose identifying CodeX cannot be read, or reads as an id that is
// not expected, is rejected with the reason; the id is never guessed.
//
// Layout points: "ref", "x_axis", "y_axis", "diag", "code" of pattern::MakeQrcmMarker.

#include <string>
#include <vector>

#include "engine/markers/marker.h"

namespace waymark::markers {

struct QrcmDetectorOptions {
  double marker_size_mm = 60.0;      // outer side of the dark square, mm
  std::vector<int> ids;              // expected ids; empty: any id 0..kQrcmMaxId
  double min_area_px = 2500.0;       // A_min of the dark square region, px²
  double max_area_fraction = 0.5;    // A_max as a fraction of the image area
  double min_convexity = 0.9;        // Eq. 70: C = A1 / A_convex
  double min_rectangularity = 0.75;  // Eq. 72: R_D (1 for a perfect rectangle)
  int threshold_window_px = 0;       // adaptive threshold window (odd); 0: image min side / 8
  double threshold_offset_dn = 8.0;  // a pixel is dark when this far below its window's mean

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

class QrcmDetector : public MarkerDetector {
 public:
  explicit QrcmDetector(QrcmDetectorOptions options = {});  // throws on invalid options
  MarkerType type() const override { return MarkerType::kQrcm; }
  MarkerLayout Layout(int id) const override;
  ImageDetections Detect(const Image8& image, const CameraModel& camera) const override;

 private:
  QrcmDetectorOptions options_;
};

// Eq. 71–72 on a region given by its outline (raw pixels): the rectangle of the region's second
// moments (sides sqrt(12 λ), orientation of the eigenvectors) compared with the region.
double Rectangularity(const std::vector<Eigen::Vector2d>& outline_px);

}  // namespace waymark::markers
