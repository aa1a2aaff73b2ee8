// SPDX-License-Identifier: GPL-3.0-or-later
// The TCP path: a polyline through the tool centre point's positions.
#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>

#include "widgets/view3d/scene_adapters.h"

namespace waymark::widgets::view3d {

TcpPathAdapter::TcpPathAdapter(vtkRenderer* renderer) : SceneAdapter(renderer) {}

void TcpPathAdapter::Update(const TcpPathSnapshot& snapshot) {
  RemoveAllProps();
  if (snapshot.points_in_world.size() < 2) return;
  auto points = vtkSmartPointer<vtkPoints>::New();
  auto line = vtkSmartPointer<vtkCellArray>::New();
  line->InsertNextCell(static_cast<vtkIdType>(snapshot.points_in_world.size()));
  for (const Eigen::Vector3d& p : snapshot.points_in_world) {
    line->InsertCellPoint(points->InsertNextPoint(p.x(), p.y(), p.z()));
  }
  auto path = vtkSmartPointer<vtkPolyData>::New();
  path->SetPoints(points);
  path->SetLines(line);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(path);
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(snapshot.color.r, snapshot.color.g, snapshot.color.b);
  actor->GetProperty()->SetLineWidth(static_cast<float>(snapshot.line_width_px));
  actor->GetProperty()->LightingOff();
  AddProp(actor);
}

}  // namespace waymark::widgets::view3d
