// SPDX-License-Identifier: GPL-3.0-or-later
// The comparison baselines (AprilTag 3 via libapriltag, OpenCV ArUco) detect the tags the
// simulator renders from their own tables, with corners in the layout order, near the truth.

#include <gtest/gtest.h>

#include <iostream>

#include "engine/markers/apriltag_detector.h"
#include "engine/markers/aruco_detector.h"
#include "tests/integration/marker_sim_util.h"

namespace waymark {
namespace {

using markers::ImageDetections;

// Largest distance of the detected corners from the projected as-built corners, px; and the
// mean offset (a pixel-convention error would show as a common shift).
double CornerError(const markers::Detection2d& d, const Shot& shot, const pattern::PlanarPattern& p,
                   Eigen::Vector2d* mean = nullptr) {
  double max = 0.0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int k = 0; k < 4; ++k) {
    const auto fp = p.FindFeaturePoint("corner_" + std::to_string(k));
    const Eigen::Vector2d truth = *shot.camera.Project(
        shot.camera_from_plane * Eigen::Vector3d(fp->truth.x(), fp->truth.y(), 0));
    const Eigen::Vector2d e = *d.points_px[static_cast<std::size_t>(k)] - truth;
    sum += e;
    max = std::max(max, e.norm());
  }
  if (mean) *mean = sum / 4.0;
  return max;
}

TEST(BaselineMarkersSim, AprilTagDetectsItsRenderedTagsCornersInLayoutOrder) {
  const markers::AprilTagDetector detector;
  for (const auto& [id, spin] :
       std::vector<std::pair<int, double>>{{0, 10.0}, {17, 100.0}, {586, 200.0}}) {
    const auto p = markers::MakeAprilTagPattern(id, 60.0, 0.0, 1);
    const Shot shot = Render(p, View{0.45, 20.0, spin, 0.0, 0.0}, true, 2 + id);
    const ImageDetections d = detector.Detect(shot.image, shot.camera);
    ASSERT_EQ(d.markers.size(), 1u) << "id " << id;
    EXPECT_EQ(d.markers[0].id, id);
    Eigen::Vector2d mean;
    const double max = CornerError(d.markers[0], shot, p, &mean);
    std::cout << "AprilTag " << id << ": corner error max " << max << " px, mean offset "
              << mean.transpose() << "\n";
    // Straight-edge corners of a 170 px tag with noise: well below a pixel in the right order
    // (a wrong order would be off by the tag's side).
    EXPECT_LT(max, 0.5) << "id " << id;
  }
  EXPECT_EQ(markers::AprilTag36h11Count(), 587);
  EXPECT_THROW(markers::MakeAprilTagPattern(587, 60.0, 0.0, 1), std::invalid_argument);
}

TEST(BaselineMarkersSim, ArucoDetectsItsRenderedMarkersCornersInLayoutOrder) {
  const markers::ArucoDetector detector;
  for (const auto& [id, spin] :
       std::vector<std::pair<int, double>>{{3, -15.0}, {111, 80.0}, {249, 170.0}}) {
    const auto p = markers::MakeArucoPattern(markers::ArucoDictionary::k6x6_250, id, 60.0, 0.0, 1);
    const Shot shot = Render(p, View{0.45, 20.0, spin, 0.0, 0.0}, true, 9 + id);
    const ImageDetections d = detector.Detect(shot.image, shot.camera);
    ASSERT_EQ(d.markers.size(), 1u) << "id " << id;
    EXPECT_EQ(d.markers[0].id, id);
    Eigen::Vector2d mean;
    const double max = CornerError(d.markers[0], shot, p, &mean);
    std::cout << "ArUco " << id << ": corner error max " << max << " px, mean offset "
              << mean.transpose() << "\n";
    EXPECT_LT(max, 0.5) << "id " << id;
  }
  EXPECT_EQ(markers::ArucoDictionarySize(markers::ArucoDictionary::k6x6_250), 250);
}

TEST(BaselineMarkersSim, OptionsValidateNameTheField) {
  markers::AprilTagDetectorOptions a;
  a.quad_decimate = 0.5;
  a.max_hamming = 3;
  const auto pa = a.Validate();
  ASSERT_EQ(pa.size(), 2u);
  EXPECT_EQ(pa[0].rfind("quad_decimate", 0), 0u);
  EXPECT_EQ(pa[1].rfind("max_hamming", 0), 0u);
  EXPECT_THROW(markers::AprilTagDetector{a}, std::invalid_argument);
  markers::ArucoDetectorOptions r;
  r.marker_size_m = -1.0;
  r.max_corrected_bits = 99;
  const auto pr = r.Validate();
  ASSERT_EQ(pr.size(), 2u);
  EXPECT_EQ(pr[0].rfind("marker_size_m", 0), 0u);
  EXPECT_EQ(pr[1].rfind("max_corrected_bits", 0), 0u);
}

}  // namespace
}  // namespace waymark
