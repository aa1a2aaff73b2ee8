// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/view3d/cell_scene.h"

#include <utility>

#include "widgets/view3d/scene_adapters.h"

namespace waymark::widgets::view3d {

struct CellScene::Adapters {
  explicit Adapters(vtkRenderer* renderer)
      : table(renderer),
        robot(renderer),
        cameras(renderer),
        markers(renderer),
        part(renderer),
        tcp_path(renderer),
        frames(renderer) {}
  TableAdapter table;
  RobotAdapter robot;
  FrustumAdapter cameras;
  MarkerAdapter markers;
  PartAdapter part;
  TcpPathAdapter tcp_path;
  FramesAdapter frames;
};

CellScene::CellScene(vtkRenderer* renderer, std::function<void()> changed)
    : adapters_(std::make_unique<Adapters>(renderer)), changed_(std::move(changed)) {}

CellScene::~CellScene() = default;

void CellScene::SetWorkstation(const WorkstationSnapshot& snapshot) {
  adapters_->table.Update(snapshot);
  changed_();
}

void CellScene::SetRobot(const RobotSnapshot& snapshot) {
  adapters_->robot.Update(snapshot);
  changed_();
}

void CellScene::SetCameras(const CameraFrustumsSnapshot& snapshot) {
  adapters_->cameras.Update(snapshot);
  changed_();
}

void CellScene::SetMarkers(const MarkersSnapshot& snapshot) {
  adapters_->markers.Update(snapshot);
  changed_();
}

void CellScene::SetPart(const PartSnapshot& snapshot) {
  adapters_->part.Update(snapshot);
  changed_();
}

void CellScene::SetTcpPath(const TcpPathSnapshot& snapshot) {
  adapters_->tcp_path.Update(snapshot);
  changed_();
}

void CellScene::SetFrames(const FramesSnapshot& snapshot) {
  adapters_->frames.Update(snapshot);
  changed_();
}

void CellScene::SetCell(const CellSnapshot& snapshot) {
  adapters_->table.Update(snapshot.workstation);
  adapters_->robot.Update(snapshot.robot);
  adapters_->cameras.Update(snapshot.cameras);
  adapters_->markers.Update(snapshot.markers);
  adapters_->part.Update(snapshot.part);
  adapters_->tcp_path.Update(snapshot.tcp_path);
  adapters_->frames.Update(snapshot.frames);
  changed_();
}

CellScene::PropCounts CellScene::Counts() const {
  PropCounts counts;
  counts.table = adapters_->table.PropCount();
  counts.robot = adapters_->robot.PropCount();
  counts.cameras = adapters_->cameras.PropCount();
  counts.markers = adapters_->markers.PropCount();
  counts.part = adapters_->part.PropCount();
  counts.tcp_path = adapters_->tcp_path.PropCount();
  counts.frames = adapters_->frames.PropCount();
  return counts;
}

}  // namespace waymark::widgets::view3d
