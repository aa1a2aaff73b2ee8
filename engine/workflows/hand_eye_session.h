// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// HandEyeSession: the automatic hand-eye calibration a technician starts with one button.
// From the start pose it detects the plate, plans the calibration poses (hand_eye_poses.h),
// drives the robot through them, waits for the flange to settle, grabs a stereo pair, detects
// the plate in both images, and solves (engine/calibration/hand_eye.h). Cancellable at any time:
// the robot is stopped and nothing is returned but the cancelled status.
// Robot commands go through the Robot interface (wrap it in robot::SafeRobot for the checks).

#include <functional>
#include <string>
#include <vector>

#include "engine/calibration/hand_eye.h"
#include "engine/calibration/plate.h"
#include "engine/calibration/plate_detection.h"
#include "engine/camera/camera_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/core/progress.h"
#include "engine/robot/robot.h"
#include "engine/workflows/hand_eye_poses.h"

namespace waymark::workflows {

struct HandEyeSessionOptions {
  HandEyePosePlanOptions plan;           // automatic poses
  calibration::HandEyeOptions solve;                  // the solver
  calibration::PlateDetectionOptions detection;       // plate detection in each image
  double settle_s = 0.6;                 // wait after each move before grabbing (vibration)
  bool correct_perspective = true;       // remove the ellipse-centre bias before solving
};

enum class HandEyeSessionStatus { kOk, kPlateNotFoundAtStart, kPlanFailed, kSolveFailed, kCancelled, kRobotFailed };
std::string ToString(HandEyeSessionStatus status);

struct HandEyeSessionResult {
  HandEyeSessionStatus status = HandEyeSessionStatus::kSolveFailed;
  std::string message;
  HandEyePosePlan plan;
  calibration::HandEyeResult calibration;
  int poses_visited = 0;
  int poses_with_plate = 0;           // plate found in both images
  std::vector<std::string> skipped;   // per skipped pose: why
};

class HandEyeSession {
 public:
  // `wait(seconds)` lets time pass (a sleep on real hardware, the simulator's clock in tests).
  HandEyeSession(robot::Robot& robot, CameraPair& cameras, StereoRig rig, calibration::CirclePlate plate,
                 Pose nominal_flange_from_camera, robot::Ur10Kinematics kinematics,
                 std::function<void(double)> wait, HandEyeSessionOptions options = {});

  HandEyeSessionResult Run(const CancellationToken& cancel = {},
                           ProgressSink& progress = NullProgress::Instance());

 private:
  // Detects the plate in a fresh pair; observations empty when not found in an image.
  bool GrabAndDetect(calibration::PlateObservation& left, calibration::PlateObservation& right, std::string& why);

  robot::Robot& robot_;
  CameraPair& cameras_;
  StereoRig rig_;
  calibration::CirclePlate plate_;
  Pose nominal_flange_from_camera_;
  robot::Ur10Kinematics kinematics_;
  std::function<void(double)> wait_;
  HandEyeSessionOptions options_;
};

}  // namespace waymark::workflows
