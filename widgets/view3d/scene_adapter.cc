// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/view3d/scene_adapter.h"

#include <vtkActor.h>
#include <vtkProperty.h>

namespace waymark::widgets::view3d {

SceneAdapter::~SceneAdapter() { RemoveAllProps(); }

void SceneAdapter::SetVisible(bool visible) {
  visible_ = visible;
  for (const auto& prop : props_) prop->SetVisibility(visible ? 1 : 0);
}

void SceneAdapter::AddProp(vtkProp* prop) {
  prop->SetVisibility(visible_ ? 1 : 0);
  props_.emplace_back(prop);
  renderer_->AddViewProp(prop);
}

void SceneAdapter::RemoveAllProps() {
  for (const auto& prop : props_) renderer_->RemoveViewProp(prop);
  props_.clear();
}

vtkSmartPointer<vtkMatrix4x4> ToVtkMatrix(const Pose& world_from_local) {
  auto matrix = vtkSmartPointer<vtkMatrix4x4>::New();
  const Eigen::Matrix4d m = world_from_local.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) matrix->SetElement(r, c, m(r, c));
  }
  return matrix;
}

void SetSurfaceColor(vtkActor* actor, const Rgb& color) {
  vtkProperty* property = actor->GetProperty();
  property->SetColor(color.r, color.g, color.b);
  property->SetSpecular(0.0);
  property->SetAmbient(0.25);
  property->SetDiffuse(0.75);
}

}  // namespace waymark::widgets::view3d
