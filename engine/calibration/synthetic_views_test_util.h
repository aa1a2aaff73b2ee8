// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Test-only synthetic calibration data: a known plate, known cameras and rig (thesis-like),
// plate placements and noisy observations. Included by the calibration tests only.

#include <cmath>
#include <random>
#include <vector>

#include "engine/calibration/camera_calibration.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"

namespace waymark::calibration {

// 7 x 7 marks at 18.75 mm: the outer marks are 112.5 mm apart, as P0–P3 of the thesis's plate.
inline std::vector<Eigen::Vector3d> PlatePoints() {
  std::vector<Eigen::Vector3d> points;
  for (int r = 0; r < 7; ++r) {
    for (int c = 0; c < 7; ++c)
      points.emplace_back(c * 0.01875 - 0.05625, r * 0.01875 - 0.05625, 0);
  }
  return points;
}

inline CameraModel TrueLeft() {
  return CameraModel(2560, 2048, Intrinsics{2502.3, 2501.1, 1285.2, 1019.7, 0.0},
                     Distortion{-0.118, 0.094, -0.021, 3e-4, -2e-4});
}
inline CameraModel TrueRight() {
  return CameraModel(2560, 2048, Intrinsics{2497.8, 2498.6, 1273.9, 1030.4, 0.0},
                     Distortion{-0.121, 0.101, -0.030, -1e-4, 2.5e-4});
}
inline Pose TrueRightFromLeft() {
  Vector6d left_from_right;
  left_from_right << 113.68, 0.18, 13.70, -0.37, -13.69, -0.29;  // Table 9
  return Pose::FromXyzMmEulerDeg(left_from_right).inverse();
}

// Plate placements around 450 mm, tilted up to ±35° (the thesis: 20 flat + 40 tilted views).
inline std::vector<Pose> PlatePoses(int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> tilt(-35.0, 35.0);
  std::uniform_real_distribution<double> spin(-180.0, 180.0);
  // Centres spread over the whole field of view (about 460 x 370 mm at 450 mm), as the coverage
  // advice asks a technician to do; marks outside the image are simply not observed.
  std::uniform_real_distribution<double> x(-0.17, 0.17);
  std::uniform_real_distribution<double> y(-0.13, 0.13);
  std::uniform_real_distribution<double> z(0.42, 0.48);
  std::vector<Pose> poses;
  for (int i = 0; i < count; ++i) {
    const bool flat = i < count / 3;
    const Eigen::Matrix3d r =
        RotationFromEuler({RadFromDeg(flat ? 0.0 : tilt(rng)), RadFromDeg(flat ? 0.0 : tilt(rng)),
                           RadFromDeg(spin(rng))});
    poses.emplace_back(r, Eigen::Vector3d(x(rng) + 0.057, y(rng), z(rng)));
  }
  return poses;
}

inline PlateObservation Observe(const CameraModel& cam, const Pose& camera_from_plate,
                                const std::vector<Eigen::Vector3d>& plate, double sigma_px,
                                std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, sigma_px);
  PlateObservation obs;
  for (std::size_t i = 0; i < plate.size(); ++i) {
    const auto pixel = cam.Project(camera_from_plate * plate[i]);
    if (!pixel || !cam.Contains(*pixel)) continue;
    obs.point_ids.push_back(static_cast<int>(i));
    obs.pixels.push_back(*pixel + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  return obs;
}

// Hand-eye ground truth: X = flange_from_camera of Table 34 (^c T_f), and Z = base_from_plate.
inline Pose TrueX() {
  Vector6d camera_from_flange;  // Table 34 (^c T_f), angles signed
  camera_from_flange << 68.69, 124.6, -57.47, 11.26, 352.58 - 360.0, 1.87;
  return Pose::FromXyzMmEulerDeg(camera_from_flange).inverse();
}

inline Pose TrueZ() {
  return Pose(RotationFromEuler({0.0, 0.0, RadFromDeg(25.0)}), Eigen::Vector3d(0.75, 0.12, 0.02));
}

// camera_from_plate looking at the plate centre from a tilt (deg) and azimuth, at ~450 mm.
inline Pose LookAt(double tilt_deg, double azimuth_deg, double roll_deg, double distance_m) {
  const double t = RadFromDeg(tilt_deg);
  const double a = RadFromDeg(azimuth_deg);
  const Eigen::Vector3d centre(std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t));
  const Eigen::Vector3d camera = distance_m * centre;
  const Eigen::Vector3d z_axis = -centre;  // towards the plate centre
  Eigen::Vector3d x_axis = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z_axis) * z_axis;
  x_axis.normalize();
  const Eigen::Vector3d y_axis = z_axis.cross(x_axis);
  Eigen::Matrix3d plate_from_camera;
  plate_from_camera << x_axis, y_axis, z_axis;
  plate_from_camera = plate_from_camera * RotationFromEuler({0, 0, RadFromDeg(roll_deg)});
  return Pose(plate_from_camera, camera).inverse();
}

}  // namespace waymark::calibration
