// SPDX-License-Identifier: GPL-3.0-or-later
// The workstation table: a box below z = 0 of the table frame.
#include <vtkActor.h>
#include <vtkCubeSource.h>
#include <vtkPolyDataMapper.h>

#include "widgets/view3d/scene_adapters.h"

namespace waymark::widgets::view3d {

TableAdapter::TableAdapter(vtkRenderer* renderer) : SceneAdapter(renderer) {
  box_ = vtkSmartPointer<vtkCubeSource>::New();
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputConnection(box_->GetOutputPort());
  actor_ = vtkSmartPointer<vtkActor>::New();
  actor_->SetMapper(mapper);
  actor_->SetVisibility(0);
}

void TableAdapter::Update(const WorkstationSnapshot& snapshot) {
  if (PropCount() == 0) AddProp(actor_);
  box_->SetXLength(snapshot.length_m);
  box_->SetYLength(snapshot.width_m);
  box_->SetZLength(snapshot.height_m);
  box_->SetCenter(0.0, 0.0, -0.5 * snapshot.height_m);
  actor_->SetUserMatrix(ToVtkMatrix(snapshot.world_from_table));
  SetSurfaceColor(actor_, snapshot.color);
}

}  // namespace waymark::widgets::view3d
