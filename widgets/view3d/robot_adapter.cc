// SPDX-License-Identifier: GPL-3.0-or-later
// The robot drawn from its link frames: a tube through the link origins and a sphere per joint.
#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkSphereSource.h>
#include <vtkTubeFilter.h>

#include "widgets/view3d/scene_adapters.h"

namespace waymark::widgets::view3d {
namespace {

// Link origins closer than this are one joint (UR wrist frames share origins).
constexpr double kSameOriginM = 1e-3;

}  // namespace

RobotAdapter::RobotAdapter(vtkRenderer* renderer) : SceneAdapter(renderer) {}

void RobotAdapter::Update(const RobotSnapshot& snapshot) {
  RemoveAllProps();
  std::vector<Eigen::Vector3d> origins;
  for (const Pose& world_from_link : snapshot.world_from_link) {
    const Eigen::Vector3d origin = world_from_link.translation();
    if (origins.empty() || (origin - origins.back()).norm() > kSameOriginM) {
      origins.push_back(origin);
    }
  }
  if (origins.empty()) return;

  if (origins.size() >= 2) {
    auto points = vtkSmartPointer<vtkPoints>::New();
    auto line = vtkSmartPointer<vtkCellArray>::New();
    line->InsertNextCell(static_cast<vtkIdType>(origins.size()));
    for (const Eigen::Vector3d& p : origins) {
      line->InsertCellPoint(points->InsertNextPoint(p.x(), p.y(), p.z()));
    }
    auto polyline = vtkSmartPointer<vtkPolyData>::New();
    polyline->SetPoints(points);
    polyline->SetLines(line);
    auto tube = vtkSmartPointer<vtkTubeFilter>::New();
    tube->SetInputData(polyline);
    tube->SetRadius(snapshot.link_radius_m);
    tube->SetNumberOfSides(16);
    tube->CappingOn();
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputConnection(tube->GetOutputPort());
    auto actor = vtkSmartPointer<vtkActor>::New();
    actor->SetMapper(mapper);
    SetSurfaceColor(actor, snapshot.color);
    AddProp(actor);
  }
  const Rgb joint_color{snapshot.color.r * 0.6, snapshot.color.g * 0.6, snapshot.color.b * 0.6};
  for (const Eigen::Vector3d& p : origins) {
    auto sphere = vtkSmartPointer<vtkSphereSource>::New();
    sphere->SetCenter(p.x(), p.y(), p.z());
    sphere->SetRadius(snapshot.link_radius_m * 1.25);
    sphere->SetThetaResolution(16);
    sphere->SetPhiResolution(12);
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputConnection(sphere->GetOutputPort());
    auto actor = vtkSmartPointer<vtkActor>::New();
    actor->SetMapper(mapper);
    SetSurfaceColor(actor, joint_color);
    AddProp(actor);
  }
}

}  // namespace waymark::widgets::view3d
