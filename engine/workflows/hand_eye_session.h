// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// HandEyeSession: the hand-eye calibration (thesis 4.5.1, Eq. 83) of the stereo pair on the robot,
// for any calibration plate (circle marks, chessboard, ChArUco: plate_description.h), run one of
// three ways:
//  (a) RunLive: the automatic calibration a technician starts with one button. From the start
//      pose it observes the plate, plans the calibration poses (hand_eye_poses.h), drives the
//      robot through them, waits for the flange to settle, grabs a stereo pair and detects the
//      plate in both images. An observer other than the cameras may be handed in (experiments:
//      plate points projected instead of rendered images).
//  (b) RunCapture: a hand-eye capture directory (docs/capture.md: views with the robot's reported
//      base_from_flange), as `waymark-cli calibrate handeye` reads it.
//  (c) Solve: views already observed (robot pose and plate marks per view).
// Every way ends in the same solve (engine/calibration/hand_eye.h), the same per-view evidence
// and the same Verdict (verdict.h, rules in HandEyeVerdictRules). Cancellable at any time: the
// robot is stopped and nothing is returned but the cancelled status. Robot commands go through
// the Robot interface (wrap it in robot::SafeRobot for the checks).
//
// With options.identify_kinematics the robot's DH errors are identified jointly with X and Z from
// the views' reported joints (engine/calibration/kinematic_identification.h, issue 15); when the
// identified model predicts the held-out views better than the nominal one, X, Z and the chain
// errors are those of the identified kinematics, which the result carries (`kinematics`): use
// them together (FK_identified(joints) * X), never X with the nominal kinematics.
//
// The circle-mark plate's marks are corrected for perspective with the given stereo calibration
// (stereo_perspective.h) before solving.
//
// Frames and units: as hand_eye.h (metres and radians inside; reports in mm and degrees).

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/calibration/capture.h"
#include "engine/calibration/hand_eye.h"
#include "engine/calibration/kinematic_identification.h"
#include "engine/calibration/plate_description.h"
#include "engine/camera/camera_pair.h"
#include "engine/camera/frame_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/core/progress.h"
#include "engine/robot/robot.h"
#include "engine/workflows/hand_eye_poses.h"
#include "engine/workflows/verdict.h"

namespace waymark::workflows {

// The rules the session's verdict applies to a solved hand-eye calibration. Each reason of the
// verdict names its rule ("handeye.<field>") and where the limit comes from.
struct HandEyeVerdictRules {
  int good_poses = 10;                // fewer usable poses: usable only (thesis 5.7.2 used 60)
  double min_axis_spread_deg = 30.0;  // rotation axes of the motions spread less: usable only
                                      // (thesis 4.5.1: parallel axes leave X undetermined)
  int max_chain_outliers = 0;         // more poses off the loop (Eq. 87 outliers): usable only
  double robot_loop_factor = 3.0;     // robot-pose refinement: the loop residual at the flange
                                      // above this times sqrt(3) robot sigmas (per axis): not
                                      // good enough (the poses do not belong to the images)

  std::vector<std::string> Validate() const;
};

struct HandEyeSessionOptions {
  HandEyePosePlanOptions plan;                     // live: the automatic poses
  calibration::HandEyeOptions solve;               // the solver
  calibration::CaptureDetectionOptions detection;  // plate detection in each image
  double settle_s = 0.6;                           // live: wait after each move before grabbing
  bool correct_perspective = true;                 // circle plate: remove the ellipse-centre bias
  bool keep_images = false;                        // live: keep each view's left image (to save)
  HandEyeVerdictRules rules;                       // the verdict
  // Identify the robot's kinematics jointly with X and Z (kinematic_identification.h) after the
  // hand-eye solve, from the views' reported joints. When the identified model predicts the
  // held-out views better than the nominal one, the result's X, Z and chain errors are those of
  // the identified model and `kinematics` carries its DH parameters.
  bool identify_kinematics = false;
  calibration::KinematicIdentificationOptions identification;  // its options
  // The kinematics the controller reports with (Solve, RunCapture; RunLive uses the setup's).
  robot::DhParameters nominal_dh = robot::DhParameters::NominalUr10();

  std::vector<std::string> Validate() const;  // every problem, each naming its field
};

enum class HandEyeSessionStatus {
  kOk,
  kPlateNotFoundAtStart,
  kPlanFailed,
  kSolveFailed,
  kCancelled,
  kRobotFailed
};
std::string ToString(HandEyeSessionStatus status);

// One observed robot pose: the handed-in input of Solve().
struct HandEyeViewInput {
  Pose base_from_flange;                     // reported by the controller
  std::optional<double> joint6_rad;          // reported wrist-3 angle (wrist-axis tilt estimate)
  std::optional<robot::JointVector> joints;  // reported joints (kinematic identification)
  calibration::PlateObservation left;        // plate points (corrected marks); empty when not seen
  calibration::PlateObservation right;
  std::string rejection;            // why not seen (empty when seen)
  Image8 left_image;                // optional: the left image (for the store)
  std::filesystem::path left_file;  // optional: the left image's file (capture directory)
};

// The evidence of one view.
struct HandEyeSessionView {
  int index = 0;          // 0-based: planned pose (live) or manifest view
  Pose base_from_flange;  // reported by the controller
  std::optional<double> joint6_rad;
  std::optional<robot::JointVector> joints;  // reported joints, when known
  calibration::PlateObservation left;        // plate points as solved (corrected marks)
  calibration::PlateObservation right;
  std::optional<Pose> camera_from_plate;         // measured by the stereo pair (left camera)
  bool accepted = false;                         // entered the solve and fits the loop
  std::string rejection;                         // why not accepted (plain words)
  std::optional<calibration::ChainError> chain;  // Eq. 87 for solved views
  Image8 left_image;                // kept when options.keep_images (live) or handed in
  std::filesystem::path left_file;  // capture directory: the left image file
};

struct HandEyeSessionResult {
  HandEyeSessionStatus status = HandEyeSessionStatus::kSolveFailed;
  std::string message;
  std::string plate_name;
  HandEyePosePlan plan;                    // live only
  calibration::HandEyeResult calibration;  // pose indices (chain_errors, unusable_poses) are
                                           // view indices
  std::vector<HandEyeSessionView> views;   // every view, accepted or not
  int poses_visited = 0;
  int poses_with_plate = 0;          // plate found in both images
  std::vector<std::string> skipped;  // per skipped pose: why
  double axis_spread_deg = 0.0;      // largest angle between relative rotation axes
  // The kinematic identification (options.identify_kinematics), whether or not it was applied.
  std::optional<calibration::KinematicIdentificationResult> identification;
  // Applied: `calibration`'s X, Z, their standard deviations and the chain errors are those of
  // the identified model; `kinematics` is the identified robot (nominal otherwise).
  bool kinematics_identified = false;
  robot::DhParameters kinematics = robot::DhParameters::NominalUr10();
  // When applied: the hand-eye as solved with the nominal kinematics (the "before").
  std::optional<calibration::HandEyeResult> nominal_kinematics_calibration;
  Verdict verdict;

  bool IsUsable() const { return status == HandEyeSessionStatus::kOk; }
  // The calibration in plain words: X, the chain errors per view (Eq. 87), views left out.
  std::string Report() const;
};

// Where the live session's plate observations come from.
class HandEyeObserver {
 public:
  virtual ~HandEyeObserver() = default;
  // Observes the plate now, into view.left / view.right (and view.left_image when wanted). False
  // with `why` when the plate is not seen in both images.
  virtual bool Observe(HandEyeViewInput& view, std::string& why) = 0;
};

// How the live session moves the robot.
struct HandEyeRobotSetup {
  Pose nominal_flange_from_camera;  // the mechanical drawing's hand-eye (for planning)
  robot::Ur10Kinematics kinematics;
  std::function<void(double)> wait;  // lets time pass: a sleep, or the simulator's clock
};

class HandEyeSession {
 public:
  // Throws BadInput listing every problem of `options` and of `plate`.
  HandEyeSession(StereoRig rig, calibration::PlateDescription plate,
                 HandEyeSessionOptions options = {});

  // (a) Live, observing with `cameras` (grab, detect, correct). Throws BadInput when the
  // cameras' image size is not the stereo calibration's.
  HandEyeSessionResult RunLive(robot::Robot& robot, CameraPair& cameras,
                               const HandEyeRobotSetup& setup, const CancellationToken& cancel = {},
                               ProgressSink& progress = NullProgress::Instance());
  // (a) Live with another observer (projected plate points in experiments).
  HandEyeSessionResult RunLive(robot::Robot& robot, HandEyeObserver& observer,
                               const HandEyeRobotSetup& setup, const CancellationToken& cancel = {},
                               ProgressSink& progress = NullProgress::Instance());
  // (b) A hand-eye capture directory. Throws BadInput naming the file for a manifest that is not
  // a hand-eye capture (or lacks poses), missing images, and images of another size than the
  // stereo calibration's (checked before detecting).
  HandEyeSessionResult RunCapture(const std::filesystem::path& directory,
                                  const CancellationToken& cancel = {},
                                  ProgressSink& progress = NullProgress::Instance());
  // (c) Views observed elsewhere.
  HandEyeSessionResult Solve(std::vector<HandEyeViewInput> views,
                             const CancellationToken& cancel = {},
                             ProgressSink& progress = NullProgress::Instance());

  const StereoRig& rig() const { return rig_; }
  const calibration::PlateDescription& plate() const { return plate_; }
  const HandEyeSessionOptions& options() const { return options_; }

 private:
  // Steps 4 and 5 of every way: solve the views, fill the evidence and the verdict.
  void SolveInto(std::vector<HandEyeViewInput> views, HandEyeSessionResult& result,
                 const CancellationToken& cancel, ProgressSink& progress,
                 const robot::DhParameters& nominal_dh);

  StereoRig rig_;
  calibration::PlateDescription plate_;
  HandEyeSessionOptions options_;
};

// The verdict on a solved calibration by `rules` (exposed for tests and the GUI).
Verdict JudgeHandEye(const HandEyeSessionResult& result, const calibration::HandEyeOptions& solve,
                     const HandEyeVerdictRules& rules);

}  // namespace waymark::workflows
