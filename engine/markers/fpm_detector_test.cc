// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/markers/fpm_detector.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/random.h"
#include "engine/pattern/fpm_pattern.h"

namespace waymark::markers {
namespace {

// Rasterises a pattern through a plane-to-image homography with 4 x 4 supersampling (a
// simulator-free image for unit tests; tests/integration renders through the real simulator).
Image8 Rasterise(const pattern::PlanarPattern& p, const Eigen::Matrix3d& image_from_plane,
                 int width, int height, double noise_dn, std::uint64_t seed) {
  const Eigen::Matrix3d plane_from_image = image_from_plane.inverse();
  Image8 image(width, height);
  Random rng(seed);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      double sum = 0.0;
      for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) {
          const Eigen::Vector3d q =
              plane_from_image * Eigen::Vector3d(x - 0.375 + 0.25 * i, y - 0.375 + 0.25 * j, 1.0);
          sum += p.Reflectance(q.hnormalized()).value_or(0.4);
        }
      }
      const double v = 20.0 + 200.0 * sum / 16.0 + noise_dn * rng.Normal();
      image.at(x, y) = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  return image;
}

// Plane (metres, y up) to image (px, y down): scale, in-plane rotation, a little perspective.
Eigen::Matrix3d View(double px_per_m, double angle_rad, double perspective, int width, int height) {
  Eigen::Matrix3d h;
  const double c = std::cos(angle_rad) * px_per_m, s = std::sin(angle_rad) * px_per_m;
  h << c, s, width / 2.0, s, -c, height / 2.0, perspective, 0.3 * perspective, 1.0;
  return h;
}

TEST(FpmDetectorTest, OptionsValidateNamesEveryBadField) {
  FpmDetectorOptions o;
  EXPECT_TRUE(o.Validate().empty());
  o.marker_size_m = 0.0;
  o.min_submarker_diameter_px = 5.0;
  o.min_circularity = 1.5;
  o.min_code_probability = 0.4;
  o.min_corner_submarkers = 2;
  o.saddle_sigma_fraction = 0.3;
  const auto problems = o.Validate();
  ASSERT_EQ(problems.size(), 6u);
  for (const char* field :
       {"marker_size_m", "min_submarker_diameter_px", "min_circularity", "min_code_probability",
        "min_corner_submarkers", "saddle_sigma_fraction"}) {
    bool named = false;
    for (const auto& p : problems) named = named || p.rfind(field, 0) == 0;
    EXPECT_TRUE(named) << field;
  }
  EXPECT_THROW(FpmDetector{o}, std::invalid_argument);
  FpmDetectorOptions d;
  d.downsample = 4;
  d.min_submarker_diameter_px = 20;
  ASSERT_EQ(d.Validate().size(), 1u);
  EXPECT_EQ(d.Validate()[0].rfind("downsample", 0), 0u);
}

TEST(FpmDetectorTest, LayoutIsTheSubmarkerCentres) {
  FpmDetectorOptions o;
  o.marker_size_m = 0.05;
  const MarkerLayout layout = FpmDetector(o).Layout(9);
  EXPECT_EQ(layout.type, MarkerType::kFpm);
  EXPECT_EQ(layout.id, 9);
  EXPECT_DOUBLE_EQ(layout.size_m, 0.05);
  ASSERT_EQ(layout.points.size(), 5u);
  EXPECT_EQ(layout.points[0].name, "sub_1");
  EXPECT_NEAR(layout.points[0].position_m.x(), -0.015, 1e-12);
  EXPECT_NEAR(layout.points[2].position_m.y(), 0.015, 1e-12);
  EXPECT_EQ(layout.points[4].name, "sub_id");
  EXPECT_NEAR(layout.points[4].position_m.norm(), 0.0, 1e-12);
}

TEST(FpmDetectorTest, RasterisedMarkerFoundAtTheHomographyImageOfItsCentres) {
  const auto p = pattern::MakeFpmMarker(11, 60.0, 0.0, 1);
  const Eigen::Matrix3d h = View(3000.0, 0.6, 0.8, 320, 320);
  const Image8 image = Rasterise(p, h, 320, 320, 2.0, 5);
  FpmDetectorOptions o;
  o.min_submarker_diameter_px = 24;
  const ImageDetections d = FpmDetector(o).Detect(image, CameraModel());
  std::string reasons;
  for (const auto& r : d.rejected) {
    reasons += "(" + std::to_string(r.position_px.x()) + ", " + std::to_string(r.position_px.y()) +
               "): " + r.reason + "\n";
  }
  ASSERT_EQ(d.markers.size(), 1u) << reasons;
  EXPECT_EQ(d.markers[0].id, 11);
  for (int k = 0; k < 5; ++k) {
    const Eigen::Vector2d truth =
        (h * pattern::FpmSubmarkerCentre(k + 1, 0.06).homogeneous()).hnormalized();
    ASSERT_TRUE(d.markers[0].points_px[static_cast<std::size_t>(k)].has_value())
        << k << " at " << truth.transpose() << "\n"
        << reasons;
    // 2 DN noise on a 200 DN contrast: sigma ~ 0.01 px; 4 x 4 supersampling adds a few 0.01 px.
    EXPECT_LT((*d.markers[0].points_px[static_cast<std::size_t>(k)] - truth).norm(), 0.08) << k;
  }
}

TEST(FpmDetectorTest, UniformAndNoiseImagesGiveNothing) {
  FpmDetectorOptions o;
  o.min_submarker_diameter_px = 24;
  const FpmDetector detector(o);
  EXPECT_TRUE(detector.Detect(Image8(200, 160, 128), CameraModel()).markers.empty());
  Image8 noise(200, 160);
  Random rng(3);
  for (auto& v : noise.pixels) v = static_cast<std::uint8_t>(rng.Uniform(0.0, 255.0));
  EXPECT_TRUE(detector.Detect(noise, CameraModel()).markers.empty());
  EXPECT_THROW(detector.Detect(Image8(), CameraModel()), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::markers
