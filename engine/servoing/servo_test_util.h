// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Ground truth for the servoing tests and the servo experiments (no rendering): the demo
// workstation (DefaultScenario: the part with FPM markers 5–8 around it) in front of a simulated
// UR10, and a projected-marker observer — every marker's layout points projected through the TRUE
// rig from the TRUE camera pose (the simulated robot's true flange times the true hand-eye),
// Gaussian pixel noise added, then triangulated with the measuring rig, fitted and located
// through the map exactly as markers::DetectStereo + mapping::LocateObject do after detection.
// A marker counts as seen only when all its layout points fall inside both images. Uses ground
// truth, so it belongs to tests and experiments only (never to the algorithms under test).
// Frames: everything here is expressed in the robot base frame of the current docking.

#include <cmath>
#include <functional>
#include <random>
#include <utility>
#include <vector>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/mapping/map_use.h"
#include "engine/markers/fpm_detector.h"
#include "engine/markers/stereo_pose.h"
#include "engine/servoing/map_observer.h"
#include "engine/servoing/servo.h"
#include "engine/sim/robot_error_model.h"
#include "engine/sim/scenario.h"
#include "engine/sim/sim_robot.h"

namespace waymark::servoing::testing {

inline Pose XyzDeg(double x_mm, double y_mm, double z_mm, double a_deg, double b_deg,
                   double g_deg) {
  Vector6d v;
  v << x_mm, y_mm, z_mm, a_deg, b_deg, g_deg;
  return Pose::FromXyzMmEulerDeg(v);
}

inline Pose TzM(double z_m) {
  return Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, z_m));
}

// The demo cell's truth in the base frame of one docking.
struct DemoCell {
  sim::Scenario scenario;
  StereoRig rig;            // the true rig
  Pose flange_from_camera;  // true hand-eye
  Pose flange_from_tool;    // the test gripper's TCP
  Pose object_from_grasp;   // tool z into the object, at its origin (the hole)
  Pose base_from_object;    // true
  std::vector<std::pair<int, Pose>> base_from_marker;  // true, FPM ids 5..8
  mapping::MarkerMap map;        // relations from the truth, small covariances
  double start_offset_m = 0.35;  // where the tool was designed to see the object centred

  // The true tool pose that the approach should reach at `offset_m`.
  Pose TargetTool(double offset_m = 0.0) const {
    return base_from_object * object_from_grasp * TzM(-offset_m);
  }
  // The flange pose (true) that puts the tool there.
  Pose TargetFlange(double offset_m) const {
    return TargetTool(offset_m) * flange_from_tool.inverse();
  }
};

// `world_from_base`: the docking (the scenario's nominal one when unset); `grasp_yaw_deg` turns
// the grasp about the object's z axis; the object moves by `object_shift_mm` in the table plane
// (placements) with its markers (a rigid setup).
inline DemoCell MakeDemoCell(std::optional<Pose> world_from_base = std::nullopt,
                             double grasp_yaw_deg = 0.0,
                             const Eigen::Vector2d& object_shift_mm = Eigen::Vector2d::Zero(),
                             double object_yaw_deg = 0.0) {
  DemoCell cell;
  cell.scenario = sim::DefaultScenario();
  const sim::Scenario& s = cell.scenario;
  cell.rig = StereoRig(s.rig.left.Model(), s.rig.right.Model(), s.right_from_left());
  cell.flange_from_camera = s.rig.flange_from_camera.WithFrames({}, {});
  const Pose base_from_world =
      world_from_base.value_or(s.world_from_base).WithFrames({}, {}).inverse();
  // The placement: a rigid move of the part and its markers about the world origin.
  const Pose placement =
      XyzDeg(object_shift_mm.x(), object_shift_mm.y(), 0.0, 0.0, 0.0, object_yaw_deg);
  const Pose world_from_object =
      placement * s.workstation.parts.front().world_from_object.WithFrames({}, {});
  cell.base_from_object = base_from_world * world_from_object;
  cell.object_from_grasp = XyzDeg(0, 0, 0, 180.0, 0.0, grasp_yaw_deg);
  // The tool: its TCP where the left camera's optical axis is 450 mm away at the start offset,
  // its z axis along the flange's: the object is centred in view at start_offset_m.
  const Eigen::Vector3d p_f = cell.flange_from_camera * Eigen::Vector3d(0.0, 0.0, 0.45);
  cell.flange_from_tool =
      Pose(Eigen::Matrix3d::Identity(), p_f - Eigen::Vector3d(0.0, 0.0, cell.start_offset_m));
  cell.map.kind = mapping::MapKind::kMarkerToObject;
  for (const sim::PatternPlacement& p : s.workstation.patterns) {
    if (p.kind != sim::PatternKind::kFpm && p.kind != sim::PatternKind::kSquareMarker) continue;
    const Pose world_from_marker = placement * p.world_from_plane.WithFrames({}, {});
    cell.base_from_marker.emplace_back(p.marker_id, base_from_world * world_from_marker);
    mapping::MarkerRelation r;
    r.marker = {markers::MarkerType::kFpm, p.marker_id};
    r.marker_from_object = (world_from_marker.inverse() * world_from_object)
                               .WithFrames(Frame::Marker(p.marker_id), Frame::Object());
    Vector6d sigma;
    sigma << RadFromDeg(0.005), RadFromDeg(0.005), RadFromDeg(0.005), MFromMm(0.01), MFromMm(0.01),
        MFromMm(0.01);
    r.covariance = sigma.cwiseProduct(sigma).asDiagonal();
    r.views = 10;
    cell.map.relations.push_back(r);
  }
  return cell;
}

// A simulated robot whose true TCP stands near the cell's start offset: the target flange pose
// moved by up to `spread_mm` / `spread_deg` (uniform per axis, `seed`), joints from the nominal
// IK nearest the home pose.
inline std::unique_ptr<sim::SimulatedRobot> MakeRobot(const DemoCell& cell,
                                                      const sim::RobotErrorOptions& errors,
                                                      std::uint64_t seed, double spread_mm = 20.0,
                                                      double spread_deg = 2.0) {
  std::mt19937_64 rng(seed * 7919 + 13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Pose start = cell.TargetFlange(cell.start_offset_m) *
                     XyzDeg(spread_mm * u(rng), spread_mm * u(rng), spread_mm * u(rng),
                            spread_deg * u(rng), spread_deg * u(rng), spread_deg * u(rng));
  const robot::Ur10Kinematics nominal;
  const robot::NearestIkResult ik = nominal.NearestSolution(start, sim::HomeJoints());
  Require(ik.status == robot::IkStatus::kSolved, "MakeRobot: start pose unreachable");
  return std::make_unique<sim::SimulatedRobot>(errors, seed, ik.solution.joints);
}

// The projected-marker observer (see the top of this file). Failure injection for tests:
// `wild_at` adds `wild_offset` (a centred error on camera_from_object) to that call's sighting;
// `lose_camera_at` throws EnvironmentError(kCamera) from that call on (calls count from 0).
class ProjectedObserver final : public ObjectObserver {
 public:
  ProjectedObserver(const DemoCell& cell, const sim::SimulatedRobot& robot, StereoRig measuring_rig,
                    double sigma_px = 0.026, std::uint64_t seed = 1,
                    mapping::LocateOptions locate = {})
      : cell_(cell),
        robot_(robot),
        rig_(std::move(measuring_rig)),
        sigma_px_(sigma_px),
        rng_(seed * 104729 + 7),
        locate_(locate) {}

  int wild_at = -1;
  Pose wild_offset = XyzDeg(10.0, 0.0, 0.0, 0.0, 0.0, 0.0);
  int lose_camera_at = -1;
  std::function<void(int call)> on_observe;  // called first in every Observe()
  int calls() const { return calls_; }

  ObjectSighting Observe() override {
    const int call = calls_++;
    if (on_observe) on_observe(call);
    if (lose_camera_at >= 0 && call >= lose_camera_at) {
      throw EnvironmentError(EnvironmentKind::kCamera,
                             "simulated camera pair: the link to the left camera was lost");
    }
    const Pose base_from_camera =
        robot_.TrueBaseFromFlange().WithFrames({}, {}) * cell_.flange_from_camera;
    std::vector<markers::MarkerPose3d> seen;
    for (const auto& [id, base_from_marker] : cell_.base_from_marker) {
      auto m = See(id, base_from_camera.inverse() * base_from_marker);
      if (m) seen.push_back(std::move(*m));
    }
    const mapping::LocateResult located = mapping::LocateObject(cell_.map, rig_, seen, locate_);
    ObjectSighting s = SightingFrom(located, 0.0);
    if (call == wild_at && s.located) s.camera_from_object = s.camera_from_object * wild_offset;
    return s;
  }

  // One marker's stereo pose as DetectStereo would build it; nullopt unless every layout point
  // is inside both images.
  std::optional<markers::MarkerPose3d> See(int id, const Pose& camera_from_marker) {
    std::normal_distribution<double> noise(0.0, sigma_px_);
    const markers::MarkerLayout layout = detector_.Layout(id);
    const Pose right_from_left = cell_.rig.right_from_left().WithFrames({}, {});
    markers::MarkerPose3d pose;
    pose.type = markers::MarkerType::kFpm;
    pose.id = id;
    for (const markers::LayoutPoint& lp : layout.points) {
      const Eigen::Vector3d p =
          camera_from_marker * Eigen::Vector3d(lp.position_m.x(), lp.position_m.y(), 0.0);
      if (p.z() <= 0.0) return std::nullopt;
      const auto l = cell_.rig.left().Project(p);
      const auto r = cell_.rig.right().Project(right_from_left * p);
      if (!l || !r || !cell_.rig.left().Contains(*l) || !cell_.rig.right().Contains(*r)) {
        return std::nullopt;
      }
      const auto t = rig_.Triangulate(*l + Eigen::Vector2d(noise(rng_), noise(rng_)),
                                      *r + Eigen::Vector2d(noise(rng_), noise(rng_)));
      if (!t) return std::nullopt;
      pose.points_camera_m.push_back(t->p_in_left);
      pose.triangulation_rms_px.push_back(t->rms_px);
      pose.fit_residual_m.push_back(std::nullopt);
    }
    const markers::MarkerFrameEstimate frame =
        markers::EstimateMarkerFrame(layout, pose.points_camera_m, markers::FrameMethod::kRigidFit);
    if (!frame.camera_from_marker) return std::nullopt;
    pose.camera_from_marker =
        frame.camera_from_marker->WithFrames(Frame::Camera(), Frame::Marker(id));
    return pose;
  }

 private:
  const DemoCell& cell_;
  const sim::SimulatedRobot& robot_;
  StereoRig rig_;
  double sigma_px_;
  std::mt19937_64 rng_;
  mapping::LocateOptions locate_;
  markers::FpmDetector detector_;
  int calls_ = 0;
};

// The setup a calibrated cell hands the servo loop (here: the true hand-eye).
inline ServoSetup SetupFor(const DemoCell& cell, sim::SimulatedRobot& robot) {
  ServoSetup setup;
  setup.flange_from_camera = cell.flange_from_camera;
  setup.flange_from_tool = cell.flange_from_tool;
  setup.object_from_grasp = cell.object_from_grasp;
  setup.wait = [&robot](double s) { robot.AdvanceClock(s); };
  return setup;
}

// The true TCP error at the end of a move: where the point `offset_m` ahead of the true tool
// (TCS_2 of Eq. 91; the TCP itself at offset 0) is against the grasp pose: [x y z] mm in the
// base frame, the distance and the angle, degrees.
struct TcpError {
  Eigen::Vector3d xyz_mm = Eigen::Vector3d::Zero();
  double mm = 0.0, deg = 0.0;
};
inline TcpError TrueTcpError(const DemoCell& cell, const sim::SimulatedRobot& robot,
                             double offset_m = 0.0) {
  const Pose tool =
      robot.TrueBaseFromFlangeSettled().WithFrames({}, {}) * cell.flange_from_tool * TzM(offset_m);
  const Pose target = cell.TargetTool(0.0);
  TcpError e;
  e.xyz_mm = (tool.translation() - target.translation()) * kMmPerM;
  e.mm = e.xyz_mm.norm();
  e.deg = DegFromRad(Difference(tool, target).rotation_rad);
  return e;
}

}  // namespace waymark::servoing::testing
