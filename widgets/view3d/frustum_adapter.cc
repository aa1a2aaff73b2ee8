// SPDX-License-Identifier: GPL-3.0-or-later
// Camera frustums: the viewing pyramid of each camera from its pinhole parameters, drawn as
// lines from the projection centre to the image corners at depth far_m.
#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>

#include "widgets/view3d/scene_adapters.h"

namespace waymark::widgets::view3d {

FrustumAdapter::FrustumAdapter(vtkRenderer* renderer) : SceneAdapter(renderer) {}

void FrustumAdapter::Update(const CameraFrustumsSnapshot& snapshot) {
  RemoveAllProps();
  for (const CameraFrustum& camera : snapshot.cameras) {
    auto points = vtkSmartPointer<vtkPoints>::New();
    points->InsertNextPoint(0.0, 0.0, 0.0);
    // Outer edges of the corner pixels (pixel centres at integer coordinates, camera_model.h).
    const double us[4] = {-0.5, camera.width_px - 0.5, camera.width_px - 0.5, -0.5};
    const double vs[4] = {-0.5, -0.5, camera.height_px - 0.5, camera.height_px - 0.5};
    for (int i = 0; i < 4; ++i) {
      const double x = (us[i] - camera.cx_px) / camera.fx_px * camera.far_m;
      const double y = (vs[i] - camera.cy_px) / camera.fy_px * camera.far_m;
      points->InsertNextPoint(x, y, camera.far_m);
    }
    // A short tick along -y at the top edge shows which way is "up" in the image.
    const double top_mid_y = (-0.5 - camera.cy_px) / camera.fy_px * camera.far_m;
    points->InsertNextPoint(0.0, top_mid_y * 1.15, camera.far_m);
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    for (vtkIdType corner = 1; corner <= 4; ++corner) {
      const vtkIdType ray[2] = {0, corner};
      lines->InsertNextCell(2, ray);
    }
    const vtkIdType rim[5] = {1, 2, 3, 4, 1};
    lines->InsertNextCell(5, rim);
    const vtkIdType up_tick[3] = {1, 5, 2};
    lines->InsertNextCell(3, up_tick);
    auto frustum = vtkSmartPointer<vtkPolyData>::New();
    frustum->SetPoints(points);
    frustum->SetLines(lines);
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputData(frustum);
    auto actor = vtkSmartPointer<vtkActor>::New();
    actor->SetMapper(mapper);
    actor->GetProperty()->SetColor(camera.color.r, camera.color.g, camera.color.b);
    actor->GetProperty()->SetLineWidth(1.5);
    actor->GetProperty()->LightingOff();
    actor->SetUserMatrix(ToVtkMatrix(camera.world_from_camera));
    AddProp(actor);
  }
}

}  // namespace waymark::widgets::view3d
