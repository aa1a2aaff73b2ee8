// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Options of the simulated robot and mobile platform (DESIGN.md "Simulator"; thesis 5.7.1,
// Table 37). Shared by the scenario file (scenario.h) and the simulated robot (sim_robot.h).
// Defaults reproduce the thesis's UR10: about ±1 mm position and a few tenths of a degree
// orientation absolute error (DESIGN.md's "±1.5°" is Table 33's range; the tilt was calibrated
// to Table 35, see robot_error_model.h) that varies smoothly over the workspace, ±0.1 mm
// repeatability, minimum motion increment 0.15 mm / 0.17°. The geometry sigmas were calibrated by
// measuring the error field of 20 simulated robots on the thesis's 100-point grid (numbers in
// robot_error_model.h); the motion-time defaults give 0.79 s for the thesis's 10.7 mm support-point
// step, 1.29 s with the 0.5 s vibration wait (thesis 5.9: 1.3 s).

#include <cstdint>
#include <string>
#include <vector>

namespace waymark::sim {

// How the true robot geometry differs from the nominal UR10 DH model. Each error is drawn once
// per robot from N(0, sigma) with the scenario's seed.
struct RobotErrorOptions {
  // Geometry (see robot_error_model.h for why the error is split this way and how the defaults
  // were calibrated against thesis 5.7.1 / 5.7.3).
  double joint_zero_offset_sigma_deg = 0.03;  // encoder zero offset of joints 1-3, degrees
  double wrist_zero_offset_sigma_deg = 0.02;  // encoder zero offset of joints 4-6, degrees
  double link_length_sigma_mm = 0.2;          // DH a and d errors per link, mm
  double link_twist_sigma_deg = 0.01;         // DH alpha error per link, degrees
  double wrist_axis_tilt_sigma_deg = 0.4;     // tilt of the joint-6 axis about the flange
                                              // origin (x and y of link 5), degrees
  double joint_elasticity_deg_per_nm = 4e-5;  // joint 2-4 deflection under gravity, deg/Nm
  double payload_kg = 1.0;                    // camera pair, mount and gripper at the flange, kg
  double payload_com_mm = 60.0;               // payload centre of mass along flange z, mm
  // Repeatability and the controller.
  double repeatability_mm = 0.1;     // ± bound of the per-move random error, mm
  double repeatability_deg = 0.005;  // ± bound of the per-move random rotation, deg
  double min_increment_mm = 0.15;    // smaller Cartesian moves are ignored, mm
  double min_increment_deg = 0.17;   // smaller rotations are ignored, degrees
  // Motion-time model: trapezoidal profiles plus a fixed overhead per command.
  double max_speed_m_s = 0.25;             // Cartesian speed of linear moves, m/s
  double max_accel_m_s2 = 0.5;             // Cartesian acceleration, m/s^2
  double max_angular_speed_deg_s = 45.0;   // tool rotation speed of linear moves, deg/s
  double max_angular_accel_deg_s2 = 90.0;  // tool rotation acceleration, deg/s^2
  double max_joint_speed_deg_s = 60.0;     // joint speed of joint moves, deg/s
  double max_joint_accel_deg_s2 = 80.0;    // joint acceleration of joint moves, deg/s^2
  double settle_overhead_s = 0.5;          // controller overhead per move, s
  // Post-motion vibration of the flange: amplitude * exp(-t / decay) * cos(2 pi f t).
  double vibration_amplitude_mm = 0.05;   // flange vibration right after a move, mm
  double vibration_amplitude_deg = 0.05;  // flange rotation vibration right after a move, deg
                                          // (≈ 0.4 mm at a marker 0.45 m from the camera)
  double vibration_decay_s = 0.15;        // time constant; ~0.5 s until it is negligible
  double vibration_frequency_hz = 8.0;    // vibration frequency, Hz
  bool perfect = false;                   // true: no geometry error, no noise, no vibration

  // Every problem at once, each naming the field, its value and the rule (robot_error_model.cc).
  std::vector<std::string> Validate() const;
};

// Each docking of the mobile platform puts the robot base at a new random pose around the
// nominal docking pose.
struct DockingOptions {
  double translation_spread_mm = 50.0;  // ± uniform in X and Y of the workstation frame, mm
  double rotation_spread_deg = 5.0;     // ± uniform about the vertical axis, degrees
  double tilt_spread_deg = 0.2;         // ± uniform about X and Y (uneven floor), degrees

  // Every problem at once, each naming the field (platform.cc).
  std::vector<std::string> Validate() const;
};

}  // namespace waymark::sim
