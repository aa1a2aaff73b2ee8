// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/job_inputs.h"

#include "engine/core/errors.h"
#include "engine/workflows/map_store.h"

namespace waymark::workflows {
namespace {

CameraModel ModelFrom(const store::CameraParameters& p) {
  const auto& k = p.camera_matrix;
  const Intrinsics intrinsics{k[0], k[4], k[2], k[5], k[1]};
  Distortion d;
  const auto at = [&](std::size_t i) { return i < p.distortion.size() ? p.distortion[i] : 0.0; };
  d.k1 = at(0);  // OpenCV order: k1 k2 p1 p2 k3
  d.k2 = at(1);
  d.p1 = at(2);
  d.p2 = at(3);
  d.k3 = at(4);
  return CameraModel(p.width_px, p.height_px, intrinsics, d);
}

}  // namespace

StereoRig RigFromRecord(const store::StereoCalibrationRecord& record) {
  return StereoRig(ModelFrom(record.left), ModelFrom(record.right),
                   record.right_from_left.WithFrames(Frame::Unspecified(), Frame::Unspecified()));
}

JobCalibration LoadActiveCalibration(store::Store& store, const std::string& rig_serial,
                                     const std::string& robot_serial) {
  JobCalibration out;
  std::optional<store::StereoCalibrationRecord> stereo;
  int with_calibration = 0;
  for (const store::CameraRigRecord& rig : store.CameraRigs()) {
    if (!rig_serial.empty() && rig.serial != rig_serial) continue;
    if (auto active = store.ActiveStereoCalibration(rig.id)) {
      ++with_calibration;
      stereo = active;
      out.camera_rig = rig.id;
      out.rig_serial = rig.serial;
    }
  }
  if (with_calibration == 0) {
    ThrowBadInput(rig_serial.empty()
                      ? "the store has no active stereo calibration: run `waymark-cli calibrate "
                        "stereo ... --db PATH --activate` (or the demo) first"
                      : "camera rig '" + rig_serial +
                            "' has no active stereo calibration in the store (or no such rig)");
  }
  if (with_calibration > 1) {
    ThrowBadInput(std::to_string(with_calibration) +
                  " camera rigs have an active stereo calibration: name one with --rig SERIAL");
  }
  out.rig = RigFromRecord(*stereo);
  out.stereo_id = stereo->id;
  int with_hand_eye = 0;
  for (const store::RobotRecord& robot : store.Robots()) {
    if (!robot_serial.empty() && robot.serial != robot_serial) continue;
    if (auto active = store.ActiveHandEye(robot.id, out.camera_rig)) {
      ++with_hand_eye;
      out.flange_from_camera =
          active->flange_from_camera.WithFrames(Frame::Flange(), Frame::Camera());
      out.robot = robot.id;
      out.robot_serial = robot.serial;
      out.hand_eye_id = active->id;
    }
  }
  if (with_hand_eye == 0) {
    ThrowBadInput("rig '" + out.rig_serial + "' has no active hand-eye calibration" +
                  (robot_serial.empty() ? std::string() : " with robot '" + robot_serial + "'") +
                  " in the store: run `waymark-cli calibrate handeye ... --db PATH --activate` "
                  "(or the demo) first");
  }
  if (with_hand_eye > 1) {
    ThrowBadInput(std::to_string(with_hand_eye) + " robots have an active hand-eye with rig '" +
                  out.rig_serial + "': name one with --robot SERIAL");
  }
  return out;
}

JobMap LoadActiveMap(store::Store& store, const std::string& workstation, mapping::MapKind kind) {
  const std::optional<store::MapId> id = ActiveMapOf(store, workstation, kind);
  if (!id) {
    ThrowBadInput("workstation '" + workstation + "' has no active " +
                  std::string(mapping::ToString(kind)) +
                  " map in the store: build one with `waymark-cli map build ... --db PATH` (or "
                  "the demo) first");
  }
  return {*id, LoadMarkerMap(store, *id)};
}

}  // namespace waymark::workflows
