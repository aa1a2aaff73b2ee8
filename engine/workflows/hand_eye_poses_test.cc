// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/hand_eye_poses.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "engine/core/units.h"
#include "engine/geometry/rotation.h"

namespace waymark::workflows {
namespace {

using robot::ElbowBranch;
using robot::ShoulderBranch;
using robot::WristBranch;

// A plate lying on the table 0.75 m in front of the robot, 5 cm below the base plane.
Pose PlateOnTable() {
  return Pose(RotationFromEuler({0, 0, RadFromDeg(20)}), Eigen::Vector3d(0.1, -0.75, -0.05),
              Frame::Base(), Frame::Plate());
}

Pose NominalHandEye() {
  Vector6d camera_from_flange;  // Table 34
  camera_from_flange << 68.69, 124.6, -57.47, 11.26, -7.42, 1.87;
  return Pose::FromXyzMmEulerDeg(camera_from_flange)
      .inverse()
      .WithFrames(Frame::Flange(), Frame::Camera());
}

// A start pose above the plate, tool down.
JointVector StartJoints(const Ur10Kinematics& kin) {
  const Pose base_from_flange(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                              Eigen::Vector3d(0.1, -0.7, 0.4), Frame::Base(), Frame::Flange());
  const auto ik = kin.Solve(base_from_flange);
  EXPECT_FALSE(ik.solutions.empty());
  for (const auto& s : ik.solutions) {
    if (s.shoulder == ShoulderBranch::kPlus && s.elbow == ElbowBranch::kPlus &&
        s.wrist == WristBranch::kPlus) {
      return s.joints;
    }
  }
  return ik.solutions.front().joints;
}

TEST(HandEyePoses, TwentyReachableVariedPosesInTheDepthOfField) {
  const Ur10Kinematics kin;
  const JointVector start = StartJoints(kin);
  const HandEyePosePlan plan = PlanHandEyePoses(kin, start, PlateOnTable(), NominalHandEye());
  ASSERT_TRUE(plan.ok) << plan.message;
  ASSERT_EQ(plan.poses.size(), 20u);
  const Pose base_from_plate = PlateOnTable();
  std::vector<Eigen::Vector3d> axes;
  for (const PlannedPose& p : plan.poses) {
    // Reachable: the joints reproduce the flange pose.
    EXPECT_TRUE(kin.BaseFromFlange(p.joints).IsApprox(p.base_from_flange, 1e-9, 1e-9));
    // The camera looks at the plate from the promised tilt and distance.
    const Pose plate_from_camera =
        base_from_plate.inverse() * p.base_from_flange * NominalHandEye();
    const Eigen::Vector3d optical_axis = plate_from_camera.rotation().col(2);
    const double tilt = DegFromRad(std::acos(-optical_axis.z()));
    EXPECT_GE(tilt, 15.0 - 1e-6);
    EXPECT_LE(tilt, 35.0 + 1e-6);
    const double distance = plate_from_camera.translation().norm();
    EXPECT_GT(distance, 0.40);
    EXPECT_LT(distance, 0.49);
    // Above the table.
    EXPECT_GT(plate_from_camera.translation().z(), 0.08 - 1e-9);
    // No wrist flip relative to the start.
    EXPECT_EQ(std::sin(p.joints[4]) >= 0.0, std::sin(start[4]) >= 0.0);
    axes.push_back(optical_axis);
  }
  // Varied directions: the optical axes spread over more than the tilt cone's half angle.
  double spread = 0.0;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    for (std::size_t b = a + 1; b < axes.size(); ++b) {
      spread = std::max(spread, DegFromRad(std::acos(std::clamp(axes[a].dot(axes[b]), -1.0, 1.0))));
    }
  }
  EXPECT_GT(spread, 40.0);
  // Distinct poses: no two within 2 degrees and 5 mm of each other.
  for (std::size_t a = 0; a < plan.poses.size(); ++a) {
    for (std::size_t b = a + 1; b < plan.poses.size(); ++b) {
      const PoseDifference d =
          Difference(plan.poses[a].base_from_flange, plan.poses[b].base_from_flange);
      EXPECT_TRUE(d.rotation_rad > RadFromDeg(2.0) || d.translation_m > 0.005) << a << " vs " << b;
    }
  }
}

TEST(HandEyePoses, OrderingIsShorterThanRandomOrders) {
  const Ur10Kinematics kin;
  const JointVector start = StartJoints(kin);
  const HandEyePosePlan plan = PlanHandEyePoses(kin, start, PlateOnTable(), NominalHandEye());
  ASSERT_TRUE(plan.ok) << plan.message;
  auto travel = [&](const std::vector<PlannedPose>& poses) {
    double sum = 0.0;
    JointVector current = start;
    for (const PlannedPose& p : poses) {
      double d = 0.0;
      for (int i = 0; i < 6; ++i) d = std::max(d, std::abs(p.joints[i] - current[i]));
      sum += d;
      current = p.joints;
    }
    return sum;
  };
  EXPECT_NEAR(travel(plan.poses), plan.total_travel_rad, 1e-12);
  std::mt19937_64 rng(3);
  std::vector<PlannedPose> shuffled = plan.poses;
  double random_sum = 0.0;
  for (int i = 0; i < 50; ++i) {
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    random_sum += travel(shuffled);
  }
  EXPECT_LT(plan.total_travel_rad, 0.6 * random_sum / 50);
}

TEST(HandEyePoses, DeterministicForASeed) {
  const Ur10Kinematics kin;
  const JointVector start = StartJoints(kin);
  const auto a = PlanHandEyePoses(kin, start, PlateOnTable(), NominalHandEye());
  const auto b = PlanHandEyePoses(kin, start, PlateOnTable(), NominalHandEye());
  ASSERT_EQ(a.poses.size(), b.poses.size());
  for (std::size_t i = 0; i < a.poses.size(); ++i) EXPECT_EQ(a.poses[i].joints, b.poses[i].joints);
}

TEST(HandEyePoses, UnreachablePlateAndBadOptionsAreExplained) {
  const Ur10Kinematics kin;
  const JointVector start = StartJoints(kin);
  const Pose far_away(Eigen::Matrix3d::Identity(), Eigen::Vector3d(3.0, 0.0, 0.0));
  const auto plan = PlanHandEyePoses(kin, start, far_away, NominalHandEye());
  EXPECT_FALSE(plan.ok);
  EXPECT_NE(plan.message.find("reachable"), std::string::npos) << plan.message;
  EXPECT_GT(plan.rejected_unreachable, 0);
  HandEyePosePlanOptions bad;
  bad.pose_count = 2;
  bad.min_tilt_deg = 40.0;
  EXPECT_EQ(bad.Validate().size(), 2u);
  EXPECT_FALSE(PlanHandEyePoses(kin, start, PlateOnTable(), NominalHandEye(), bad).ok);
}

}  // namespace
}  // namespace waymark::workflows
