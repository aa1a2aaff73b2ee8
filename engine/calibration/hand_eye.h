// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Eye-in-hand calibration (thesis 4.5.1): from N robot poses base_from_flange_i (as the
// controller reports them) and the plate seen by the stereo pair in each, estimate
//   X = flange_from_camera  (hand-eye)        and   Z = base_from_plate  (robot-world),
// closing the loop  base_from_flange_i * X * camera_from_plate_i = Z  (Eq. 83).
//
// 1. camera_from_plate_i per pose: the plate marks triangulated by the rig and rigidly fitted
//    to the plate model (fallback: PnP in the left camera when too few marks are in both images).
// 2. Closed-form candidates through OpenCV: calibrateHandEye (Tsai, Park, Horaud, Andreff,
//    Daniilidis; Z from Eq. 84 by an SE(3) mean) and calibrateRobotWorldHandEye (Shah, Li). Every
//    candidate is validated (finite, proper rotation) and scored by its chain error; NaN and
//    implausible results (OpenCV issues 17986, 20974) are never passed on.
// 3. Refinement: one Ceres problem over X and Z minimising the reprojection error of the plate
//    marks in both cameras over all poses (the closed loop of Eq. 83/85, in image space), robust
//    loss, covariance of X and Z. Stereo intrinsics and right_from_left fixed by default.
// 4. Chain error (Eq. 87) per pose, mean and max as in Table 35; outlier poses reported; a
//    plain-words verdict on whether the pose set was good enough.
// Units: metres and radians inside; reports in mm and degrees.

#include <optional>
#include <string>
#include <vector>

#include "engine/calibration/camera_calibration.h"
#include "engine/camera/stereo_rig.h"
#include "engine/core/progress.h"
#include "engine/geometry/pose.h"

namespace waymark::calibration {

struct HandEyePose {
  Pose base_from_flange;             // reported by the controller
  PlateObservation left;             // plate marks seen by the left camera (may be empty)
  PlateObservation right;            // and by the right camera
  std::optional<double> joint6_rad;  // reported wrist-3 joint angle (estimate_wrist_axis_tilt)
};

// What the refinement minimises (step 3 above).
//  * kImageSpace: reprojection error of the plate marks in both cameras — the maximum-likelihood
//    solution when the robot poses are exact (the perfect robot).
//  * kRobotPose: the closed loop of Eq. 85 in pose space, expressed as the flange-frame error
//    E_i = base_from_flange_i^-1 * Z * camera_from_plate_i^-1 * X^-1 that the robot would have to
//    make for pose i, weighted by the robot's error (robot_sigma_mm / robot_sigma_deg). This is
//    the maximum-likelihood solution when the robot's absolute error dominates (a real UR10:
//    ~1 mm / several 0.1°, against ~0.01 mm / 0.01° of the stereo plate pose): an image-space
//    fit barely sees the plate's orientation (a 75 mm plate at 450 mm) and lets the robot's
//    orientation errors leak into X through the lever arm (measured: 5.0 mm / 0.38° X error
//    for 60 poses with the image-space fit vs the numbers in docs/architecture.md with this one).
//  * kAuto (default): image space first; when its residual exceeds max_image_rms_px (the
//    stereo noise cannot explain it: the robot's error dominates), kRobotPose instead.
enum class HandEyeRefinement { kAuto, kImageSpace, kRobotPose };
std::string ToString(HandEyeRefinement refinement);

struct HandEyeOptions {
  int min_poses = 3;                  // fewer: status kTooFewPoses
  int recommended_poses = 10;         // fewer: verdict asks for more
  double min_axis_spread_deg = 10.0;  // rotation axes of relative motions must spread this much
  double huber_loss_px = 1.0;         // robust loss of the refinement; <= 0: none
  bool refine = true;                 // image-space refinement after the closed form
  bool refine_intrinsics = false;     // also adjust the stereo intrinsics (image space only)
  HandEyeRefinement refinement = HandEyeRefinement::kAuto;
  double max_image_rms_px = 0.5;  // kAuto: image-space residual the stereo noise explains
  double robot_sigma_mm = 0.5;    // kRobotPose: expected flange position error of the robot
  double robot_sigma_deg = 0.1;   // and its orientation error (1 sigma, per axis)
  // kRobotPose: also estimate a tilt of the wrist-3 (joint 6) axis about the flange origin, two
  // angles in the link-5 frame — the kinematic error a factory calibration by position
  // measurements leaves behind, and the dominant one of the simulated UR10. The flange then
  // really sits at base_from_flange * Rz(-q6) R(tilt) Rz(q6). Identifiable when q6 varies
  // (rolls about the optical axis); needs joint6_rad in every pose. Off by default: on the
  // simulator it matches the injected error's form, so its gain there is an upper bound.
  bool estimate_wrist_axis_tilt = false;
  double outlier_factor = 3.0;  // chain error above factor * median (and 1 mm / 0.2 deg)
  int max_iterations = 100;

  std::vector<std::string> Validate() const;
};

enum class HandEyeStatus { kOk, kTooFewPoses, kDegenerateMotion, kNoConvergence, kInvalidInput };
std::string ToString(HandEyeStatus status);

struct ChainError {
  int pose = 0;
  double translation_mm = 0.0;  // of Z^-1 * base_from_flange * X * camera_from_plate (Eq. 87)
  double rotation_deg = 0.0;
  double x_mm = 0.0;  // components of the translation error, as Table 35 lists them
  double y_mm = 0.0;
  double z_mm = 0.0;
  double alpha_deg = 0.0;  // Euler angles of the loop's rotation (Rx·Ry·Rz), as Table 35
  double beta_deg = 0.0;
  double gamma_deg = 0.0;
  bool outlier = false;
};

struct HandEyeCandidate {
  std::string method;  // "Tsai", "Park", ..., "Shah", "Li"
  bool valid = false;
  std::string rejection;  // why not valid
  double mean_chain_translation_mm = 0.0;
  double mean_chain_rotation_deg = 0.0;
};

struct HandEyeResult {
  HandEyeStatus status = HandEyeStatus::kInvalidInput;
  std::string message;
  Pose flange_from_camera;     // X
  Pose base_from_plate;        // Z
  std::string initial_method;  // the closed-form candidate chosen
  HandEyeRefinement refinement_used = HandEyeRefinement::kImageSpace;  // kAuto resolved
  std::optional<Eigen::Vector2d> wrist_axis_tilt_deg;  // estimated (link-5 x, y), degrees
  std::vector<HandEyeCandidate> candidates;
  std::vector<ChainError> chain_errors;
  double mean_chain_translation_mm = 0.0;
  double max_chain_translation_mm = 0.0;
  double mean_chain_rotation_deg = 0.0;
  double max_chain_rotation_deg = 0.0;
  double rms_px = 0.0;  // reprojection RMS of the refinement (both cameras)
  // Standard deviations [rx, ry, rz (rad), tx, ty, tz (m)] of X and of Z from the refinement.
  std::vector<double> flange_from_camera_std;
  std::vector<double> base_from_plate_std;
  std::vector<int> unusable_poses;   // plate not seen well enough
  bool good_enough = false;          // the verdict
  std::vector<std::string> verdict;  // plain words: what is fine, what to do

  bool IsUsable() const { return status == HandEyeStatus::kOk; }
};

// Largest angle (deg) between the rotation axes of the relative motions between any two poses
// (axes are lines: a and -a are one axis); motions below 2 degrees have no usable axis. Thesis
// 4.5.1 / Eq. 81: with parallel axes the rotation about them is undetermined.
double MotionAxisSpreadDeg(const std::vector<Pose>& base_from_flange);

HandEyeResult CalibrateHandEye(const StereoRig& rig,
                               const std::vector<Eigen::Vector3d>& plate_points,
                               const std::vector<HandEyePose>& poses,
                               const HandEyeOptions& options = {},
                               const CancellationToken& cancel = {},
                               ProgressSink& progress = NullProgress::Instance());

// camera_from_plate from one stereo observation (triangulation + rigid fit; PnP fallback).
// nullopt when the plate is not seen well enough (fewer than 4 marks).
std::optional<Pose> PlatePoseFromStereo(const StereoRig& rig,
                                        const std::vector<Eigen::Vector3d>& plate_points,
                                        const PlateObservation& left,
                                        const PlateObservation& right);

// camera_from_plate from the marks one camera sees (thesis 5.2, Table 8): PnP (IPPE) on the
// undistorted normalised coordinates, refined by Levenberg-Marquardt on the same coordinates.
// nullopt with fewer than 4 usable marks or when the solver fails.
std::optional<Pose> PlatePoseFromMono(const CameraModel& camera,
                                      const std::vector<Eigen::Vector3d>& plate_points,
                                      const PlateObservation& view);

}  // namespace waymark::calibration
