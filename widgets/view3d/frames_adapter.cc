// SPDX-License-Identifier: GPL-3.0-or-later
// Coordinate frames: x/y/z axes in red/green/blue, labelled at the tip of the x axis.
#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCoordinate.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include "widgets/view3d/scene_adapters.h"

namespace waymark::widgets::view3d {
namespace {

constexpr double kLabelLiftM = 0.02;  // label height above its frame's origin (world z), m

}  // namespace

FramesAdapter::FramesAdapter(vtkRenderer* renderer) : SceneAdapter(renderer) {}

void FramesAdapter::Update(const FramesSnapshot& snapshot) {
  RemoveAllProps();
  for (const LabelledFrame& frame : snapshot.frames) {
    const double l = frame.axis_length_m;
    auto points = vtkSmartPointer<vtkPoints>::New();
    points->InsertNextPoint(0.0, 0.0, 0.0);
    points->InsertNextPoint(l, 0.0, 0.0);
    points->InsertNextPoint(0.0, l, 0.0);
    points->InsertNextPoint(0.0, 0.0, l);
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
    colors->SetNumberOfComponents(3);
    const unsigned char rgb[3][3] = {{230, 40, 40}, {40, 200, 40}, {50, 90, 240}};
    for (vtkIdType axis = 0; axis < 3; ++axis) {
      const vtkIdType ids[2] = {0, axis + 1};
      lines->InsertNextCell(2, ids);
      colors->InsertNextTypedTuple(rgb[axis]);
    }
    auto axes = vtkSmartPointer<vtkPolyData>::New();
    axes->SetPoints(points);
    axes->SetLines(lines);
    axes->GetCellData()->SetScalars(colors);
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputData(axes);
    mapper->SetScalarModeToUseCellData();
    auto actor = vtkSmartPointer<vtkActor>::New();
    actor->SetMapper(mapper);
    actor->GetProperty()->SetLineWidth(3.0F);
    actor->GetProperty()->LightingOff();
    actor->SetUserMatrix(ToVtkMatrix(frame.world_from_frame));
    AddProp(actor);
    if (!frame.label.empty()) {
      // A 2D text anchored at a world point: its texture is made once and it is drawn on top,
      // so no part hides it (a 3D billboard text cost ~12 ms per frame on llvmpipe).
      auto label = vtkSmartPointer<vtkTextActor>::New();
      label->SetInput(frame.label.c_str());
      // At the tip of the x axis: frames that share an origin region keep apart labels.
      const Eigen::Vector3d origin = frame.world_from_frame * Eigen::Vector3d(l, 0.0, 0.0) +
                                     Eigen::Vector3d(0.0, 0.0, kLabelLiftM);
      label->GetPositionCoordinate()->SetCoordinateSystemToWorld();
      label->GetPositionCoordinate()->SetValue(origin.x(), origin.y(), origin.z());
      label->GetTextProperty()->SetFontSize(14);
      label->GetTextProperty()->SetColor(0.95, 0.95, 0.95);
      label->GetTextProperty()->SetJustificationToLeft();
      AddProp(label);
    }
  }
}

}  // namespace waymark::widgets::view3d
