// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Renderer of the simulator: images of a Scene through a CameraModel at a camera pose.
//
// Per pixel the sensor area is supersampled. Each sample goes through the lens model (distorted
// pixel -> ray, the inverse of CameraModel::Project), hits the nearest plane or mesh, evaluates
// the plane's vector pattern analytically (no texture resampling), and is shaded (Lambert +
// ambient, directional and point lights, cast shadows of meshes). Sampling is edge-adaptive:
// samples at the pixel corners are shared between neighbours (traced on a 2-px lattice and
// interpolated inside uniform 2 x 2 cells when every feature in view spans >= 4 px); a pixel
// whose four corners hit the same region with (nearly) the same radiance is their mean, any
// other pixel is integrated along N scanlines whose region transitions are found by bisection
// (exact coverage for straight edges). Defocus is a thin-lens circle of confusion per pixel depth
// (a gather blur with the receiver's blur disc), then noise (shot + read, scaled by gain) and 8-bit
// quantisation. Rows are rendered by all hardware threads; the result does not depend on the
// thread count.
//
// Units: radiance is reflectance x irradiance (a white Lambertian surface facing a unit light is
// 1); depth is z in the camera frame, metres; pixel convention as in camera_model.h.

#include <cstdint>
#include <vector>

#include "engine/camera/camera_model.h"
#include "engine/camera/frame_pair.h"
#include "engine/geometry/pose.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace waymark::sim {

struct RadianceImage {
  int width = 0;
  int height = 0;
  std::vector<float> radiance;  // row-major, mean over each pixel's area
  std::vector<float> depth_m;   // row-major, mean camera-frame z of the pixel's samples; 0: none
  float at(int x, int y) const { return radiance[static_cast<std::size_t>(y) * width + x]; }
};

struct RenderStats {
  std::int64_t pixels = 0;
  std::int64_t refined_pixels = 0;  // pixels that got N x N samples
  std::int64_t samples = 0;         // rays traced from the camera (corners + refinement)
  std::int64_t blurred_pixels = 0;  // pixels with a blur disc > 0.05 px
  int coarse_step_px = 1;           // corner lattice step used by the last render
};

class Renderer {
 public:
  Renderer(const Scene& scene, const RenderOptions& options);

  // Mean radiance per pixel, before defocus and noise.
  RadianceImage RenderRadiance(const CameraModel& camera, const Pose& world_from_camera,
                               RenderStats* stats = nullptr) const;
  // Thin-lens blur of `image` by its per-pixel depth (receiver's circle of confusion).
  RadianceImage ApplyDefocus(RadianceImage image, const CameraOptions& optics,
                             RenderStats* stats = nullptr) const;
  // RenderRadiance, then ApplyDefocus when options.defocus.
  RadianceImage RenderOptics(const CameraModel& camera, const CameraOptions& optics,
                             const Pose& world_from_camera, RenderStats* stats = nullptr) const;

  // The naive baseline for the benchmark: a fixed n x n regular supersampling of every pixel
  // (no corner sharing, no adaptivity), same lens model and shading.
  RadianceImage RenderRadianceFixed(const CameraModel& camera, const Pose& world_from_camera,
                                    int samples_per_axis) const;

  int threads() const { return threads_; }

 private:
  const Scene& scene_;
  RenderOptions options_;
  int threads_ = 1;
};

// Sensor: radiance -> electrons (exposure) -> shot noise -> gain + read noise -> 8-bit DN.
//   mean DN = black_level + radiance * electrons_per_us * exposure_us * (255 / full_well) * gain
//   noise σ² (DN²) = (255 / full_well * gain)² * electrons + (read_noise_dn * gain)²
// Deterministic for a given seed (rows keyed separately, thread independent).
Image8 ExposeImage(const RadianceImage& image, const NoiseOptions& noise, double exposure_us,
                   double gain_db, double electrons_per_us, std::uint64_t seed);

// Expected mean and standard deviation (DN, before clamping and rounding) of a pixel of the
// given radiance under the sensor model above.
void ExpectedPixelStatistics(double radiance, const NoiseOptions& noise, double exposure_us,
                             double gain_db, double electrons_per_us, double& mean_dn,
                             double& sigma_dn);

}  // namespace waymark::sim
