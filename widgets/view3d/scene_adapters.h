// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// view3d internal: one adapter per kind of scene data. Each owns its VTK actors and updates them
// from a snapshot (scene_snapshots.h); Update() with an empty snapshot hides that kind of data.
// Poses only move actors (user matrix); geometry is rebuilt only when its shape changes.

#include <vtkSmartPointer.h>

#include "widgets/view3d/scene_adapter.h"

class vtkActor;
class vtkCubeSource;
class vtkPolyData;

namespace waymark::widgets::view3d {

class TableAdapter : public SceneAdapter {
 public:
  explicit TableAdapter(vtkRenderer* renderer);
  void Update(const WorkstationSnapshot& snapshot);

 private:
  vtkSmartPointer<vtkCubeSource> box_;
  vtkSmartPointer<vtkActor> actor_;
};

class RobotAdapter : public SceneAdapter {
 public:
  explicit RobotAdapter(vtkRenderer* renderer);
  void Update(const RobotSnapshot& snapshot);
};

class FrustumAdapter : public SceneAdapter {
 public:
  explicit FrustumAdapter(vtkRenderer* renderer);
  void Update(const CameraFrustumsSnapshot& snapshot);
};

class MarkerAdapter : public SceneAdapter {
 public:
  explicit MarkerAdapter(vtkRenderer* renderer);
  void Update(const MarkersSnapshot& snapshot);
};

class PartAdapter : public SceneAdapter {
 public:
  explicit PartAdapter(vtkRenderer* renderer);
  void Update(const PartSnapshot& snapshot);

 private:
  vtkSmartPointer<vtkActor> actor_;
  std::vector<Eigen::Vector3d> vertices_in_object_;  // the mesh actor_ shows
  std::vector<std::array<int, 3>> triangles_;
};

class TcpPathAdapter : public SceneAdapter {
 public:
  explicit TcpPathAdapter(vtkRenderer* renderer);
  void Update(const TcpPathSnapshot& snapshot);
};

class FramesAdapter : public SceneAdapter {
 public:
  explicit FramesAdapter(vtkRenderer* renderer);
  void Update(const FramesSnapshot& snapshot);
};

}  // namespace waymark::widgets::view3d
