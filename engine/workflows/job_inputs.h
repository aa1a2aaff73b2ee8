// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What a job needs from the store before it can run (issue 15): the active stereo calibration of
// the camera rig, the active hand-eye of (robot, rig), and the workstations' active maps
// (map_store.h). Each missing piece is a BadInput that says which one and how to make it.

#include <optional>
#include <string>

#include "engine/camera/stereo_rig.h"
#include "engine/geometry/pose.h"
#include "engine/mapping/map.h"
#include "engine/store/store.h"

namespace waymark::workflows {

// The camera models and extrinsics of a stored stereo calibration.
StereoRig RigFromRecord(const store::StereoCalibrationRecord& record);

struct JobCalibration {
  StereoRig rig;
  Pose flange_from_camera;  // hand-eye X
  store::CameraRigId camera_rig;
  store::RobotId robot;
  store::StereoCalibrationId stereo_id;
  store::HandEyeCalibrationId hand_eye_id;
  std::string rig_serial, robot_serial;
};

// The active stereo calibration of the rig `rig_serial` (empty: the only rig that has one) and
// the active hand-eye of (`robot_serial`, that rig) (empty: the only robot with one for the rig).
// Throws BadInput naming what is missing or ambiguous.
JobCalibration LoadActiveCalibration(store::Store& store, const std::string& rig_serial = {},
                                     const std::string& robot_serial = {});

struct JobMap {
  store::MapId id;
  mapping::MarkerMap map;
};
// The active map of `kind` at `workstation`. Throws BadInput when the workstation or its map is
// missing.
JobMap LoadActiveMap(store::Store& store, const std::string& workstation, mapping::MapKind kind);

}  // namespace waymark::workflows
