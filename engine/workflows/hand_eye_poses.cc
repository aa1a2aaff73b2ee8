// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/hand_eye_poses.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"

namespace waymark::workflows {
namespace {

// plate_from_camera looking at the plate centre (shifted by the aim offset) from a tilt and
// azimuth around the plate normal, at a distance, rolled about the optical axis.
Pose PlateFromCamera(double tilt, double azimuth, double roll, double distance, double aim_x) {
  const Eigen::Vector3d direction(std::sin(tilt) * std::cos(azimuth),
                                  std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
  const Eigen::Vector3d z_axis = -direction;  // optical axis towards the plate
  Eigen::Vector3d x_axis = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z_axis) * z_axis;
  if (x_axis.norm() < 1e-6) x_axis = Eigen::Vector3d::UnitY();
  x_axis.normalize();
  const Eigen::Vector3d y_axis = z_axis.cross(x_axis);
  Eigen::Matrix3d r;
  r << x_axis, y_axis, z_axis;
  r = r * RotationFromEuler({0.0, 0.0, roll});
  // The camera's own x axis: move it so the plate centre appears aim_x to its right.
  const Eigen::Vector3d centre = distance * direction - aim_x * r.col(0);
  return Pose(r, centre);
}

double JointDistance(const JointVector& a, const JointVector& b) {
  double d = 0.0;
  for (int i = 0; i < 6; ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

struct Candidate {
  PlannedPose pose;
  Eigen::Matrix<double, 5, 1> feature;  // for spreading the selection
};

}  // namespace

std::vector<std::string> HandEyePosePlanOptions::Validate() const {
  std::vector<std::string> problems;
  auto add = [&](const std::string& s) { problems.push_back(s); };
  if (pose_count < 3) add("pose_count = " + std::to_string(pose_count) + ": must be >= 3");
  if (!(min_tilt_deg >= 0.0 && min_tilt_deg <= max_tilt_deg && max_tilt_deg < 80.0)) {
    add("min_tilt_deg/max_tilt_deg = " + std::to_string(min_tilt_deg) + "/" +
        std::to_string(max_tilt_deg) + ": need 0 <= min <= max < 80");
  }
  if (!(max_roll_deg >= 0.0 && max_roll_deg <= 180.0)) {
    add("max_roll_deg = " + std::to_string(max_roll_deg) + ": must be within [0, 180]");
  }
  if (!(min_distance_m > 0.0 && min_distance_m <= max_distance_m)) {
    add("min_distance_m/max_distance_m: need 0 < min <= max");
  }
  if (!(clearance_m >= 0.0)) add("clearance_m = " + std::to_string(clearance_m) + ": must be >= 0");
  if (candidates < pose_count) {
    add("candidates = " + std::to_string(candidates) + ": must be >= pose_count");
  }
  return problems;
}

HandEyePosePlan PlanHandEyePoses(const Ur10Kinematics& kinematics, const JointVector& start,
                                 const Pose& base_from_plate, const Pose& flange_from_camera,
                                 const HandEyePosePlanOptions& options) {
  HandEyePosePlan plan;
  if (const auto problems = options.Validate(); !problems.empty()) {
    plan.message = "invalid pose plan options: " + Join(problems, "; ");
    return plan;
  }
  const Pose base_from_plate_bare = base_from_plate.WithFrames({}, {});
  const Pose camera_from_flange = flange_from_camera.WithFrames({}, {}).inverse();
  // Branch of the start configuration: keep it so the wrist never flips between poses.
  const bool start_wrist_positive = std::sin(start[4]) >= 0.0;
  const Eigen::Vector3d plate_normal = base_from_plate_bare.rotation().col(2);
  const Eigen::Vector3d plate_origin = base_from_plate_bare.translation();

  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> tilt(RadFromDeg(options.min_tilt_deg),
                                              RadFromDeg(options.max_tilt_deg));
  std::uniform_real_distribution<double> azimuth(-kPi, kPi);
  std::uniform_real_distribution<double> roll(-RadFromDeg(options.max_roll_deg),
                                              RadFromDeg(options.max_roll_deg));
  std::uniform_real_distribution<double> distance(options.min_distance_m, options.max_distance_m);
  std::vector<Candidate> candidates;
  for (int i = 0; i < options.candidates; ++i) {
    PlannedPose p;
    const double t = tilt(rng), a = azimuth(rng), r = roll(rng), d = distance(rng);
    p.tilt_deg = DegFromRad(t);
    p.azimuth_deg = DegFromRad(a);
    p.roll_deg = DegFromRad(r);
    p.distance_m = d;
    const Pose base_from_camera =
        base_from_plate_bare * PlateFromCamera(t, a, r, d, options.aim_offset_x_m);
    p.base_from_flange = base_from_camera * camera_from_flange;
    const double camera_height = plate_normal.dot(base_from_camera.translation() - plate_origin);
    const double flange_height = plate_normal.dot(p.base_from_flange.translation() - plate_origin);
    if (camera_height < options.clearance_m || flange_height < options.clearance_m) {
      ++plan.rejected_clearance;
      continue;
    }
    const robot::IkResult ik =
        kinematics.Solve(p.base_from_flange.WithFrames(Frame::Base(), Frame::Flange()));
    bool found = false;
    double best = std::numeric_limits<double>::infinity();
    for (const robot::IkSolution& s : ik.solutions) {
      if ((std::sin(s.joints[4]) >= 0.0) != start_wrist_positive || s.wrist_singular) continue;
      // Same shoulder side and elbow sense as the start: small, safe reconfigurations only.
      if (std::cos(s.joints[0] - start[0]) < 0.0 || (s.joints[2] >= 0.0) != (start[2] >= 0.0))
        continue;
      const double dist = JointDistance(s.joints, start);
      if (dist < best) {
        best = dist;
        p.joints = s.joints;
        found = true;
      }
    }
    if (!found) {
      ++plan.rejected_unreachable;
      continue;
    }
    Candidate c;
    c.pose = p;
    c.feature << std::sin(t) * std::cos(a) / std::sin(RadFromDeg(options.max_tilt_deg)),
        std::sin(t) * std::sin(a) / std::sin(RadFromDeg(options.max_tilt_deg)),
        r / std::max(RadFromDeg(options.max_roll_deg), 1e-6),
        (d - options.min_distance_m) /
            std::max(options.max_distance_m - options.min_distance_m, 1e-6),
        (t - RadFromDeg(options.min_tilt_deg)) /
            std::max(RadFromDeg(options.max_tilt_deg - options.min_tilt_deg), 1e-6);
    candidates.push_back(c);
  }
  if (static_cast<int>(candidates.size()) < options.pose_count) {
    std::ostringstream m;
    m << "only " << candidates.size() << " of " << options.candidates
      << " candidate poses are reachable without a wrist flip and above the table (need "
      << options.pose_count << "; " << plan.rejected_unreachable << " unreachable, "
      << plan.rejected_clearance
      << " too low). Move the platform closer to the plate or place "
         "the plate nearer the robot's front.";
    plan.message = m.str();
    return plan;
  }

  // Farthest-point selection spreads the poses over tilt direction, roll and distance.
  std::vector<std::size_t> chosen;
  std::vector<double> nearest(candidates.size(), std::numeric_limits<double>::infinity());
  std::size_t next = 0;
  for (std::size_t i = 1; i < candidates.size(); ++i) {
    if (candidates[i].pose.tilt_deg > candidates[next].pose.tilt_deg) next = i;
  }
  while (static_cast<int>(chosen.size()) < options.pose_count) {
    const std::size_t added = next;
    chosen.push_back(added);
    double farthest = -1.0;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      nearest[i] =
          std::min(nearest[i], (candidates[i].feature - candidates[added].feature).squaredNorm());
      if (nearest[i] > farthest) {
        farthest = nearest[i];
        next = i;
      }
    }
  }

  // Nearest-neighbour ordering in joint space from the start, then 2-opt improvement.
  std::vector<std::size_t> order;
  std::vector<bool> used(chosen.size(), false);
  JointVector current = start;
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    std::size_t best_index = 0;
    double best_distance = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < chosen.size(); ++j) {
      if (used[j]) continue;
      const double d = JointDistance(current, candidates[chosen[j]].pose.joints);
      if (d < best_distance) {
        best_distance = d;
        best_index = j;
      }
    }
    used[best_index] = true;
    order.push_back(chosen[best_index]);
    current = candidates[chosen[best_index]].pose.joints;
  }
  auto joints_of = [&](int k) -> const JointVector& {
    return k < 0 ? start : candidates[order[static_cast<std::size_t>(k)]].pose.joints;
  };
  bool improved = true;
  for (int sweep = 0; improved && sweep < 20; ++sweep) {
    improved = false;
    for (int i = 0; i + 1 < static_cast<int>(order.size()); ++i) {
      for (int j = i + 1; j < static_cast<int>(order.size()); ++j) {
        const double before =
            JointDistance(joints_of(i - 1), joints_of(i)) +
            (j + 1 < static_cast<int>(order.size()) ? JointDistance(joints_of(j), joints_of(j + 1))
                                                    : 0.0);
        const double after =
            JointDistance(joints_of(i - 1), joints_of(j)) +
            (j + 1 < static_cast<int>(order.size()) ? JointDistance(joints_of(i), joints_of(j + 1))
                                                    : 0.0);
        if (after + 1e-12 < before) {
          std::reverse(order.begin() + i, order.begin() + j + 1);
          improved = true;
        }
      }
    }
  }
  current = start;
  for (const std::size_t index : order) {
    PlannedPose p = candidates[index].pose;
    p.base_from_flange = p.base_from_flange.WithFrames(Frame::Base(), Frame::Flange());
    plan.total_travel_rad += JointDistance(current, p.joints);
    current = p.joints;
    plan.poses.push_back(p);
  }
  plan.ok = true;
  std::ostringstream m;
  m.precision(3);
  m << "planned " << plan.poses.size() << " poses (tilts " << options.min_tilt_deg << "-"
    << options.max_tilt_deg << " deg), total joint travel " << DegFromRad(plan.total_travel_rad)
    << " deg";
  plan.message = m.str();
  return plan;
}

}  // namespace waymark::workflows
