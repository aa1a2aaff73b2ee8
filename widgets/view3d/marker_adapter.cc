// SPDX-License-Identifier: GPL-3.0-or-later
// Markers: textured squares in their frame's x-y plane, with the marker's grey pattern.
#include <vtkActor.h>
#include <vtkImageData.h>
#include <vtkPlaneSource.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkTexture.h>

#include <cstring>

#include "widgets/view3d/scene_adapters.h"

namespace waymark::widgets::view3d {
namespace {

// VTK images start at the bottom row; Image8 starts at the top row.
vtkSmartPointer<vtkImageData> ToVtkImage(const Image8& pattern) {
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(pattern.width, pattern.height, 1);
  image->AllocateScalars(VTK_UNSIGNED_CHAR, 1);
  auto* out = static_cast<unsigned char*>(image->GetScalarPointer());
  for (int row = 0; row < pattern.height; ++row) {
    const std::uint8_t* src = &pattern.pixels[static_cast<std::size_t>(row) * pattern.width];
    std::memcpy(out + static_cast<std::size_t>(pattern.height - 1 - row) * pattern.width, src,
                static_cast<std::size_t>(pattern.width));
  }
  return image;
}

}  // namespace

MarkerAdapter::MarkerAdapter(vtkRenderer* renderer) : SceneAdapter(renderer) {}

void MarkerAdapter::Update(const MarkersSnapshot& snapshot) {
  RemoveAllProps();
  for (const MarkerQuad& marker : snapshot.markers) {
    const double h = 0.5 * marker.size_m;
    auto plane = vtkSmartPointer<vtkPlaneSource>::New();
    plane->SetOrigin(-h, -h, 0.0);
    plane->SetPoint1(h, -h, 0.0);
    plane->SetPoint2(-h, h, 0.0);
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputConnection(plane->GetOutputPort());
    auto actor = vtkSmartPointer<vtkActor>::New();
    actor->SetMapper(mapper);
    actor->GetProperty()->SetColor(1.0, 1.0, 1.0);
    // The pattern is printed paper: show it unshaded so it reads like the camera sees it.
    actor->GetProperty()->LightingOff();
    if (!marker.pattern.empty() &&
        marker.pattern.pixels.size() ==
            static_cast<std::size_t>(marker.pattern.width) * marker.pattern.height) {
      auto texture = vtkSmartPointer<vtkTexture>::New();
      texture->SetInputData(ToVtkImage(marker.pattern));
      texture->InterpolateOff();
      actor->SetTexture(texture);
    }
    actor->SetUserMatrix(ToVtkMatrix(marker.world_from_marker));
    AddProp(actor);
  }
}

}  // namespace waymark::widgets::view3d
