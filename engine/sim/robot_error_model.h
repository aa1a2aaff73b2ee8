// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The simulated UR10's true geometry: how the flange pose the world sees differs from the pose
// the controller reports (nominal DH forward kinematics of the commanded joints). Frames
// base/flange, metres and radians inside; the error-field statistics report mm and degrees.
//
// What the thesis measured and what we model
// ------------------------------------------
// 5.7.1 reports about ±1 mm position and ±1.5° orientation tolerance (Table 32: distance
// deviation range 0.81 mm; Table 33: RX/RY/RZ ranges 0.8/1.45/1.0° over 50 points in a plane,
// with the tool seated in plate holes, so part of RZ is the freedom of a peg in a hole).
// 5.7.3 is the cleaner measurement: 100 grid positions at constant commanded orientation; the
// static marker transformed to the RCS moves by ranges of 6.5/3.8/3.6 mm and 0.52/0.75/0.10°
// (Table 36). Two facts constrain a model:
//  * a 1.5° rotation error caused by a joint with a lever arm of 0.1–1.2 m would move the flange
//    by 2.6–30 mm, far more than ±1 mm. A UR10 is kinematically calibrated at the factory by
//    position measurements, which leaves orientation errors that do not move the flange origin
//    almost untouched. We therefore split the error into (a) small DH errors (zero offsets,
//    link lengths, twists) plus gravity-induced joint deflection — these give the ±1 mm
//    position error — and (b) a tilt of the wrist-3 axis about the flange origin, fixed in the
//    link-5 frame, which rotates the flange without moving its origin (≈ ±1–1.5°);
//  * at constant flange orientation q6 follows q1, so an error fixed in link 5 turns with q1 in
//    the base frame: its horizontal components vary smoothly and almost linearly across the grid
//    while its vertical component stays constant — exactly Table 36's pattern (alpha, beta vary
//    0.5–0.75°, gamma only 0.10°). Table 36's large marker position ranges follow from those
//    0.5–0.75° times the ≈ 0.5 m camera-to-marker lever arm, not from flange position error.
// Recalibration of the wrist-axis tilt against Tables 35 and 36 (session 2). Session 1 used a
// tilt sigma of 0.8° per axis, reading DESIGN.md's "±1.5°" as an amplitude; Table 33's
// 0.8/1.45/1.0° are ranges (±0.4–0.7°), and UR rotation-vector components near 180° exaggerate
// orientation changes. The two direct measurements, on six simulated robots (seeds 1–6, median;
// `waymark-cli experiment handeye --study both --poses 60 --images projected --seed 1,...,6`):
//   tilt sigma            0°                   0.4° (default)        0.8° (session 1)
//   Table 35 chain mean   0.16/0.18/0.12 mm    1.38/1.90/0.98 mm     2.48/3.75/1.75 mm
//   (thesis 0.91/0.51/1.71 mm, 0.14/0.13/0.13°)
//                         0.02/0.02/0.01°      0.20/0.11/0.10°       0.39/0.22/0.20°
//   Table 36 range, 10 × 10 grid of 20 mm pitch (180 mm, the plate stays in view)
//   (thesis 6.5/3.83/3.63 mm, 0.52/0.75/0.10°)
//                         0.3/0.3/0.3 mm       2.3/1.2/2.5 mm        4.4/2.3/4.7 mm
//                         0.01/0.02/0.01°      0.10/0.29/0.05°       0.20/0.54/0.10°
// Table 35's rotation residuals are the cleanest measure of the orientation error a hand-eye
// cannot absorb, and 0.4° matches them (0.8° is 1.5–3× too strong). Table 36 then comes out at
// about half the thesis's drift at the median robot for a 180 mm grid (on the 360 mm grid of
// the error-field numbers above the larger alpha/beta range is 0.36° median, 0.78° for the
// worst of 20 robots), so the thesis's robot sits at the strong end of the population for
// Table 36 and in its middle for Table 35. One tilt parameter cannot match both medians; the
// thesis does not give the grid's extent (Figure 126), which scales Table 36, while Table 35's
// pose spread (tilts, rolls) is standard, so Table 35 sets the default. Our chain translations in
// x/y stay above Table 35 while its z (1.71 mm) is above ours: the thesis's stereo plate pose was
// noisier in depth than our simulated one, which the robot model cannot and should not mimic.
// Elasticity: joints 2–4 deflect by compliance × gravity torque, with the torque computed from
// approximate UR10 link masses (Universal Robots' published URDF values) and the payload;
// Table 3 attributes 3–8 % of the kinematic error to joint elasticity.
//
// Calibration of the defaults (robot_error_model_test.cc prints these; 20 robots = seeds 1–20,
// each measured on GridOfFlangePoses(): 10 × 10 points, 40 mm apart, tool down, 0.5 m above a
// plate at (40, -660) mm as in 5.7.3):
//  * |position error|: median over robots of the grid mean 0.78 mm, of the grid max 0.85 mm
//    (robots range 0.37–1.75 mm max) — "about ±1 mm";
//  * |rotation error|: median of the grid max 0.55° (robots 0.12–1.12°); per-axis variation over
//    the 360 mm grid 0.03–0.78° for alpha/beta and ≤ 0.01° for gamma (Table 36: 0.52/0.75/0.10°);
//  * smooth: neighbouring grid points differ by ≤ 0.09 mm and ≤ 0.2° (ranges 0.25–0.6 mm and
//    0.1–1.6°); an affine fit over the grid leaves ≤ 20 % (position) / 24 % (rotation) of the
//    range as RMS residual — "nearly linear", as the thesis's extrapolation assumes (4.5.3);
//  * elasticity alone: 0.06 mm mean on the grid (≈ 6–9 % of the position error), 0.14 mm sag of
//    the horizontally stretched arm.

#include <array>
#include <cstdint>
#include <vector>

#include "engine/geometry/pose.h"
#include "engine/geometry/statistics.h"
#include "engine/robot/kinematics.h"
#include "engine/sim/robot_options.h"

namespace waymark::sim {

// Approximate UR10 link masses (kg) of links 1..6 (shoulder, upper arm, forearm, wrist 1–3).
inline constexpr std::array<double, 6> kUr10LinkMassKg{7.778, 12.93, 3.87, 1.96, 1.96, 0.202};

class RobotErrorModel {
 public:
  // Draws the true geometry from `options` with `seed`. Throws std::invalid_argument listing
  // every problem of `options`.
  RobotErrorModel(const RobotErrorOptions& options, std::uint64_t seed);

  const RobotErrorOptions& options() const { return options_; }
  const robot::Ur10Kinematics& nominal() const { return nominal_; }
  // The perturbed DH parameters of the true arm.
  const robot::DhParameters& true_dh() const { return true_kinematics_.dh(); }
  // Tilt of the wrist-3 axis about the flange origin (link-5 frame), rotation vector, radians.
  const Eigen::Vector3d& wrist_axis_tilt() const { return wrist_axis_tilt_; }

  // Gravity torque about each joint axis (Nm; only joints 2–4 are used), with gravity along
  // -z of the base.
  robot::JointVector GravityTorqueNm(const robot::JointVector& joints) const;
  // Elastic deflection of each joint (rad): compliance × gravity torque for joints 2–4.
  robot::JointVector ElasticDeflectionRad(const robot::JointVector& joints) const;

  // Where the flange really is when the controller holds `commanded` joints (no repeatability
  // noise, no vibration). Frames Base/Flange.
  Pose TrueBaseFromFlange(const robot::JointVector& commanded) const;
  // What the controller reports for the same joints (nominal FK).
  Pose ReportedBaseFromFlange(const robot::JointVector& commanded) const;

 private:
  RobotErrorOptions options_;
  robot::Ur10Kinematics nominal_;
  robot::Ur10Kinematics true_kinematics_;
  Eigen::Vector3d wrist_axis_tilt_ = Eigen::Vector3d::Zero();
};

// One point of an error field: reported (nominal) vs true flange pose.
struct ErrorFieldPoint {
  Pose reported_base_from_flange;
  Pose true_base_from_flange;
  Eigen::Vector3d position_error_mm = Eigen::Vector3d::Zero();   // true - reported, base frame
  Eigen::Vector3d rotation_error_deg = Eigen::Vector3d::Zero();  // rotvec(R_true R_rep^T), base
};

// The error field over a rows × cols grid of flange poses (row-major), with the evidence that it
// is smooth and nearly linear.
struct ErrorFieldStats {
  std::vector<ErrorFieldPoint> points;
  int rows = 0;
  int cols = 0;
  SampleStats position_error_mm;   // |true - reported| translation, mm
  SampleStats rotation_error_deg;  // rotation angle between true and reported, degrees
  std::array<SampleStats, 3> position_component_mm;   // x, y, z of the position error, mm
  std::array<SampleStats, 3> rotation_component_deg;  // x, y, z of the rotation error, degrees
  double max_neighbour_position_step_mm = 0.0;        // largest change between grid neighbours, mm
  double max_neighbour_rotation_step_deg = 0.0;       // ... of the rotation error, degrees
  double position_range_mm = 0.0;   // largest per-component range of the position error, mm
  double rotation_range_deg = 0.0;  // largest per-component range of the rotation error, deg
  // RMS residual of a per-component affine fit e = A [x y z 1] over the grid, relative to the
  // component's range (0 = perfectly linear). Worst component reported.
  double position_nonlinearity = 0.0;
  double rotation_nonlinearity = 0.0;
};

// The thesis's 5.7.3 experiment: 100 flange positions on a 10 × 10 grid (Figure 126) at
// constant tool-down orientation, above a plate at the given centre. Spacing in metres.
std::vector<Pose> GridOfFlangePoses(int rows = 10, int cols = 10,
                                    const Eigen::Vector3d& centre_m = {0.04, -0.66, 0.5},
                                    double spacing_m = 0.04);

// Error field of `model` at reported poses `grid` (rows × cols, row-major). Joints from nominal
// IK nearest to `home` (elbow up, tool down). Throws if a grid pose is unreachable.
ErrorFieldStats MeasureErrorField(const RobotErrorModel& model, const std::vector<Pose>& grid,
                                  int rows, int cols);

// A typical working configuration: elbow up, tool pointing down, in front of the robot.
robot::JointVector HomeJoints();

}  // namespace waymark::sim
