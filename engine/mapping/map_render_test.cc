// SPDX-License-Identifier: GPL-3.0-or-later
// An M2M map (thesis 5.6, Tables 28–30) on simulator renders read by the FPM detector: five FPM
// markers (13 in the middle is the object, 10, 11, 12 and 14 around it) printed without
// tolerance 0.2 mm above the table top, four views of two grabs at 1280 x 1024 (half the sensor,
// field of view kept), the true rig. The relations against the scene's truth, the object found
// without seeing marker 13, and the map check on a new view.
#include <gtest/gtest.h>

#include <cstdio>

#include "engine/core/units.h"
#include "engine/mapping/map_build.h"
#include "engine/mapping/map_use.h"
#include "engine/markers/fpm_detector.h"
#include "engine/sim/ground_truth.h"
#include "engine/sim/scenario.h"
#include "engine/sim/simulated_camera_pair.h"

namespace waymark::mapping {
namespace {

constexpr double kHalfSizeFpmSigmaPx = 0.035;  // measured sub-pixel noise at 1280 x 1024

std::string Marker(int id, double x_mm, double y_mm, double yaw_deg) {
  return R"({"name": "m)" + std::to_string(id) + R"(", "kind": "fpm", "marker_id": )" +
         std::to_string(id) +
         R"(, "marker_size_mm": 60, "marker_tolerance_mm": 0, "world_from_plane": {"xyz_mm": [)" +
         std::to_string(x_mm) + ", " + std::to_string(y_mm) + R"(, 0.2], "abg_deg": [0, 0, )" +
         std::to_string(yaw_deg) + "]}}";
}

sim::Scenario M2mScenario() {
  const std::string json = R"({"seed": 3, "workstation": {"parts": [], "patterns": [)" +
                           Marker(13, 0, 0, 0) + ", " + Marker(10, -85, 5, 90) + ", " +
                           Marker(11, 5, -85, 0) + ", " + Marker(12, 85, -5, 270) + ", " +
                           Marker(14, -5, 85, 180) + "]}}";
  sim::Scenario s = sim::ParseScenario(json, "m2m.json", {});
  sim::SetResolution(s, 1280, 1024);
  return s;
}

// The default view turned about the world origin (the marker in the middle).
Pose ViewAround(const Pose& default_view, double tilt_deg, double azimuth_deg) {
  const double a = RadFromDeg(azimuth_deg);
  const Eigen::Vector3d axis(std::cos(a), std::sin(a), 0.0);
  const Pose turn(Eigen::Matrix3d(Eigen::AngleAxisd(RadFromDeg(tilt_deg), axis)),
                  Eigen::Vector3d::Zero());
  return (turn * default_view.WithFrames(Frame::Unspecified(), Frame::Unspecified()));
}

MarkerKey Fpm(int id) { return {markers::MarkerType::kFpm, id}; }

TEST(MapRender, MarkerToMarkerMapFromRenderedViews) {
  const sim::Scenario scenario = M2mScenario();
  Pose world_from_left = scenario.world_from_camera_view;
  const Pose default_view = world_from_left;
  sim::SimulatedCameraPair pair(scenario, [&] { return world_from_left; });
  pair.Open();
  const sim::GroundTruth truth = pair.Truth();
  const StereoRig rig(truth.left, truth.right, truth.right_from_left);
  markers::FpmDetectorOptions fpm;
  fpm.min_submarker_diameter_px = 20.0;  // half resolution: the discs are half as large
  const markers::FpmDetector detector(fpm);

  MapBuildInput input;
  input.kind = MapKind::kMarkerToMarker;
  input.reference_marker = Fpm(13);
  input.rig = rig;
  for (const int id : {10, 11, 12, 13, 14}) input.layouts.push_back(detector.Layout(id));
  for (int j = 0; j < 4; ++j) {
    world_from_left = ViewAround(default_view, 8.0, 90.0 * j + 20.0);
    ViewObservation view;
    for (int k = 0; k < 2; ++k) {
      GrabObservation grab;
      const FramePair frames = pair.Grab();
      grab.markers = markers::DetectStereo(detector, frames, rig);
      EXPECT_EQ(grab.markers.markers.size(), 5u) << "view " << j << " grab " << k;
      view.grabs.push_back(std::move(grab));
    }
    input.views.push_back(std::move(view));
  }
  MapBuildOptions options;
  options.min_grabs = 2;
  options.marker_sigma_px = kHalfSizeFpmSigmaPx;
  const MapBuildResult result = BuildMap(input, {}, options);
  ASSERT_TRUE(result.IsUsable()) << result.message;
  for (const ViewRecord& v : result.views) EXPECT_TRUE(v.accepted);
  ASSERT_EQ(result.joint.size(), 4u) << result.joint_report;

  std::map<int, Pose> world_from_marker;
  for (const sim::PlaneTruth& p : truth.planes) {
    if (p.name.size() > 1 && p.name[0] == 'm')
      world_from_marker[std::stoi(p.name.substr(1))] = p.world_from_plane;
  }
  const auto error_mm = [&](const std::vector<MarkerRelation>& relations) {
    double worst = 0.0;
    for (const MarkerRelation& r : relations) {
      const Pose expected = world_from_marker.at(r.marker.id).inverse() * world_from_marker.at(13);
      worst = std::max(worst, MmFromM(Difference(expected, r.marker_from_object).translation_m));
    }
    return worst;
  };
  const double eq52 = error_mm(result.view_mean), joint = error_mm(result.joint);
  std::printf("rendered M2M relations, largest error vs truth: Eq.52 %.4f mm, joint %.4f mm (%s)\n",
              eq52, joint, result.joint_report.c_str());
  // Eq. 52 composes each grab's marker pose: its tilt noise (half resolution: tol_rep α/β
  // ±0.17°, σ ≈ 0.034°) swings the 85 mm lever to marker 13 by σ ≈ 0.05 mm per axis; over 8
  // grabs 0.018 mm per axis, 0.025 mm over both: 3σ = 0.075 mm. The joint estimate fits the
  // pixels of all grabs at once and must meet the M2M target (±0.03 mm) and be no worse.
  EXPECT_LT(eq52, 0.075);
  EXPECT_LE(joint, eq52);
  EXPECT_LT(joint, 0.03);

  // A new view: the object (marker 13) found through the four others, and the map check.
  world_from_left = ViewAround(default_view, 5.0, 45.0);
  markers::StereoDetections seen = markers::DetectStereo(detector, pair.Grab(), rig);
  std::vector<markers::MarkerPose3d> without_13;
  for (const markers::MarkerPose3d& m : seen.markers) {
    if (m.id != 13) without_13.push_back(m);
  }
  LocateOptions locate;
  locate.marker_sigma_px = kHalfSizeFpmSigmaPx;
  const LocateResult located = LocateObject(result.map, rig, without_13, locate);
  ASSERT_TRUE(located.located()) << located.message;
  EXPECT_TRUE(located.dropped.empty()) << located.message;
  const Pose camera_from_13 = world_from_left.inverse() * world_from_marker.at(13);
  const double through_map_mm =
      MmFromM(Difference(camera_from_13, *located.camera_from_object).translation_m);
  std::printf("object through the rendered M2M map: %.4f mm from the truth\n", through_map_mm);
  EXPECT_LT(through_map_mm, 0.05);
  const MapCheckResult check = CheckMap(result.map, rig, {seen}, locate);
  EXPECT_TRUE(check.holds()) << check.message;
}

}  // namespace
}  // namespace waymark::mapping
