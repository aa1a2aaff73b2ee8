// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/pages/jobs_page.h"

#include <QSplitter>
#include <QVBoxLayout>

#include "widgets/camera_view/stereo_camera_view.h"
#include "widgets/pages/planned_notice.h"
#include "widgets/view3d/view3d_widget.h"

namespace waymark::widgets {

JobsPage::JobsPage(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("jobsPage"));
  camera_view_ = new StereoCameraView(this);
  camera_view_->setObjectName(QStringLiteral("jobsCameraView"));
  cell_view_ = new view3d::View3dWidget(this);
  cell_view_->setObjectName(QStringLiteral("jobsCellView"));
  auto* splitter = new QSplitter(Qt::Vertical, this);
  splitter->addWidget(camera_view_);
  splitter->addWidget(cell_view_);
  splitter->setStretchFactor(0, 1);
  splitter->setStretchFactor(1, 1);
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(MakePlannedNotice(
      tr("Pick/place jobs — coming with the servoing jobs"),
      tr("Here the operator will start a pick/place job between two workstations, follow each "
         "support point and the final grip in the live images and in the 3D view, and stop the "
         "robot at any time. Until then the page shows the live camera pair and the cell."),
      this));
  layout->addWidget(splitter, 1);
}

void JobsPage::setFrameSource(LiveFrameSource* source) { camera_view_->setSource(source); }

}  // namespace waymark::widgets
