// SPDX-License-Identifier: GPL-3.0-or-later
// The CAD part: a triangle mesh with flat-shaded faces at the part's pose.
#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>

#include "engine/core/errors.h"
#include "widgets/view3d/scene_adapters.h"

namespace waymark::widgets::view3d {

PartAdapter::PartAdapter(vtkRenderer* renderer) : SceneAdapter(renderer) {}

void PartAdapter::Update(const PartSnapshot& snapshot) {
  const int vertex_count = static_cast<int>(snapshot.vertices_in_object.size());
  for (const auto& triangle : snapshot.triangles) {
    for (int index : triangle) {
      Require(index >= 0 && index < vertex_count,
              "PartSnapshot.triangles: vertex index out of range [0, vertices_in_object.size())");
    }
  }
  if (snapshot.triangles.empty()) {
    RemoveAllProps();
    actor_ = nullptr;
    vertices_in_object_.clear();
    triangles_.clear();
    return;
  }
  // A pose change only moves the actor; new geometry rebuilds it.
  const bool same_mesh = actor_ != nullptr && vertices_in_object_ == snapshot.vertices_in_object &&
                         triangles_ == snapshot.triangles;
  if (!same_mesh) {
    RemoveAllProps();
    auto points = vtkSmartPointer<vtkPoints>::New();
    points->SetDataTypeToDouble();
    for (const Eigen::Vector3d& v : snapshot.vertices_in_object) {
      points->InsertNextPoint(v.x(), v.y(), v.z());
    }
    auto polys = vtkSmartPointer<vtkCellArray>::New();
    for (const auto& triangle : snapshot.triangles) {
      const vtkIdType ids[3] = {triangle[0], triangle[1], triangle[2]};
      polys->InsertNextCell(3, ids);
    }
    auto mesh = vtkSmartPointer<vtkPolyData>::New();
    mesh->SetPoints(points);
    mesh->SetPolys(polys);
    auto normals = vtkSmartPointer<vtkPolyDataNormals>::New();
    normals->SetInputData(mesh);
    normals->SetFeatureAngle(30.0);
    normals->SplittingOn();
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputConnection(normals->GetOutputPort());
    actor_ = vtkSmartPointer<vtkActor>::New();
    actor_->SetMapper(mapper);
    AddProp(actor_);
    vertices_in_object_ = snapshot.vertices_in_object;
    triangles_ = snapshot.triangles;
  }
  SetSurfaceColor(actor_, snapshot.color);
  actor_->SetUserMatrix(ToVtkMatrix(snapshot.world_from_object));
}

}  // namespace waymark::widgets::view3d
