// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/platform.h"

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <sstream>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::sim {
namespace {

void NonNegative(double value, const char* name, double upper, const char* upper_why,
                 std::vector<std::string>& problems) {
  std::ostringstream s;
  if (!(std::isfinite(value) && value >= 0.0)) {
    s << name << " = " << value << " must be finite and >= 0";
    problems.push_back(s.str());
  } else if (value > upper) {
    s << name << " = " << value << " must be <= " << upper << " (" << upper_why << ")";
    problems.push_back(s.str());
  }
}

}  // namespace

std::vector<std::string> DockingOptions::Validate() const {
  std::vector<std::string> problems;
  NonNegative(translation_spread_mm, "translation_spread_mm", 1000.0,
              "a platform that misses the dock by a metre has not docked", problems);
  NonNegative(rotation_spread_deg, "rotation_spread_deg", 90.0, "beyond a quarter turn", problems);
  NonNegative(tilt_spread_deg, "tilt_spread_deg", 10.0, "the base would tip over", problems);
  return problems;
}

Platform::Platform(const DockingOptions& options, std::uint64_t seed,
                   const Pose& nominal_workstation_from_base)
    : options_(options),
      seed_(seed),
      nominal_(nominal_workstation_from_base),
      true_workstation_from_base_(nominal_workstation_from_base) {
  const auto problems = options_.Validate();
  if (!problems.empty()) {
    std::string text = "DockingOptions: ";
    for (std::size_t i = 0; i < problems.size(); ++i) text += (i ? "; " : "") + problems[i];
    ThrowInvalidArgument(text);
  }
}

int Platform::Dock() {
  ++dock_count_;
  // One stream per docking: the n-th docking of a seed is always the same pose.
  std::seed_seq seq{static_cast<std::uint32_t>(seed_), static_cast<std::uint32_t>(seed_ >> 32),
                    static_cast<std::uint32_t>(dock_count_), 0xd0c4u};
  std::mt19937_64 rng(seq);
  auto uniform = [&](double half_width) {
    return std::uniform_real_distribution<double>(-half_width, half_width)(rng);
  };
  const double dx = MFromMm(uniform(options_.translation_spread_mm));
  const double dy = MFromMm(uniform(options_.translation_spread_mm));
  const double yaw = RadFromDeg(uniform(options_.rotation_spread_deg));
  const double tilt_x = RadFromDeg(uniform(options_.tilt_spread_deg));
  const double tilt_y = RadFromDeg(uniform(options_.tilt_spread_deg));
  // Offset in the workstation frame; the platform turns about its own base origin.
  Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
  offset.translation() = Eigen::Vector3d(dx, dy, 0.0);
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  Eigen::Isometry3d t = offset * nominal_.isometry();
  t.linear() = turn * t.linear();
  true_workstation_from_base_ = Pose(t, nominal_.target(), nominal_.source());
  return dock_count_;
}

}  // namespace waymark::sim
