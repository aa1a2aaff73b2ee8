// SPDX-License-Identifier: GPL-3.0-or-later
// Test fixture for the `waymark-cli job run` contract (tests/cli/job_run.sh): a store holding what
// a technician would have made before running jobs on the simulated cell of a scenario — an active
// stereo calibration (rig "sim-rig"), an active hand-eye (robot "sim-ur10"), the pick station's
// M2M map and the place station's M2O map — so the CLI's normal path (everything from the store)
// can be tested in seconds. LABELLED TRUTH: the calibrations are the simulator's true rig and
// hand-eye; the maps are built by mapping::BuildMap from projected marker points (pixel noise)
// and, for the M2O map, the true object pose with a small noise. Never used outside tests.
//
// Usage: job_store_fixture DB SCENARIO WIDTH HEIGHT

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/mapping/map_build.h"
#include "engine/sim/scenario.h"
#include "engine/store/sqlite_store.h"
#include "engine/workflows/map_store.h"
#include "engine/workflows/sim_job_cell.h"

using namespace waymark;

namespace {

store::CameraParameters Parameters(const CameraModel& camera) {
  store::CameraParameters p;
  p.width_px = camera.width();
  p.height_px = camera.height();
  const Eigen::Matrix3d k = camera.K();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) p.camera_matrix[static_cast<std::size_t>(3 * r + c)] = k(r, c);
  }
  const Distortion& d = camera.distortion();
  p.distortion = {d.k1, d.k2, d.p1, d.p2, d.k3};
  return p;
}

// The left camera looking down at `world_from_target` from 450 mm, tilted by `tilt_deg` towards
// `azimuth_deg`.
Pose ViewOf(const Pose& world_from_target, double tilt_deg, double azimuth_deg) {
  const double a = RadFromDeg(azimuth_deg);
  const Eigen::Vector3d axis(std::cos(a), std::sin(a), 0.0);
  const Eigen::Matrix3d down = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(RadFromDeg(tilt_deg), axis).toRotationMatrix();
  const Eigen::Vector3d centre = world_from_target.translation();
  const Eigen::Matrix3d r = turn * down;
  // The target 450 mm in front of the camera, 57 mm left of it (the pair's convergence point).
  const Eigen::Vector3d camera = centre - r * Eigen::Vector3d(0.057, 0.0, 0.45);
  return Pose(r, camera);
}

void SaveMap(store::Store& store, workflows::SimJobCell& cell, workflows::JobStation station,
             std::uint64_t seed) {
  const workflows::SimStationTruth& st = cell.Station(station);
  workflows::ProjectedObserverOptions po;
  po.seed = seed;
  auto observer = cell.ProjectedObserver(station, cell.TrueMap(station), cell.TrueRig(), po);
  workflows::MapBuildSessionResult r;
  r.status = workflows::MapBuildSessionStatus::kOk;
  r.target = cell.Target(station);
  mapping::MapBuildInput& input = r.input;
  input.kind = st.kind;
  input.reference_marker = st.reference_marker;
  input.rig = cell.TrueRig();
  input.layouts = cell.Layouts(station);
  Random noise(seed + 7);
  const Pose world_from_centre = st.world_from_part;
  for (int j = 0; j < 6; ++j) {
    const Pose world_from_left = ViewOf(world_from_centre, j == 0 ? 0.0 : 12.0, 60.0 * j);
    mapping::ViewObservation view;
    for (int k = 0; k < 3; ++k) {
      mapping::GrabObservation grab;
      grab.markers = observer->SeeMarkers(world_from_left);
      if (st.kind == mapping::MapKind::kMarkerToObject) {
        detection::StereoObjectDetection d;
        const Pose camera_from_object = world_from_left.inverse() * st.world_from_part;
        Vector6d sd;
        sd << RadFromDeg(0.03), RadFromDeg(0.03), RadFromDeg(0.03), 3e-5, 3e-5, 1e-4;
        const Eigen::Vector3d w(sd(0) * noise.Normal(), sd(1) * noise.Normal(),
                                sd(2) * noise.Normal());
        const Eigen::Vector3d v(sd(3) * noise.Normal(), sd(4) * noise.Normal(),
                                sd(5) * noise.Normal());
        d.camera_from_object = Pose(
            Eigen::AngleAxisd(w.norm(), w.norm() > 0 ? w.normalized() : Eigen::Vector3d::UnitZ())
                    .toRotationMatrix() *
                camera_from_object.rotation(),
            camera_from_object.translation() + v, Frame::Camera(), Frame::Object());
        d.covariance = sd.cwiseProduct(sd).asDiagonal();
        grab.object = d;
      }
      view.grabs.push_back(std::move(grab));
    }
    input.views.push_back(std::move(view));
  }
  r.build = mapping::BuildMap(input);
  if (!r.build.IsUsable()) {
    throw std::runtime_error(st.name + ": the fixture map did not build: " + r.build.message);
  }
  workflows::MapSaveOptions save;
  save.workstation = st.name;
  save.name = std::string(mapping::ToString(st.kind)) + " map of the " + st.name + " (fixture)";
  if (st.kind == mapping::MapKind::kMarkerToObject) {
    save.object_model_hash = std::string(64, 'a');
    save.object_model_file = "demo_part_cad.obj";
  }
  save.save_images = false;
  workflows::SaveMapBuild(store, r, save);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: job_store_fixture DB SCENARIO WIDTH HEIGHT\n");
    return 2;
  }
  try {
    const sim::Scenario scenario = sim::LoadScenario(argv[2]);
    workflows::SimJobCellOptions o;
    o.width_px = std::atoi(argv[3]);
    o.height_px = std::atoi(argv[4]);
    workflows::SimJobCell cell(scenario, o);
    auto store = store::OpenSqliteStore(argv[1]);

    store::CameraRigRecord rig;
    rig.serial = "sim-rig";
    rig.left_camera_serial = "sim-left";
    rig.right_camera_serial = "sim-right";
    const store::CameraRigId rig_id = store->AddCameraRig(rig);
    store::StereoCalibrationRecord stereo;
    stereo.rig = rig_id;
    const StereoRig truth = cell.TrueRig();
    stereo.left = Parameters(truth.left());
    stereo.right = Parameters(truth.right());
    stereo.right_from_left =
        truth.right_from_left().WithFrames(Frame::RightCamera(), Frame::Camera());
    stereo.notes = "simulator truth (test fixture)";
    store->SaveStereoCalibration(stereo, /*activate=*/true);

    store::RobotRecord robot;
    robot.serial = "sim-ur10";
    robot.model = "UR10";
    const store::RobotId robot_id = store->AddRobot(robot);
    store::HandEyeCalibrationRecord hand_eye;
    hand_eye.robot = robot_id;
    hand_eye.rig = rig_id;
    hand_eye.flange_from_camera =
        cell.TrueFlangeFromCamera().WithFrames(Frame::Flange(), Frame::Camera());
    hand_eye.method = "simulator truth (test fixture)";
    store->SaveHandEyeCalibration(hand_eye, /*activate=*/true);

    SaveMap(*store, cell, workflows::JobStation::kPick, 11);
    SaveMap(*store, cell, workflows::JobStation::kPlace, 12);
    std::printf(
        "fixture store %s: stereo, hand-eye, M2M of the pick station, M2O of the place "
        "station\n",
        argv[1]);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "job_store_fixture: %s\n", e.what());
    return 1;
  }
}
