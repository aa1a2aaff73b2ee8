// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/detection: the visible contours of a CAD model for a camera and a pose (thesis 4.3.1,
// 4.2.2 supervision): the silhouette plus the feature edges whose dihedral angle is above a
// threshold, hidden lines removed, as polylines in raw (distorted) pixel coordinates. The map
// wizard overlays exactly these; the pose refinement samples them.
//
// Frames and units: camera_from_object maps OCS to the camera frame; metres; pixels as in
// camera_model.h (raw image, distortion applied).

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "engine/cad/mesh.h"
#include "engine/camera/camera_model.h"
#include "engine/geometry/pose.h"

namespace waymark::detection {

struct ContourOptions {
  double feature_angle_deg = 30.0;    // an edge is a feature edge above this dihedral angle
  double sample_step_px = 1.0;        // spacing of projected samples along an edge, px
  bool remove_hidden = true;          // drop samples occluded by the mesh itself
  double occlusion_epsilon_m = 1e-5;  // ray start offset for the visibility test

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

enum class ContourKind { kSilhouette, kFeature };

struct ContourPolyline {
  ContourKind kind = ContourKind::kFeature;
  std::vector<Eigen::Vector2d> points_px;  // raw pixels, consecutive samples of one visible run
};

// One visible contour sample: its 3D point on the model and its image position and normal.
struct ContourSample {
  Eigen::Vector3d point_object_m = Eigen::Vector3d::Zero();  // on the edge, OCS
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();           // raw pixel
  Eigen::Vector2d normal = Eigen::Vector2d::UnitX();  // unit image normal of the projected edge
  ContourKind kind = ContourKind::kFeature;
  int edge = -1;  // index of the mesh edge it lies on
  // Where a real part may deviate from this sharp CAD edge (a rounded or deburred edge): a
  // sharp convex edge (faces bent by 60° or more) gets the id of its line (its pair of planes:
  // the mesh edges of one straight CAD edge share it) and the outward unit normals of its two
  // faces (OCS); -1 and zero for other edges.
  int deviation_line = -1;
  Eigen::Vector3d face_normal_a = Eigen::Vector3d::Zero();
  Eigen::Vector3d face_normal_b = Eigen::Vector3d::Zero();
};

// Precomputes the mesh's edge graph (feature edges, candidate silhouette edges) once; projecting
// is then cheap enough for every refinement iteration.
class ContourProjector {
 public:
  // Throws BadInput when the options are invalid (every problem listed) and
  // std::invalid_argument when the mesh has no triangles. Vertices are welded by position first
  // (meshes from STL files are unwelded), so mesh() is the welded copy.
  explicit ContourProjector(const cad::Mesh& mesh, const ContourOptions& options = {});

  // Visible contours as polylines (for overlays).
  std::vector<ContourPolyline> Project(const CameraModel& camera,
                                       const Pose& camera_from_object) const;
  // Visible contour samples (for refinement and model creation), spaced about
  // options.sample_step_px apart (or spacing_px when > 0).
  std::vector<ContourSample> Samples(const CameraModel& camera, const Pose& camera_from_object,
                                     double spacing_px = 0.0) const;

  const cad::Mesh& mesh() const { return mesh_; }
  const ContourOptions& options() const { return options_; }

 private:
  struct Edge {
    int a = 0, b = 0;           // vertex indices
    int left = -1, right = -1;  // adjacent triangles (right -1: boundary)
    bool feature = false;       // dihedral angle above the threshold (or boundary)
    int deviation_line = -1;    // see ContourSample
    Eigen::Vector3d face_normal_a = Eigen::Vector3d::Zero(),
                    face_normal_b = Eigen::Vector3d::Zero();
  };
  // Contour edges at a pose (camera centre in OCS): silhouette or feature, both faces not
  // turned away.
  std::vector<std::pair<int, ContourKind>> ContourEdges(
      const Eigen::Vector3d& centre_in_object) const;
  // Whether the ray from p (OCS) towards the camera centre is free of the mesh.
  bool Visible(const Eigen::Vector3d& p_object, const Eigen::Vector3d& centre_in_object) const;

  cad::Mesh mesh_;  // own copy (with its BVH for the visibility rays)
  ContourOptions options_;
  std::vector<Edge> edges_;
  std::vector<Eigen::Vector3d> normals_;  // per triangle of mesh_ (zero when degenerate)
};

}  // namespace waymark::detection
