// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Kinematic identification of the robot jointly with the hand-eye (issue 15, "the accuracy
// chain"): from N poses — the joints the controller reports and the plate the stereo pair
// measures (camera_from_plate) — estimate the robot's true DH parameters (Eq. 43: joint zero
// offsets, link lengths and offsets, twists), X = flange_from_camera and Z = base_from_plate,
// closing the loop of Eq. 83 with the identified forward kinematics instead of the nominal:
//   FK_dh(q_i) * X * camera_from_plate_i = Z.
// The residual of pose i is the flange-frame loop error of Eq. 85, E_i = FK_dh(q_i)^-1 * Z *
// camera_from_plate_i^-1 * X^-1 (rotation vector and translation), weighted by the expected
// per-pose error (robot repeatability and the stereo plate pose), with a robust loss. A pose
// residual rather than the image residual of the plate marks: the robot's repeatability, not the
// pixel noise, dominates each loop, and it is a flange-pose error.
//
// Identifiability. Not every DH parameter is observable from a camera on the flange that sees a
// plate at an unknown place:
//  * base: theta_offset[0] and d[0] move the whole arm about / along the base z axis — Z absorbs
//    them;
//  * tool: theta_offset[5], d[5], a[5], alpha[5] move the flange frame relative to the joint-6
//    axis — X absorbs them (the flange face itself is never seen);
//  * the parallel axes 2–4 (alpha[1] = alpha[2] = 0): only d[1] + d[2] + d[3] acts;
// these are held at their nominal values (reported with the reason). A numerical check then
// looks at the column-scaled Jacobian of the remaining parameters at the start: its rank and
// condition number are reported, and while the condition number exceeds the limit the DH
// parameter that dominates the weakest direction is fixed too (the pose set does not excite it),
// naming what it trades off with. A tilt of the joint-6 axis (the simulator's wrist-axis tilt) is
// a line change of that axis, which the DH parameters of joint 5 represent exactly.
// Consequence: X is identified relative to the flange frame the nominal tool-side parameters
// define on the identified joint-6 axis. A real flange offset from that axis (a[5], d[5] errors,
// theta_offset[5]) stays in X — no camera on the flange can see it.
//
// Validation: every k-th pose (holdout_fraction) is kept out of the fit; the loop error of those
// poses is reported for the nominal kinematics (X and Z fitted with nominal DH on the same fit
// poses) and for the identified model. The final model is then fitted on all poses.
// Units: metres and radians inside; reports in mm and degrees.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "engine/core/progress.h"
#include "engine/geometry/pose.h"
#include "engine/robot/kinematics.h"

namespace waymark::calibration {

// One identification pose.
struct KinematicPose {
  robot::JointVector joints{};  // reported by the controller, rad
  Pose camera_from_plate;       // measured by the stereo pair (left camera), metres
};

struct KinematicIdentificationOptions {
  double position_sigma_mm = 0.06;    // expected loop error per axis at the flange (robot
                                      // repeatability ±0.1 mm uniform + stereo plate pose), mm
  double rotation_sigma_deg = 0.006;  // ... and per rotation axis, degrees
  double huber_sigmas = 3.0;          // robust loss at this many sigmas; <= 0: plain least squares
  double holdout_fraction = 0.2;      // share of the poses kept out of the fit for validation
                                      // (0: no validation); every k-th pose
  int min_fit_poses = 12;             // fewer fit poses: status kTooFewPoses (30 free
                                      // parameters, 6 residuals per pose)
  double max_condition_number = 2e4;  // column-scaled Jacobian: weaker directions get fixed
  bool identify_zero_offsets = true;  // estimate theta_offset (observable ones)
  bool identify_link_lengths = true;  // estimate a and d (observable ones)
  bool identify_twists = true;        // estimate alpha (observable ones)
  bool refit_on_all_poses = true;     // final model from every pose (after the validation)
  int max_iterations = 200;           // Ceres iterations per solve

  std::vector<std::string> Validate() const;  // every problem, each naming its field
};

enum class KinematicIdentificationStatus { kOk, kInvalidInput, kTooFewPoses, kNoConvergence };
std::string ToString(KinematicIdentificationStatus status);

// One DH parameter: nominal, identified, standard deviation, or why it was held.
struct IdentifiedDhParameter {
  std::string name;      // "theta_offset[1]", "a[2]", ... (joint index 0-based)
  double nominal = 0.0;  // m or rad
  double value = 0.0;    // identified (= nominal when held), m or rad
  double std_dev = 0.0;  // 1 sigma, m or rad; 0 when held
  bool estimated = false;
  std::string held_because;  // plain words when not estimated
};

// Loop errors (Eq. 85 at the flange) over a set of poses, mm and degrees.
struct LoopErrorStats {
  int poses = 0;
  double mean_mm = 0.0;
  double rms_mm = 0.0;
  double max_mm = 0.0;
  double mean_deg = 0.0;
  double rms_deg = 0.0;
  double max_deg = 0.0;
};

struct KinematicIdentificationResult {
  KinematicIdentificationStatus status = KinematicIdentificationStatus::kInvalidInput;
  std::string message;
  robot::DhParameters nominal_dh;
  robot::DhParameters dh;   // identified
  Pose flange_from_camera;  // X with the identified kinematics (frames Flange/Camera)
  Pose base_from_plate;     // Z (frames Base/Plate)
  // X and Z fitted with the nominal kinematics on the same poses (the "before").
  Pose nominal_flange_from_camera;
  Pose nominal_base_from_plate;
  // Standard deviations [rx, ry, rz (rad), tx, ty, tz (m)] of X and Z, scaled by the observed
  // residual variance.
  std::vector<double> flange_from_camera_std;
  std::vector<double> base_from_plate_std;
  std::vector<IdentifiedDhParameter> parameters;  // all 24: a, d, alpha, theta_offset per joint
  // Covariance of the estimated parameters in the order `estimated_names` (the estimated DH
  // parameters, then X's and Z's six), units m / rad squared.
  std::vector<std::string> estimated_names;
  Eigen::MatrixXd covariance;
  // Identifiability at the start: rank and condition number of the column-scaled Jacobian of the
  // estimated parameters (after the fixes); the numerically fixed parameters and why.
  int rank = 0;
  int estimated_count = 0;
  double condition_number = 0.0;
  std::vector<std::string> numerically_fixed;
  // Loop errors: on the fit poses and on the held-out poses, with the nominal kinematics (X, Z
  // fitted with them) and the identified model, both fitted on the fit poses only.
  std::vector<int> fit_poses;
  std::vector<int> held_out_poses;
  LoopErrorStats fit_before, fit_after;
  LoopErrorStats held_out_before, held_out_after;
  LoopErrorStats final_fit;          // the final model on every pose it was fitted on
  std::vector<std::string> verdict;  // plain words

  bool IsUsable() const { return status == KinematicIdentificationStatus::kOk; }
  // The identified kinematics (IK options: the defaults).
  robot::Ur10Kinematics Kinematics() const { return robot::Ur10Kinematics(dh); }
};

// Identifies the kinematics from `poses`, starting at `nominal` with X and Z from a hand-eye
// calibration (initial_flange_from_camera, initial_base_from_plate). Returns kInvalidInput for bad
// options or non-finite poses, kTooFewPoses with fewer than min_fit_poses fit poses.
KinematicIdentificationResult IdentifyKinematics(const std::vector<KinematicPose>& poses,
                                                 const robot::DhParameters& nominal,
                                                 const Pose& initial_flange_from_camera,
                                                 const Pose& initial_base_from_plate,
                                                 const KinematicIdentificationOptions& options = {},
                                                 const CancellationToken& cancel = {});

// The loop error of Eq. 85 of one pose for kinematics `dh`, X and Z: translation (mm) and
// rotation (deg) of FK_dh(q)^-1 * Z * camera_from_plate^-1 * X^-1.
std::pair<double, double> LoopErrorMmDeg(const robot::DhParameters& dh, const KinematicPose& pose,
                                         const Pose& flange_from_camera,
                                         const Pose& base_from_plate);

// DH parameters as JSON text ({"a": [...], "d": [...], "alpha": [...], "theta_offset": [...]},
// metres and radians) and back; ParseDhParametersJson throws BadInput naming the missing or bad
// field.
std::string DhParametersToJson(const robot::DhParameters& dh);
robot::DhParameters ParseDhParametersJson(const std::string& text);

}  // namespace waymark::calibration
