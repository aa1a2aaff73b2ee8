// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/marker_plate.h"

#include <cmath>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/units.h"

namespace waymark::experiments {
namespace {

Eigen::Matrix3d RotZ(double yaw_rad) {
  return Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// Where the optical axis of a camera at world_from_camera meets the plane z = plane_z.
Eigen::Vector2d AxisOnPlane(const Pose& world_from_camera, double plane_z) {
  const Eigen::Vector3d origin = world_from_camera.translation();
  const Eigen::Vector3d axis = world_from_camera.rotation().col(2);
  Require(axis.z() < -1e-6, "the camera must look down at the table");
  const double t = (plane_z - origin.z()) / axis.z();
  return (origin + t * axis).head<2>();
}

}  // namespace

MarkerPlate MakeMarkerPlate(const MarkerKit& kit, const MarkerPlateOptions& options,
                            std::uint64_t seed) {
  Require(kit.detector != nullptr && kit.make_marker != nullptr,
          "marker kit without detector or pattern");
  Require(kit.plate_ids.size() == 4,
          "a measurement plate needs 4 marker ids, got " + std::to_string(kit.plate_ids.size()));
  Require(options.spacing_mm > 0.0 && options.tolerance_mm >= 0.0 && options.margin_mm >= 0.0,
          "marker plate: spacing_mm > 0, tolerance_mm >= 0 and margin_mm >= 0 required");
  MarkerPlate plate;
  plate.ids = kit.plate_ids;
  plate.marker_size_m = kit.detector->Layout(kit.plate_ids.front()).size_m;
  Require(plate.marker_size_m > 0.0 && MmFromM(plate.marker_size_m) < options.spacing_mm,
          "marker size must be > 0 and below the plate spacing");
  const double s = MFromMm(options.spacing_mm) / 2.0;
  // Plate order A, B, F, G: top-left, top-right, bottom-left, bottom-right.
  const std::array<Eigen::Vector2d, 4> centres = {Eigen::Vector2d(-s, s), Eigen::Vector2d(s, s),
                                                  Eigen::Vector2d(-s, -s), Eigen::Vector2d(s, -s)};
  double half = s + MFromMm(options.margin_mm);
  std::vector<pattern::PlanarPattern> markers;
  for (const int id : kit.plate_ids) {
    markers.push_back(kit.make_marker(id));
    const auto& m = markers.back();
    half = std::max(
        {half, s + m.extent_max().cwiseAbs().maxCoeff(), s + m.extent_min().cwiseAbs().maxCoeff()});
  }
  pattern::PlanarPattern nominal("marker_plate", {-half, -half}, {half, half}, options.reflectance);
  for (int k = 0; k < 4; ++k) {
    const pattern::PlanarPattern& m = markers[static_cast<std::size_t>(k)];
    const Eigen::Vector2d& c = centres[static_cast<std::size_t>(k)];
    // The marker's own light surround, then its shapes; the whole marker is one printed feature
    // (the ±0.1 mm holds between markers).
    nominal.Add(pattern::Rectangle(c + m.extent_min(), c + m.extent_max(), m.background(), k));
    for (pattern::Shape shape : m.nominal_shapes()) {
      shape = shape.Translated(c);
      shape.feature = k;
      nominal.Add(std::move(shape));
    }
    nominal.AddFeaturePoint("marker_" + std::to_string(k), c, k);
  }
  plate.pattern = nominal.MakeManufactured(MFromMm(options.tolerance_mm), seed);
  plate.pattern.Prepare();
  for (int k = 0; k < 4; ++k) {
    const auto point = plate.pattern.FindFeaturePoint("marker_" + std::to_string(k));
    Require(point.has_value(), "plate feature point missing");
    plate.nominal_plate_from_marker.emplace_back(
        Eigen::Matrix3d::Identity(), Eigen::Vector3d(point->nominal.x(), point->nominal.y(), 0.0));
    plate.true_plate_from_marker.emplace_back(
        Eigen::Matrix3d::Identity(), Eigen::Vector3d(point->truth.x(), point->truth.y(), 0.0));
  }
  return plate;
}

PlateBench::PlateBench(const sim::Scenario& scenario, MarkerPlate plate, double height_m)
    : scenario_(scenario), plate_(std::move(plate)), height_m_(height_m) {
  Require(height_m > 0.05 && height_m < 5.0,
          "bench height must be in (0.05, 5) m, got " + std::to_string(height_m));
  scenario_.workstation.patterns.clear();
  scenario_.workstation.parts.clear();
  scene_ = sim::BuildScene(scenario_);
  scene_.planes.push_back({"marker_plate", Pose(), plate_.pattern});
  plate_plane_ = scene_.planes.size() - 1;
  renderer_ = std::make_unique<sim::Renderer>(scene_, scenario_.render);
  rig_ = StereoRig(scenario_.rig.left.Model(), scenario_.rig.right.Model(),
                   scenario_.right_from_left());
  // Left optical axis vertical, image x along world x; the camera hangs above the table centre.
  const Eigen::Matrix3d down = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  world_from_left_ = Pose(down, Eigen::Vector3d(0.0, 0.0, plate_z_m_ + height_m_));
  world_from_right_ = world_from_left_ * scenario_.rig.left_from_right.WithFrames({}, {});
  overlap_centre_ = 0.5 * (AxisOnPlane(world_from_left_, plate_z_m_) +
                           AxisOnPlane(world_from_right_, plate_z_m_));
}

Pose PlateBench::WorldFromPlate(double x_m, double y_m, double yaw_rad) const {
  return Pose(RotZ(yaw_rad),
              Eigen::Vector3d(overlap_centre_.x() + x_m, overlap_centre_.y() + y_m, plate_z_m_));
}

void PlateBench::SetPlatePose(const Pose& world_from_plate) {
  scene_.planes[plate_plane_].world_from_plane = world_from_plate;
}

bool PlateBench::MarkersInView(const Pose& world_from_plate, const std::vector<int>& markers,
                               double margin_px, bool need_right) const {
  const double h = plate_.marker_size_m / 2.0;
  const std::array<Eigen::Vector3d, 4> corners = {
      Eigen::Vector3d(-h, -h, 0), Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(h, h, 0),
      Eigen::Vector3d(-h, h, 0)};
  const auto inside = [&](const CameraModel& camera, const Pose& camera_from_world) {
    for (const int k : markers) {
      const Pose camera_from_marker = camera_from_world * world_from_plate *
                                      plate_.true_plate_from_marker[static_cast<std::size_t>(k)];
      for (const auto& c : corners) {
        const auto px = camera.Project(camera_from_marker * c);
        if (!px || px->x() < margin_px || px->y() < margin_px ||
            px->x() > camera.width() - 1 - margin_px || px->y() > camera.height() - 1 - margin_px) {
          return false;
        }
      }
    }
    return true;
  };
  if (!inside(rig_.left(), world_from_left_.inverse())) return false;
  return !need_right || inside(rig_.right(), world_from_right_.inverse());
}

void PlateBench::Render() {
  left_ = renderer_->RenderOptics(rig_.left(), scenario_.rig.left, world_from_left_);
  right_ = renderer_->RenderOptics(rig_.right(), scenario_.rig.right, world_from_right_);
}

FramePair PlateBench::Expose(std::uint64_t exposure_index) const {
  Require(left_.width > 0, "PlateBench::Expose before Render");
  FramePair pair;
  pair.pair_id = exposure_index;
  const auto& e = scenario_.exposure;
  pair.left =
      sim::ExposeImage(left_, scenario_.noise, e.exposure_us, e.gain_db, e.electrons_per_us,
                       MixSeed(MixSeed(scenario_.seed, HashName("bench:left")), exposure_index));
  pair.right =
      sim::ExposeImage(right_, scenario_.noise, e.exposure_us, e.gain_db, e.electrons_per_us,
                       MixSeed(MixSeed(scenario_.seed, HashName("bench:right")), exposure_index));
  return pair;
}

Pose PlateBench::TrueCameraFromMarker(int index) const {
  return world_from_left_.inverse() * scene_.planes[plate_plane_].world_from_plane *
         plate_.true_plate_from_marker[static_cast<std::size_t>(index)];
}

}  // namespace waymark::experiments
