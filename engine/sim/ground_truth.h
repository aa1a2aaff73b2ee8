// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Ground truth of a simulated workstation, for tests and experiments ONLY: true camera models,
// true camera poses, the true hand-eye, true poses of plates, markers and parts and the as-built
// positions of their features. Algorithms under test never get this; they get images (through
// CameraPair), the nominal robot pose and the CAD/plate/marker definitions.
//
// Frames and units: world = workstation frame, metres (JSON output: mm and degrees).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "engine/camera/camera_model.h"
#include "engine/geometry/pose.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace waymark::sim {

struct FeatureTruth {
  std::string name;                                            // "mark_3_4", "P0", "corner_2"
  Eigen::Vector2d nominal_in_plane = Eigen::Vector2d::Zero();  // design, metres
  Eigen::Vector2d true_in_plane = Eigen::Vector2d::Zero();     // as built, metres
  Eigen::Vector3d true_in_world = Eigen::Vector3d::Zero();     // as built, world, metres
};

struct PlaneTruth {
  std::string name;
  Pose world_from_plane;
  std::vector<FeatureTruth> features;
};

struct PartTruth {
  std::string name;
  Pose world_from_object;
};

struct GroundTruth {
  CameraModel left;
  CameraModel right;
  Pose right_from_left;
  Pose flange_from_camera;
  Pose world_from_left;
  Pose world_from_right;
  std::vector<PlaneTruth> planes;
  std::vector<PartTruth> parts;
};

GroundTruth ComputeGroundTruth(const Scenario& scenario, const Scene& scene,
                               const Pose& world_from_left);

// JSON (mm, degrees, pixels), with the projections of every feature point into both images
// when it is in front of the camera (raw, distorted pixel coordinates).
std::string GroundTruthToJson(const GroundTruth& truth);

}  // namespace waymark::sim
