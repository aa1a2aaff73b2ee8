// SPDX-License-Identifier: GPL-3.0-or-later
// The simulated mobile platform: docking spread, determinism, bad options.

#include "engine/sim/platform.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/units.h"
#include "engine/geometry/rotation.h"

namespace waymark::sim {
namespace {

TEST(Platform, StartsAtTheNominalPose) {
  const Pose nominal = Pose::FromXyzMmEulerDeg((Vector6d() << 800, -200, 0, 0, 0, 90).finished(),
                                               Frame::Workstation(), Frame::Base());
  const Platform platform(DockingOptions{}, 1, nominal);
  EXPECT_TRUE(platform.TrueWorkstationFromBase().IsApprox(nominal));
  EXPECT_EQ(platform.dock_count(), 0);
}

TEST(Platform, DockingSpreadMatchesTheOptions) {
  const Pose nominal = Pose::FromXyzMmEulerDeg((Vector6d() << 800, -200, 0, 0, 0, 90).finished(),
                                               Frame::Workstation(), Frame::Base());
  const DockingOptions options;  // ±50 mm, ±5°, ±0.2° tilt
  Platform platform(options, 5, nominal);
  double max_dx = 0.0, max_yaw = 0.0, max_tilt = 0.0;
  for (int i = 1; i <= 300; ++i) {
    EXPECT_EQ(platform.Dock(), i);
    const Pose& truth = platform.TrueWorkstationFromBase();
    EXPECT_EQ(truth.target(), Frame::Workstation());
    EXPECT_EQ(truth.source(), Frame::Base());
    const Eigen::Vector3d d = MmFromM(1.0) * (truth.translation() - nominal.translation());
    EXPECT_LE(std::abs(d.x()), options.translation_spread_mm);
    EXPECT_LE(std::abs(d.y()), options.translation_spread_mm);
    EXPECT_NEAR(d.z(), 0.0, 1e-9);
    max_dx = std::max(max_dx, std::abs(d.x()));
    // Rotation relative to nominal, in the workstation frame.
    const Eigen::Matrix3d r = truth.rotation() * nominal.rotation().transpose();
    const double yaw = DegFromRad(std::atan2(r(1, 0), r(0, 0)));
    const double tilt = DegFromRad(std::acos(std::clamp(r(2, 2), -1.0, 1.0)));
    EXPECT_LE(std::abs(yaw), options.rotation_spread_deg + 1e-9);
    EXPECT_LE(tilt, std::sqrt(2.0) * options.tilt_spread_deg + 1e-9);
    max_yaw = std::max(max_yaw, std::abs(yaw));
    max_tilt = std::max(max_tilt, tilt);
  }
  // Uniform draws come close to the bounds over 300 dockings.
  EXPECT_GT(max_dx, 0.9 * options.translation_spread_mm);
  EXPECT_GT(max_yaw, 0.9 * options.rotation_spread_deg);
  EXPECT_GT(max_tilt, 0.5 * options.tilt_spread_deg);
}

TEST(Platform, DeterministicForASeed) {
  Platform a(DockingOptions{}, 9);
  Platform b(DockingOptions{}, 9);
  Platform c(DockingOptions{}, 10);
  for (int i = 0; i < 5; ++i) {
    a.Dock();
    b.Dock();
    c.Dock();
    EXPECT_TRUE(a.TrueWorkstationFromBase().matrix() == b.TrueWorkstationFromBase().matrix());
    EXPECT_FALSE(a.TrueWorkstationFromBase().IsApprox(c.TrueWorkstationFromBase(), 1e-6, 1e-6));
  }
}

TEST(PlatformBadInput, EveryBadFieldIsNamed) {
  DockingOptions o;
  o.translation_spread_mm = -1.0;
  o.rotation_spread_deg = 120.0;
  o.tilt_spread_deg = std::nan("");
  const auto problems = o.Validate();
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_NE(problems[0].find("translation_spread_mm"), std::string::npos);
  EXPECT_NE(problems[1].find("rotation_spread_deg"), std::string::npos);
  EXPECT_NE(problems[2].find("tilt_spread_deg"), std::string::npos);
  EXPECT_THROW(Platform(o, 1), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::sim
