// SPDX-License-Identifier: GPL-3.0-or-later
// The live observer on simulator renders: the demo workstation's four FPM markers seen from the
// simulated robot's true camera pose, read by the FPM detector, located through a map; a lost
// camera pair.
#include "engine/servoing/map_observer.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/markers/fpm_detector.h"
#include "engine/servoing/servo_test_util.h"
#include "engine/sim/simulated_camera_pair.h"

namespace waymark::servoing {
namespace {

TEST(MapObserverTest, LocatesTheObjectInRenderedImagesAndReportsALostCamera) {
  const testing::DemoCell cell = testing::MakeDemoCell();
  sim::RobotErrorOptions perfect;
  perfect.perfect = true;
  auto robot = testing::MakeRobot(cell, perfect, 1, 0.0, 0.0);  // at the start offset
  // The demo markers as exactly printed FPMs, without the part (it adds nothing here), at
  // half the sensor size (field of view kept).
  sim::Scenario s = cell.scenario;
  s.workstation.parts.clear();
  for (sim::PatternPlacement& p : s.workstation.patterns) {
    if (p.kind == sim::PatternKind::kSquareMarker) p.kind = sim::PatternKind::kFpm;
    p.marker_tolerance_mm = 0.0;
  }
  s.render.shadows = false;
  sim::SetResolution(s, 1280, 1024);
  const Pose world_from_base = s.world_from_base.WithFrames({}, {});
  sim::SimulatedCameraPair cameras(s, [&] {
    return world_from_base * robot->TrueBaseFromFlange().WithFrames({}, {}) *
           cell.flange_from_camera;
  });
  cameras.Open();
  const StereoRig rig(s.rig.left.Model(), s.rig.right.Model(), s.right_from_left());
  const markers::FpmDetector detector;
  mapping::LocateOptions locate;
  locate.marker_sigma_px = 0.035;  // FPM sub-pixel noise at 1280 x 1024 (map_render_test.cc)
  MapObserver observer(cameras, detector, rig, cell.map, locate);

  const ObjectSighting seen = observer.Observe();
  ASSERT_TRUE(seen.located) << seen.why;
  EXPECT_EQ(seen.markers_used, 4);
  EXPECT_GT(seen.seconds, 0.0);
  const Pose truth =
      (robot->TrueBaseFromFlange().WithFrames({}, {}) * cell.flange_from_camera).inverse() *
      cell.base_from_object;
  const PoseDifference d = Difference(seen.camera_from_object.WithFrames({}, {}), truth);
  std::printf(
      "rendered 1280 x 1024: object %.3f mm / %.4f deg from the truth; grab %.0f ms, "
      "detection + map %.0f ms\n",
      MmFromM(d.translation_m), DegFromRad(d.rotation_rad), 1e3 * observer.last_grab_seconds(),
      1e3 * observer.last_compute_seconds());
  // Four 60 mm markers at ~450 mm, 0.035 px: the marker-to-object lever makes this ~0.1 mm.
  EXPECT_LT(MmFromM(d.translation_m), 0.3);
  EXPECT_LT(DegFromRad(d.rotation_rad), 0.1);

  cameras.InjectFailure("the left camera stopped answering");
  EXPECT_THROW(observer.Observe(), EnvironmentError);
  // The failed pair stays closed: the loop's next grab fails too.
  const ServoResult r = ServoToOffset(*robot, observer, testing::SetupFor(cell, *robot),
                                      cell.start_offset_m, true, {});
  EXPECT_EQ(r.status, ServoStatus::kCameraLost) << r.message;
  EXPECT_EQ(robot->State(), robot::RobotState::kStopped);
  EXPECT_EQ(robot->moves_executed(), 0);
  EXPECT_NE(r.message.find("the cameras failed"), std::string::npos) << r.message;
}

TEST(MapObserverTest, BadOptionsAreBadInput) {
  const testing::DemoCell cell = testing::MakeDemoCell();
  sim::SimulatedCameraPair cameras(cell.scenario);
  const markers::FpmDetector detector;
  mapping::LocateOptions locate;
  locate.min_markers = 0;
  EXPECT_THROW(MapObserver(cameras, detector, cell.rig, cell.map, locate), BadInput);
}

}  // namespace
}  // namespace waymark::servoing
