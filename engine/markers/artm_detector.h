// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Detector of the 3D ARToolKit marker (thesis 4.4.1–4.4.2) in one raw (distorted) image:
// threshold and contours, four-line fit of each dark region's outline (on undistorted contour
// points, so lens distortion does not bend the sides), corners from the line intersections,
// the region compared with its quadrilateral and its minimal bounding rectangle, optional
// subpixel corner refinement on the raw image (Eq. 65), then the rectified inner pattern
// (homography, Eq. 60) compared with the trained code templates in all four orientations.
// A marker whose best template score is too low, or too close to a second template, is
// rejected with the reason and never given a guessed id.
//
// ARTM-M (kArtmMono) and ARTM-B (kArtmBinocular) use this same detector; ForType() gives the
// thesis's settings (ARToolKit's own line-fit corners for ARTM-M, Eq. 65 refinement for ARTM-B).
// Layout points: "corner_0".."corner_3" of pattern::MakeArtmMarker.

#include <string>
#include <vector>

#include "engine/markers/marker.h"

namespace waymark::markers {

struct ArtmDetectorOptions {
  MarkerType type = MarkerType::kArtmBinocular;  // kArtmMono or kArtmBinocular
  double marker_size_mm = 60.0;                  // outer side of the dark square, mm
  std::vector<int> ids;              // trained ids (templates); empty: every id 0..kArtmMaxId
  double min_side_px = 16.0;         // shortest side of a candidate, px
  int threshold_window_px = 0;       // adaptive threshold window (odd); 0: image min side / 8
  double threshold_offset_dn = 8.0;  // a pixel is dark when this far below its window's mean
  double max_line_fit_rms_px = 1.0;  // RMS distance of a side's contour points to its line
  double min_fill_ratio = 0.9;       // region area / quadrilateral area, lower and 1/upper bound
  double min_rect_ratio = 0.5;       // quadrilateral area / minimal bounding rectangle area
  bool refine_corners = true;        // Eq. 65 subpixel refinement on the raw image
  int refine_half_window_px = 5;     // half side of the refinement window, px (capped by size)
  double max_refine_shift_px = 2.5;  // a refinement moving a corner further is refused
  double min_template_score = 0.8;   // normalized cross-correlation of the code, 0..1
  double min_score_margin = 0.2;     // best score minus the best other (id, orientation)
  double min_contrast_dn = 20.0;     // light cells minus dark cells (and border), DN

  static ArtmDetectorOptions ForType(MarkerType type);  // kArtmMono or kArtmBinocular
  std::vector<std::string> Validate() const;            // "field: rule, got value"
};

class ArtmDetector : public MarkerDetector {
 public:
  // Throws std::invalid_argument with every Validate() problem.
  explicit ArtmDetector(ArtmDetectorOptions options = {});
  MarkerType type() const override { return options_.type; }
  MarkerLayout Layout(int id) const override;
  ImageDetections Detect(const Image8& image, const CameraModel& camera) const override;
  const ArtmDetectorOptions& options() const { return options_; }

 private:
  ArtmDetectorOptions options_;
  std::vector<int> ids_;                        // trained ids
  std::vector<std::vector<double>> templates_;  // per id: 25 cell values, light 1, dark 0
};

// Eq. 65: subpixel corner from <∇I(p), q - p> = 0 over a Gaussian-weighted window around
// `start_px` on the raw image (iterated, window re-centred). nullopt when the gradients do not
// constrain a point (flat window, single edge) or the window leaves the image.
std::optional<Eigen::Vector2d> RefineCornerSubpixel(const Image8& image,
                                                    const Eigen::Vector2d& start_px,
                                                    int half_window_px);

}  // namespace waymark::markers
