// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The thesis's marker measurement plate (5.5, Figures 97, 104, 108): four markers of one type at
// 170 mm nominal spacing on an aluminium composite plate, printed with ±0.1 mm absolute accuracy
// between the markers; and a small simulated stereo bench that looks straight down at a table and
// renders the plate at any pose in the table plane (render once, expose many times).
//
// Frames and units: plate frame: origin at the plate centre, x to the right, y up, z out of the
// printed face (the marker frames MCS are the plate frame shifted to each marker's centre);
// world = simulator workstation frame (table top z = 0); metres internally.

#include <array>
#include <cstdint>
#include <vector>

#include "engine/camera/frame_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/geometry/pose.h"
#include "engine/pattern/planar_pattern.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"
#include "tests/experiments/marker_kits.h"

namespace waymark::experiments {

struct MarkerPlateOptions {
  double spacing_mm = 170.0;  // nominal distance between neighbouring marker centres, mm
  double tolerance_mm = 0.1;  // ± print accuracy between two markers, mm (manufacturer)
  double margin_mm = 15.0;    // light plate border outside the markers, mm
  double reflectance = 0.85;  // plate background (white print)
};

struct MarkerPlate {
  pattern::PlanarPattern pattern;  // as printed (true geometry), prepared
  std::vector<int> ids;            // A, B, F, G
  // Per marker (plate order): nominal and true (as printed) plate_from_marker.
  std::vector<Pose> nominal_plate_from_marker;
  std::vector<Pose> true_plate_from_marker;
  double marker_size_m = 0.0;  // outer side of one marker (from the detector's layout)
};

// The four markers of `kit` on one plate; the print error is drawn from `seed`.
MarkerPlate MakeMarkerPlate(const MarkerKit& kit, const MarkerPlateOptions& options,
                            std::uint64_t seed);

// Names of the distance pairs the thesis evaluates (A/B, F/G, A/F, B/G) as plate indices.
inline constexpr std::array<std::array<int, 2>, 4> kPlatePairs = {{{0, 1}, {2, 3}, {0, 2}, {1, 3}}};

// A stereo pair looking straight down at the table (left optical axis vertical) from
// `height_m` above the plate's face, with the scenario's cameras, noise and lights. The
// plate's pose in the table plane is set per view.
class PlateBench {
 public:
  PlateBench(const sim::Scenario& scenario, MarkerPlate plate, double height_m);

  // Pose of the plate lying on the table: in-plane position of its centre relative to the
  // point below the middle of the stereo overlap, and rotation about the table normal.
  Pose WorldFromPlate(double x_m, double y_m, double yaw_rad) const;
  void SetPlatePose(const Pose& world_from_plate);
  // True when every corner of every marker with index in `markers` projects into both images
  // with `margin_px` to spare (left only for a monocular kit).
  bool MarkersInView(const Pose& world_from_plate, const std::vector<int>& markers,
                     double margin_px, bool need_right) const;

  // Renders both cameras (optics only, before noise) at the current plate pose.
  void Render();
  // Exposes the last rendering with noise stream `exposure_index` (a new grab of a static view).
  FramePair Expose(std::uint64_t exposure_index) const;

  // Ground truth: camera_from_marker of plate marker i (as printed) at the current plate pose.
  Pose TrueCameraFromMarker(int index) const;
  const StereoRig& rig() const { return rig_; }  // the true rig, standing in for a calibration
  const MarkerPlate& plate() const { return plate_; }
  const sim::Scenario& scenario() const { return scenario_; }
  const Pose& world_from_left() const { return world_from_left_; }
  double height_m() const { return height_m_; }

 private:
  sim::Scenario scenario_;
  MarkerPlate plate_;
  double height_m_ = 0.45;
  double plate_z_m_ = 0.003;  // face of the plate above the table top
  sim::Scene scene_;
  std::size_t plate_plane_ = 0;
  std::unique_ptr<sim::Renderer> renderer_;
  StereoRig rig_;
  Pose world_from_left_;
  Pose world_from_right_;
  Eigen::Vector2d overlap_centre_ = Eigen::Vector2d::Zero();  // on the plate plane, world xy
  sim::RadianceImage left_;
  sim::RadianceImage right_;
};

}  // namespace waymark::experiments
