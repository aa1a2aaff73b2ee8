// SPDX-License-Identifier: GPL-3.0-or-later
// The normal image of SBM (thesis 4.3.1, Figure 43): a z-buffer rasteriser of the CAD mesh through
// the pinhole intrinsics, per pixel the unit normal of the nearest face in the camera frame.
#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/core/errors.h"
#include "engine/detection/normal_image_impl.h"
#include "engine/detection/shape_model.h"

namespace waymark::detection {
namespace internal {

std::vector<Eigen::Vector3d> FaceNormals(const cad::Mesh& mesh) {
  const auto& v = mesh.vertices();
  std::vector<Eigen::Vector3d> normals;
  normals.reserve(mesh.triangles().size());
  for (const cad::Triangle& t : mesh.triangles()) {
    const Eigen::Vector3d n = (v[t.b] - v[t.a]).cross(v[t.c] - v[t.a]);
    const double norm = n.norm();
    normals.push_back(norm > 0.0 ? Eigen::Vector3d(n / norm) : Eigen::Vector3d::Zero());
  }
  return normals;
}

std::vector<Eigen::Vector3f> CameraFacingNormals(const cad::Mesh& mesh,
                                                 const std::vector<Eigen::Vector3d>& face_normals,
                                                 const Pose& camera_from_object) {
  const Eigen::Matrix3d rotation = camera_from_object.rotation();
  const auto& v = mesh.vertices();
  std::vector<Eigen::Vector3f> normals(face_normals.size());
  for (std::size_t i = 0; i < face_normals.size(); ++i) {
    Eigen::Vector3d n = rotation * face_normals[i];
    const Eigen::Vector3d a = camera_from_object * v[mesh.triangles()[i].a];
    if (n.dot(a) > 0.0) n = -n;  // seen from behind: the visible side faces the camera
    normals[i] = n.cast<float>();
  }
  return normals;
}

void RasterizeFaces(const cad::Mesh& mesh, const Pose& camera_from_object, const Pinhole& camera,
                    bool cull_back_faces, FaceBuffer* buffer) {
  const int width = camera.width;
  const int height = camera.height;
  buffer->width = width;
  buffer->height = height;
  buffer->face.resize(static_cast<std::size_t>(width) * height);  // valid where 1/z > 0
  buffer->inverse_depth.assign(static_cast<std::size_t>(width) * height, 0.0f);

  // Vertices in the camera frame and their pixels.
  const auto& vertices = mesh.vertices();
  std::vector<Eigen::Vector3d> screen(vertices.size());  // (u, v, 1/z); z <= 0: 1/z = 0
  std::vector<Eigen::Vector3d> in_camera(cull_back_faces ? vertices.size() : 0);
  constexpr double kMinDepth = 1e-6;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const Eigen::Vector3d p = camera_from_object * vertices[i];
    if (cull_back_faces) in_camera[i] = p;
    if (p.z() <= kMinDepth) {
      screen[i] = Eigen::Vector3d(0.0, 0.0, 0.0);
      continue;
    }
    const double x = p.x() / p.z();
    const double y = p.y() / p.z();
    screen[i] = Eigen::Vector3d(camera.fx * x + camera.skew * y + camera.cx,
                                camera.fy * y + camera.cy, 1.0 / p.z());
  }

  const auto& triangles = mesh.triangles();
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3d& p0 = screen[triangles[t].a];
    const Eigen::Vector3d& p1 = screen[triangles[t].b];
    const Eigen::Vector3d& p2 = screen[triangles[t].c];
    // Faces reaching behind the camera are not drawn (views keep the object well in front).
    if (p0.z() <= 0.0 || p1.z() <= 0.0 || p2.z() <= 0.0) continue;
    if (cull_back_faces) {
      const Eigen::Vector3d& a = in_camera[triangles[t].a];
      if ((in_camera[triangles[t].b] - a).cross(in_camera[triangles[t].c] - a).dot(a) >= 0.0)
        continue;
    }
    const double area =
        (p1.x() - p0.x()) * (p2.y() - p0.y()) - (p2.x() - p0.x()) * (p1.y() - p0.y());
    if (!(std::abs(area) > 1e-12)) continue;
    const double min_y = std::min({p0.y(), p1.y(), p2.y()});
    const double max_y = std::max({p0.y(), p1.y(), p2.y()});
    const double min_x = std::min({p0.x(), p1.x(), p2.x()});
    const double max_x = std::max({p0.x(), p1.x(), p2.x()});
    const int y_begin = std::max(0, static_cast<int>(std::ceil(min_y)));
    const int y_end = std::min(height - 1, static_cast<int>(std::floor(max_y)));
    const int x_lo = std::max(0, static_cast<int>(std::ceil(min_x)));
    const int x_hi = std::min(width - 1, static_cast<int>(std::floor(max_x)));
    if (y_begin > y_end || x_lo > x_hi) continue;

    // Edge functions w_i(x, y) = a_i x + b_i y + c_i, >= 0 inside (normalised by the area, so
    // they are the barycentric coordinates); 1/z is affine in (x, y).
    const Eigen::Vector3d* p[3] = {&p0, &p1, &p2};
    double ea[3], eb[3], ec[3];
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d& a = *p[(i + 1) % 3];
      const Eigen::Vector3d& b = *p[(i + 2) % 3];
      ea[i] = (a.y() - b.y()) / area;
      eb[i] = (b.x() - a.x()) / area;
      ec[i] = (a.x() * b.y() - b.x() * a.y()) / area;
    }
    const double za = ea[0] * p0.z() + ea[1] * p1.z() + ea[2] * p2.z();
    const double zb = eb[0] * p0.z() + eb[1] * p1.z() + eb[2] * p2.z();
    const double zc = ec[0] * p0.z() + ec[1] * p1.z() + ec[2] * p2.z();
    // A small tolerance closes cracks between faces sharing an edge (the z-test settles overlap).
    constexpr double kTolerance = 1e-9;
    for (int y = y_begin; y <= y_end; ++y) {
      double lo = x_lo;
      double hi = x_hi;
      bool empty = false;
      for (int i = 0; i < 3; ++i) {
        const double rest = eb[i] * y + ec[i] + kTolerance;  // a_i x + rest >= 0
        if (ea[i] > 0.0) {
          lo = std::max(lo, -rest / ea[i]);
        } else if (ea[i] < 0.0) {
          hi = std::min(hi, -rest / ea[i]);
        } else if (rest < 0.0) {
          empty = true;
        }
      }
      if (empty) continue;
      const int x_begin = static_cast<int>(std::ceil(lo - 1e-9));
      const int x_end = static_cast<int>(std::floor(hi + 1e-9));
      const std::size_t row = static_cast<std::size_t>(y) * width;
      for (int x = std::max(x_begin, x_lo); x <= std::min(x_end, x_hi); ++x) {
        const float inverse_depth = static_cast<float>(za * x + zb * y + zc);
        float& stored = buffer->inverse_depth[row + x];
        if (inverse_depth > stored) {
          stored = inverse_depth;
          buffer->face[row + x] = static_cast<std::int32_t>(t);
        }
      }
    }
  }
}

}  // namespace internal

NormalImage RenderNormalImage(const cad::Mesh& mesh, const CameraModel& camera,
                              const Pose& camera_from_object) {
  Require(camera.width() > 0 && camera.height() > 0, "RenderNormalImage: camera has no size");
  const Intrinsics& k = camera.intrinsics();
  const internal::Pinhole pinhole{k.fx, k.fy, k.cx, k.cy, k.skew, camera.width(), camera.height()};
  internal::FaceBuffer buffer;
  internal::RasterizeFaces(mesh, camera_from_object, pinhole, /*cull_back_faces=*/false, &buffer);
  const std::vector<Eigen::Vector3f> normals =
      internal::CameraFacingNormals(mesh, internal::FaceNormals(mesh), camera_from_object);
  NormalImage image;
  image.width = camera.width();
  image.height = camera.height();
  image.normals.resize(buffer.face.size(), Eigen::Vector3f::Zero());
  for (std::size_t i = 0; i < buffer.face.size(); ++i) {
    const int face = buffer.FaceAt(i);
    if (face >= 0) image.normals[i] = normals[face];
  }
  return image;
}

}  // namespace waymark::detection
