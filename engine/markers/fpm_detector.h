// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Detector of the 3D Fiducial Propeller marker (FPM, thesis 4.4.4; geometry and code table in
// engine/pattern/fpm_pattern.h), on raw (distorted) 8-bit images.
//
// 1. Candidates on a downsampled copy (integer factor, area averaging): adaptive threshold, the
//    outer contours of light regions, filtered by area (zero-order moment, Eq. 26) and
//    circularity C = min(1, A / (pi r_max^2)) (Eq. 74). Everything after works on small
//    full-resolution windows around the candidates, which keeps a 2560 x 2048 image in a few ms.
// 2. Propeller centre (Eq. 75): the window is convolved with derivatives of a Gaussian up to
//    second order (the local quadratic polynomial of the image); a saddle point is a pixel whose
//    Hessian has eigenvalues of both signs (det H < 0) and whose stationary point
//    x = -H^-1 grad lies inside the pixel. Exactly one strong saddle must exist; its position is
//    then refined by Newton steps with the Gaussian-derivative filters evaluated at the subpixel
//    position. The saddle is the image of the sub-marker centre (two lines through a point stay
//    two lines through its image), so it needs no perspective correction.
// 3. Outline ellipse from the disc's rim (steepest light-to-dark edge along rays from the
//    centre, ellipse fit), then the ring is sampled on scaled copies of that ellipse
//    (Eq. 76-78, g(s, t) = f(h(s, t))). The propeller's blades fix the reading phase up to
//    180°; each bit's probability is the share of its samples on the majority side (the thesis's
//    filled area over ideal area), the code probability is the smallest of them.
// 4. The 16-bit word (and its 180° turn) must be in the code table exactly; anything else is
//    rejected with the distance to the nearest code (never guessed).
// 5. Each centre sub-marker (id >= 5) collects the corner sub-markers 1..4 nearest to where the
//    affine map of its own ellipse predicts them; with four corners the homography of the corners
//    must predict the centre, with three the affine map of the three.
// Every rejected candidate is reported with the reason.

#include <string>
#include <vector>

#include "engine/markers/marker.h"

namespace waymark::markers {

struct FpmDetectorOptions {
  double marker_size_m = 0.06;              // side of the black square, metres (layout scale)
  double min_submarker_diameter_px = 40;    // smallest sub-marker disc expected, px (full res)
  double max_submarker_diameter_px = 600;   // largest sub-marker disc expected, px
  int downsample = 0;                       // candidate-search factor; 0: from the smallest disc
  double min_circularity = 0.45;            // Eq. 74; an ellipse of axis ratio b/a has C = b/a
  double threshold_offset_dn = 8.0;         // light = above the local mean by this, DN
  double min_contrast_dn = 25.0;            // disc white minus square black, DN
  double saddle_sigma_fraction = 0.07;      // Gaussian σ of the saddle filters, of the disc radius
  double min_code_probability = 0.7;        // smallest bit probability of an accepted code
  double min_propeller_score = 0.4;         // propeller blade amplitude over the ideal one
  int min_corner_submarkers = 3;            // corner sub-markers (of 4) needed for a marker
  double max_centre_error_fraction = 0.06;  // centre vs corner prediction, of the disc radius

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// One decoded sub-marker (exposed for tests and the GUI overlay).
struct FpmSubmarker {
  int id = 0;                                           // 1..4 corners, >= 5 marker ids
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  // saddle point, raw pixels
  Eigen::Vector2d ellipse_centre_px = Eigen::Vector2d::Zero();
  double ellipse_a_px = 0.0;  // rim ellipse semi-axes, px
  double ellipse_b_px = 0.0;
  double ellipse_angle_rad = 0.0;   // major axis direction in the image
  double reading_offset_rad = 0.0;  // ellipse parameter of the pattern's x axis
  double code_probability = 0.0;    // smallest bit probability
  double circularity = 0.0;
};

struct FpmDetections {
  ImageDetections image;
  std::vector<FpmSubmarker> submarkers;  // every decoded sub-marker
};

class FpmDetector : public MarkerDetector {
 public:
  explicit FpmDetector(FpmDetectorOptions options = {});
  MarkerType type() const override { return MarkerType::kFpm; }
  // Points "sub_1".."sub_4" (corners), "sub_id" (centre), metres.
  MarkerLayout Layout(int id) const override;
  ImageDetections Detect(const Image8& image, const CameraModel& camera) const override;
  // Detect() with the decoded sub-markers.
  FpmDetections DetectWithSubmarkers(const Image8& image) const;

  const FpmDetectorOptions& options() const { return options_; }

 private:
  FpmDetectorOptions options_;
};

}  // namespace waymark::markers
