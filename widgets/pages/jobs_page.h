// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// JobsPage (operator): pick/place jobs between workstations, watched in the live camera view and
// the 3D view of the cell. Starting and stopping jobs arrives with the servoing job sessions;
// until then the page shows the live views and says what will be controlled here.

#include <QWidget>

namespace waymark::widgets {

class LiveFrameSource;
class StereoCameraView;
namespace view3d {
class View3dWidget;
}

class JobsPage : public QWidget {
  Q_OBJECT

 public:
  explicit JobsPage(QWidget* parent = nullptr);
  void setFrameSource(LiveFrameSource* source);
  StereoCameraView* cameraView() const { return camera_view_; }
  view3d::View3dWidget* cellView() const { return cell_view_; }

 private:
  StereoCameraView* camera_view_ = nullptr;
  view3d::View3dWidget* cell_view_ = nullptr;
};

}  // namespace waymark::widgets
