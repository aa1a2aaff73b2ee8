// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Saving a hand-eye session's result into the store (engine/store): one HandEyeCalibrationRecord
// with every view (the reported base_from_flange, the measured camera_from_plate, the left image,
// accepted or the reason it was left out), the method and the chain-error metrics (Eq. 87), for
// the robot and the camera rig it belongs to (found by serial, created when new). Activation is
// the caller's choice.

#include <string>
#include <vector>

#include "engine/store/store.h"
#include "engine/workflows/hand_eye_session.h"

namespace waymark::workflows {

struct HandEyeSaveOptions {
  std::string robot_serial;          // controller serial: the RobotRecord (created when new)
  std::string robot_model = "UR10";  // model of a newly created RobotRecord
  std::string rig_serial;            // stereo rig serial: the CameraRigRecord (created when new)
  bool activate = false;             // make it the active hand-eye of (robot, rig)
  bool save_images = true;           // store each view's left image (file or kept image)

  std::vector<std::string> Validate() const;
};

struct SavedHandEye {
  store::HandEyeCalibrationId id;
  store::RobotId robot;
  store::CameraRigId rig;
  bool robot_created = false;
  bool rig_created = false;
};

// The record of a usable result (images by hash, empty where none was given). Method:
// "<initial closed form>+<refinement>", e.g. "Park+robot_pose" ("+kinematics" and the identified
// DH parameters in kinematics_json when the session identified the kinematics); metrics: RMS of the
// chain errors (Eq. 87) over the solved views.
store::HandEyeCalibrationRecord ToHandEyeRecord(const HandEyeSessionResult& result,
                                                store::RobotId robot, store::CameraRigId rig,
                                                const std::vector<store::ImageHash>& view_images);

// The robot kinematics a stored hand-eye belongs to: the identified DH parameters when the
// session identified them (record.kinematics_json), else the nominal UR10. Throws BadInput naming
// the record when the stored text is unreadable.
robot::DhParameters KinematicsOf(const store::HandEyeCalibrationRecord& record);

// Saves a usable result. Throws BadInput for bad options or an unusable result (nothing saved);
// EnvironmentError when an image file cannot be read or the store fails. The robot, the rig and
// the record are written in one transaction.
SavedHandEye SaveHandEyeCalibration(store::Store& store, const HandEyeSessionResult& result,
                                    const HandEyeSaveOptions& options);

}  // namespace waymark::workflows
