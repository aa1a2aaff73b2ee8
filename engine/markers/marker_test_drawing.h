// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Test helper: draws a planar pattern into a small image by point sampling (4 x 4 samples per
// pixel through the lens model, no blur) with optional Gaussian noise, so detector unit tests
// do not depend on the simulator.

#include <algorithm>
#include <cmath>

#include "engine/camera/camera_model.h"
#include "engine/camera/frame_pair.h"
#include "engine/core/random.h"
#include "engine/geometry/pose.h"
#include "engine/pattern/planar_pattern.h"

namespace waymark::markers {

inline Image8 Draw(const pattern::PlanarPattern& p, const CameraModel& camera,
                   const Pose& camera_from_marker, double noise_dn, std::uint64_t seed) {
  Image8 image(camera.width(), camera.height());
  const Pose marker_from_camera = camera_from_marker.inverse();
  const Eigen::Vector3d origin = marker_from_camera.translation();
  Random random(seed);
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      double sum = 0.0;
      for (int s = 0; s < 16; ++s) {
        const Eigen::Vector2d px(u - 0.375 + 0.25 * (s % 4), v - 0.375 + 0.25 * (s / 4));
        const auto ray = camera.Unproject(px);
        double r = 0.3;
        if (ray) {
          const Eigen::Vector3d d = marker_from_camera.rotation() * *ray;
          if (std::abs(d.z()) > 1e-12) {
            const double t = -origin.z() / d.z();
            const Eigen::Vector3d hit = origin + t * d;
            r = p.Reflectance(hit.head<2>()).value_or(0.3);
          }
        }
        sum += r;
      }
      const double dn = 10.0 + 220.0 * sum / 16.0 + noise_dn * random.Normal();
      image.at(u, v) = static_cast<std::uint8_t>(std::clamp(std::lround(dn), 0L, 255L));
    }
  }
  return image;
}

}  // namespace waymark::markers
