// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/detection (implementation detail of shape_model.cc and normal_image.cc; no other module
// includes it): the z-buffer rasteriser behind RenderNormalImage and the shape model's views.
// It renders a mesh through a pinhole (no distortion) into a face-index and inverse-depth buffer
// of a region of interest; normals are looked up per face afterwards.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "engine/cad/mesh.h"
#include "engine/geometry/pose.h"

namespace waymark::detection::internal {

// A pinhole camera over a pixel grid of width x height (pixel centres at integer coordinates).
struct Pinhole {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0, skew = 0.0;
  int width = 0, height = 0;
};

// Per pixel: the nearest face and its inverse depth 1/z; background where the inverse depth is 0
// (the face entry is then stale: read it through FaceAt).
struct FaceBuffer {
  int width = 0, height = 0;
  std::vector<std::int32_t> face;
  std::vector<float> inverse_depth;

  int FaceAt(std::size_t index) const { return inverse_depth[index] > 0.0f ? face[index] : -1; }
};

// Unit face normals of the mesh in its own frame (zero for degenerate triangles).
std::vector<Eigen::Vector3d> FaceNormals(const cad::Mesh& mesh);

// Rasterises the triangles at the pixel centres; scanline spans are exact, so large thin faces
// cost only the pixels they cover. cull_back_faces skips faces whose winding turns away from the
// camera: only for closed, outward-wound meshes seen from outside (IsClosedOutward), where they
// are hidden anyway; otherwise every face is drawn, whatever its winding.
void RasterizeFaces(const cad::Mesh& mesh, const Pose& camera_from_object, const Pinhole& camera,
                    bool cull_back_faces, FaceBuffer* buffer);

// The face normals in the camera frame, each turned to face the camera (a mis-wound face still
// shows its visible side). face_normals from FaceNormals.
std::vector<Eigen::Vector3f> CameraFacingNormals(const cad::Mesh& mesh,
                                                 const std::vector<Eigen::Vector3d>& face_normals,
                                                 const Pose& camera_from_object);

}  // namespace waymark::detection::internal
