// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// view3d internal: the base of the scene adapters. An adapter owns the VTK props of one kind of
// scene data (table, robot, frustums, markers, part, TCP path, frames), adds them to a renderer
// and rebuilds or moves them when it receives a new snapshot. Only view3d/*.cc include this.

#include <vtkMatrix4x4.h>
#include <vtkProp.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>

#include <vector>

#include "engine/geometry/pose.h"
#include "widgets/view3d/scene_snapshots.h"

class vtkActor;

namespace waymark::widgets::view3d {

class SceneAdapter {
 public:
  explicit SceneAdapter(vtkRenderer* renderer) : renderer_(renderer) {}
  virtual ~SceneAdapter();
  SceneAdapter(const SceneAdapter&) = delete;
  SceneAdapter& operator=(const SceneAdapter&) = delete;

  void SetVisible(bool visible);
  bool IsVisible() const { return visible_; }
  // Number of props this adapter currently has in the renderer (for tests).
  int PropCount() const { return static_cast<int>(props_.size()); }

 protected:
  void AddProp(vtkProp* prop);
  void RemoveAllProps();

 private:
  vtkRenderer* renderer_;
  std::vector<vtkSmartPointer<vtkProp>> props_;
  bool visible_ = true;
};

// World-from-local 4x4 matrix of a pose (metres).
vtkSmartPointer<vtkMatrix4x4> ToVtkMatrix(const Pose& world_from_local);
// Plain surface colour without specular highlights (keeps colours recognisable).
void SetSurfaceColor(vtkActor* actor, const Rgb& color);

}  // namespace waymark::widgets::view3d
