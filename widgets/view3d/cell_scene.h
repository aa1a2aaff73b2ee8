// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// CellScene: the content of a 3D cell view, one scene adapter per kind of data (table, robot,
// camera frustums, markers, CAD part, TCP path, frames). Pages hand it snapshots; it updates the
// adapters' actors and tells its view that a render is due. VTK stays behind the pimpl.

#include <functional>
#include <memory>

#include "widgets/view3d/scene_snapshots.h"

class vtkRenderer;

namespace waymark::widgets::view3d {

class CellScene {
 public:
  // `changed` is called after every update (the view batches it into one render).
  CellScene(vtkRenderer* renderer, std::function<void()> changed);
  ~CellScene();
  CellScene(const CellScene&) = delete;
  CellScene& operator=(const CellScene&) = delete;

  void SetWorkstation(const WorkstationSnapshot& snapshot);
  void SetRobot(const RobotSnapshot& snapshot);
  void SetCameras(const CameraFrustumsSnapshot& snapshot);
  void SetMarkers(const MarkersSnapshot& snapshot);
  void SetPart(const PartSnapshot& snapshot);
  void SetTcpPath(const TcpPathSnapshot& snapshot);
  void SetFrames(const FramesSnapshot& snapshot);
  void SetCell(const CellSnapshot& snapshot);

  // Number of VTK props each kind currently shows (for tests and diagnostics).
  struct PropCounts {
    int table = 0;
    int robot = 0;
    int cameras = 0;
    int markers = 0;
    int part = 0;
    int tcp_path = 0;
    int frames = 0;
  };
  PropCounts Counts() const;

 private:
  struct Adapters;
  std::unique_ptr<Adapters> adapters_;
  std::function<void()> changed_;
};

}  // namespace waymark::widgets::view3d
