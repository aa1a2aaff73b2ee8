// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Test helper (cad_test only): writes small STEP parts with Open CASCADE, so that no STEP binary
// is committed. A block with a through or blind hole (optionally chamfered at its top rim) or a
// boss, optionally tilted, written in a chosen STEP length unit. Dimensions in mm.

#include <Eigen/Core>
#include <filesystem>
#include <string>

namespace waymark::cad::testing {

struct TestPartSpec {
  Eigen::Vector3d box_min_mm{-30.0, -20.0, -20.0};  // block corners, mm (top face at max z)
  Eigen::Vector3d box_max_mm{70.0, 40.0, 0.0};
  double hole_radius_mm = 3.5;  // hole at x = y = 0 along z; 0: no hole
  double hole_depth_mm = 0.0;   // 0: through; otherwise a blind hole this deep from the top
  double chamfer_mm = 0.0;      // 45° chamfer of the hole's top rim; 0: none
  double boss_radius_mm = 0.0;  // > 0: a cylinder 5 mm high on the top face at (20, 10) mm
  double tilt_deg = 0.0;        // the whole part rotated about the x axis
  std::string unit = "MM";      // STEP length unit written (OCCT write.step.unit: MM, M, INCH)
};

// Throws std::runtime_error when OCCT fails (a broken test, not bad input).
void WriteTestPartStep(const std::filesystem::path& path, const TestPartSpec& spec);

// A STEP file holding only a straight edge (no face).
void WriteEdgeOnlyStep(const std::filesystem::path& path);

}  // namespace waymark::cad::testing
