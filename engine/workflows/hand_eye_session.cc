// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/hand_eye_session.h"

#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/log.h"

namespace waymark::workflows {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout

std::string ToString(HandEyeSessionStatus status) {
  switch (status) {
    case HandEyeSessionStatus::kOk:
      return "ok";
    case HandEyeSessionStatus::kPlateNotFoundAtStart:
      return "plate not found at the start pose";
    case HandEyeSessionStatus::kPlanFailed:
      return "no calibration poses";
    case HandEyeSessionStatus::kSolveFailed:
      return "calibration failed";
    case HandEyeSessionStatus::kCancelled:
      return "cancelled";
    case HandEyeSessionStatus::kRobotFailed:
      return "robot failure";
  }
  return "unknown";
}

HandEyeSession::HandEyeSession(robot::Robot& robot, CameraPair& cameras, StereoRig rig,
                               CirclePlate plate, Pose nominal_flange_from_camera,
                               robot::Ur10Kinematics kinematics, std::function<void(double)> wait,
                               HandEyeSessionOptions options)
    : robot_(robot), cameras_(cameras), rig_(std::move(rig)), plate_(std::move(plate)),
      nominal_flange_from_camera_(nominal_flange_from_camera), kinematics_(std::move(kinematics)),
      wait_(std::move(wait)), options_(std::move(options)) {
  Require(static_cast<bool>(wait_), "hand-eye session needs a wait function");
}

bool HandEyeSession::GrabAndDetect(PlateObservation& left, PlateObservation& right, std::string& why) {
  const FramePair pair = cameras_.Grab();
  PlateDetection l = DetectCirclePlate(pair.left, plate_, options_.detection);
  PlateDetection r = DetectCirclePlate(pair.right, plate_, options_.detection);
  if (!l.found || !r.found) {
    why = !l.found ? "left image: " + l.message : "right image: " + r.message;
    return false;
  }
  if (options_.correct_perspective) {
    // The plate pose from the uncorrected marks is accurate enough to predict the bias.
    if (const auto pose = PlatePoseFromStereo(rig_, plate_.MarkCentres(), l.ToObservation(), r.ToObservation())) {
      CorrectMarkCentres(l, plate_, rig_.left(), *pose);
      CorrectMarkCentres(r, plate_, rig_.right(), rig_.right_from_left().WithFrames({}, {}) * *pose);
    }
  }
  left = l.ToObservation();
  right = r.ToObservation();
  return true;
}

HandEyeSessionResult HandEyeSession::Run(const CancellationToken& cancel, ProgressSink& progress) {
  HandEyeSessionResult result;
  auto cancelled = [&]() {
    robot_.Stop();
    result.status = HandEyeSessionStatus::kCancelled;
    result.message = "cancelled after " + std::to_string(result.poses_visited) +
                     " poses; the robot was stopped";
    return result;
  };
  try {
    // 1. Where is the plate? One detection from the start pose.
    progress.Report(0.0, "looking for the plate");
    PlateObservation left, right;
    std::string why;
    if (!GrabAndDetect(left, right, why)) {
      result.status = HandEyeSessionStatus::kPlateNotFoundAtStart;
      result.message = "the plate is not visible from the start pose (" + why +
                       "). Move the robot so that both cameras see the whole plate, then start again.";
      return result;
    }
    const auto camera_from_plate = PlatePoseFromStereo(rig_, plate_.MarkCentres(), left, right);
    if (!camera_from_plate) {
      result.status = HandEyeSessionStatus::kPlateNotFoundAtStart;
      result.message = "the plate's pose could not be measured from the start pose";
      return result;
    }
    const Pose base_from_plate = robot_.BaseFromFlange().WithFrames({}, {}) *
                                 nominal_flange_from_camera_.WithFrames({}, {}) * *camera_from_plate;
    // 2. Plan.
    result.plan = PlanHandEyePoses(kinematics_, robot_.Joints(), base_from_plate,
                                   nominal_flange_from_camera_, options_.plan);
    if (!result.plan.ok) {
      result.status = HandEyeSessionStatus::kPlanFailed;
      result.message = result.plan.message;
      return result;
    }
    // 3. Drive, settle, grab, detect.
    std::vector<HandEyePose> samples;
    const int n = static_cast<int>(result.plan.poses.size());
    for (int k = 0; k < n; ++k) {
      if (cancel.IsCancelled()) return cancelled();
      progress.Report(0.05 + 0.8 * k / n, "pose " + std::to_string(k + 1) + " of " + std::to_string(n));
      const robot::MoveResult move = robot_.MoveJ(result.plan.poses[k].joints);
      ++result.poses_visited;
      if (move.status == robot::MoveStatus::kRefusedUnsafe ||
          move.status == robot::MoveStatus::kRefusedNotReady) {
        robot_.Stop();
        result.status = HandEyeSessionStatus::kRobotFailed;
        result.message = "the robot refused pose " + std::to_string(k + 1) + ": " + move.message;
        return result;
      }
      if (!move.Moved() && move.status != robot::MoveStatus::kIgnoredTooSmall) {
        result.skipped.push_back("pose " + std::to_string(k + 1) + ": " + move.message);
        continue;
      }
      wait_(options_.settle_s);
      if (cancel.IsCancelled()) return cancelled();
      HandEyePose sample;
      sample.base_from_flange = robot_.BaseFromFlange();
      sample.joint6_rad = robot_.Joints()[5];
      if (!GrabAndDetect(sample.left, sample.right, why)) {
        result.skipped.push_back("pose " + std::to_string(k + 1) + ": " + why);
        continue;
      }
      ++result.poses_with_plate;
      samples.push_back(std::move(sample));
    }
    // 4. Solve.
    if (cancel.IsCancelled()) return cancelled();
    SubProgress solve_progress(progress, 0.85, 1.0);
    result.calibration = CalibrateHandEye(rig_, plate_.MarkCentres(), samples, options_.solve, cancel,
                                          solve_progress);
    result.status = result.calibration.IsUsable() ? HandEyeSessionStatus::kOk
                                                  : HandEyeSessionStatus::kSolveFailed;
    std::ostringstream m;
    m << result.poses_with_plate << " of " << n << " poses used; " << result.calibration.message;
    result.message = m.str();
    LogInfo("workflows", "hand-eye session: " + result.message);
    return result;
  } catch (const Cancelled&) {
    return cancelled();
  } catch (const EnvironmentError&) {
    robot_.Stop();  // camera or robot lost: never leave the robot moving
    throw;
  }
}

}  // namespace waymark::workflows
