// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/detection: the shape model of shape-based 3D matching (SBM, thesis 4.3.1, HALCON's
// create_shape_model_3d rebuilt): views of the CAD model on a sphere inside a user pose range
// (longitude, latitude, distance, in-plane rotation), each rendered as a 3-channel normal image
// whose amplitude above a threshold gives the view's edge points (sharp edges and the silhouette
// kept, edges of curved surfaces suppressed), over an image pyramid; similar neighbouring views
// are merged level by level into a view hierarchy (few views at the top of the pyramid, all at
// the bottom). The model is a file, cached by a key of the CAD fingerprint, the camera and the
// pose range, so it is built once per workstation.
//
// Frames: a view's camera_from_object puts the object's reference point (the centre of the mesh's
// axis-aligned bounding box, ShapeModel::reference_object_m) on the optical axis at the view's
// distance, with roll 0; in-plane rotation is applied at search time. Roll 0 is the top view's
// camera frame (x_camera = +x_OCS, y_camera = -y_OCS, looking down -z_OCS) carried to the view's
// position by the shortest rotation, so neighbouring views differ by small in-plane rotations
// only. Model point coordinates are pixels at their pyramid level, relative to the projection of
// the reference point (the principal point of the model camera); level k pixel coordinates are
// level 0 ones divided by 2^k (about the reference point).
//
// Sampling: neighbouring view directions differ by view_step_px / R (R: the object's projected
// radius at the nearest distance, px), so the outline moves by about view_step_px at level 0;
// the pose refinement converges from a few pixels. Distances are sampled coarsely
// (distance_step_px): between two distance samples the search scales the points by
// view.distance_m / distance.
//
// Edges: amplitude = square root of the largest eigenvalue of the 3-channel structure tensor of
// the normal image (Sobel / 4 derivatives: a step between normals n1 and n2 has amplitude
// |n1 - n2|, the silhouette 1), direction = its eigenvector (pointing to the farther side, for the
// silhouette to the background; the search ignores the sign). Faces joined across mesh edges
// below min_face_angle_deg form one smooth patch (a tessellated hole wall, a rounded edge); edges
// with the same patch on both sides are dropped, so only sharp edges and the silhouette remain.
//
// Hierarchy: views[0, leaf count) are the sampled views (hierarchy level 0); then come the merged
// views of level 1, 2, ... up to the top level whose views are `roots`. A merged view is a copy of
// one of its children (pose and points); views hold points from their hierarchy level up (lower
// levels are empty), so a view at level h is compared at pyramid level h and above.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/cad/mesh.h"
#include "engine/camera/camera_model.h"
#include "engine/core/progress.h"
#include "engine/geometry/pose.h"

namespace waymark::detection {

// Where the camera may be, relative to the object (the thesis's pose range of
// create_shape_model_3d). Longitude and latitude of the camera position on a sphere around the
// reference point: latitude 90° is straight above the object's +z; longitude turns about +z.
struct PoseRange {
  double longitude_min_deg = -30.0, longitude_max_deg = 30.0;
  double latitude_min_deg = 60.0, latitude_max_deg = 90.0;
  double distance_min_m = 0.40, distance_max_m = 0.50;
  double roll_min_deg = -180.0, roll_max_deg = 180.0;  // in-plane rotation about the view axis

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// The pose range of the demo workstation (thesis 5.4): the camera 0.42–0.50 m from the part,
// looking down within 30° of the part's +z (latitude 60–90°, any longitude), any rotation about
// its view axis. For other code (map wizard, experiments) to build the demo part's model with.
PoseRange DemoPartPoseRange();

struct ShapeModelOptions {
  PoseRange range;
  int pyramid_levels = 4;            // level 0 full resolution, each level halves
  double min_face_angle_deg = 30.0;  // normal-image edges between faces below this are dropped
  double min_contrast = 0.3;         // amplitude threshold on the normal image (unit normals)
  int min_points_per_level = 12;     // coarser levels with fewer points are not used
  double view_step_px = 8.0;         // neighbouring view directions differ by about this, level 0
  double distance_step_px = 40.0;    // scale step between distance samples at the outline, px
  double merge_similarity = 0.9;     // views this similar are merged one hierarchy level up
  int max_points_per_view = 600;     // edge points kept per view and level (evenly thinned)

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

struct ModelPoint {
  float x = 0.0f, y = 0.0f;    // px at the level, relative to the reference point's projection
  float dx = 1.0f, dy = 0.0f;  // unit edge normal (gradient direction of the normal image)
};

struct ShapeView {
  Pose camera_from_object;  // reference point on the optical axis, roll 0
  double longitude_deg = 0.0, latitude_deg = 0.0, distance_m = 0.0;
  std::vector<std::vector<ModelPoint>> levels;  // points per pyramid level (empty: unused)
  int hierarchy_level = 0;    // 0: leaf views; higher: merged views searched first
  int parent = -1;            // view one hierarchy level up; -1 for roots
  std::vector<int> children;  // views one hierarchy level down
};

struct ShapeModel {
  std::string key;              // ShapeModelKey of what it was built from
  std::string cad_fingerprint;  // cad::MeshFingerprint of the model mesh
  CameraModel camera;           // the model camera (intrinsics; distortion ignored)
  ShapeModelOptions options;
  Eigen::Vector3d reference_object_m = Eigen::Vector3d::Zero();  // look-at point: bbox centre, OCS
  std::vector<ShapeView> views;
  std::vector<int> roots;      // views at the top hierarchy level
  double build_seconds = 0.0;  // how long CreateShapeModel took

  std::size_t PointCount() const;
};

// The cache key: fingerprint, camera parameters and options (incl. the pose range).
std::string ShapeModelKey(const std::string& cad_fingerprint, const CameraModel& camera,
                          const ShapeModelOptions& options);

// Builds the model (parallel over views). Reports progress; throws Cancelled when cancelled.
ShapeModel CreateShapeModel(const cad::Mesh& mesh, const std::string& cad_fingerprint,
                            const CameraModel& camera, const ShapeModelOptions& options,
                            ProgressSink& progress = NullProgress::Instance(),
                            const CancellationToken& cancel = {});

// Binary model files (versioned, checked on read: BadInput for a corrupt or foreign file).
void SaveShapeModel(const ShapeModel& model, const std::filesystem::path& path);
ShapeModel LoadShapeModel(const std::filesystem::path& path);

// Loads the model from cache_dir/<key>.wsm when present, else creates and saves it there.
ShapeModel LoadOrCreateShapeModel(const std::filesystem::path& cache_dir, const cad::Mesh& mesh,
                                  const std::string& cad_fingerprint, const CameraModel& camera,
                                  const ShapeModelOptions& options,
                                  ProgressSink& progress = NullProgress::Instance(),
                                  const CancellationToken& cancel = {});

// The 3-channel normal image of a view (pinhole, no distortion): per pixel the unit surface
// normal in the camera frame, zero where the model is not hit. Used for the edge models and by
// tests.
struct NormalImage {
  int width = 0, height = 0;
  std::vector<Eigen::Vector3f> normals;  // row-major
};
NormalImage RenderNormalImage(const cad::Mesh& mesh, const CameraModel& camera,
                              const Pose& camera_from_object);

}  // namespace waymark::detection
