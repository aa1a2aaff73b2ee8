// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/pages/workstations_page.h"

#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QSplitter>
#include <QVBoxLayout>

#include "widgets/pages/planned_notice.h"
#include "widgets/view3d/view3d_widget.h"

namespace waymark::widgets {

WorkstationsPage::WorkstationsPage(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("workstationsPage"));
  auto* side = new QWidget(this);
  auto* side_layout = new QVBoxLayout(side);
  side_layout->setContentsMargins(0, 0, 0, 0);
  auto* list_title = new QLabel(tr("Workstations"), side);
  list_ = new QListWidget(side);
  list_->setObjectName(QStringLiteral("workstationList"));
  details_ = new QLabel(side);
  details_->setObjectName(QStringLiteral("workstationLabel"));
  details_->setWordWrap(true);
  details_->setAlignment(Qt::AlignTop | Qt::AlignLeft);
  side_layout->addWidget(list_title);
  side_layout->addWidget(list_, 1);
  side_layout->addWidget(details_, 2);
  side_layout->addWidget(MakePlannedNotice(
      tr("Coming with the store"),
      tr("Adding workstations, editing their CAD part and marker layout, and choosing which one "
         "the robot is docked at will appear here once workstations are stored in the database."),
      side));

  auto* view_box = new QWidget(this);
  auto* view_layout = new QVBoxLayout(view_box);
  view_layout->setContentsMargins(0, 0, 0, 0);
  cell_view_ = new view3d::View3dWidget(view_box);
  cell_view_->setObjectName(QStringLiteral("workstationCellView"));
  auto* reset = new QPushButton(tr("Reset view"), view_box);
  reset->setObjectName(QStringLiteral("resetViewButton"));
  connect(reset, &QPushButton::clicked, cell_view_, &view3d::View3dWidget::resetView);
  auto* hint = new QLabel(
      tr("Drag to orbit, Shift+drag or middle button to pan, wheel or right button to zoom."),
      view_box);
  auto* bar = new QHBoxLayout;
  bar->addWidget(hint, 1);
  bar->addWidget(reset);
  view_layout->addWidget(cell_view_, 1);
  view_layout->addLayout(bar);

  auto* splitter = new QSplitter(this);
  splitter->addWidget(side);
  splitter->addWidget(view_box);
  splitter->setStretchFactor(0, 1);
  splitter->setStretchFactor(1, 3);
  auto* layout = new QHBoxLayout(this);
  layout->addWidget(splitter);
}

void WorkstationsPage::setWorkstation(const QString& name, const QString& details) {
  list_->clear();
  list_->addItem(name);
  list_->setCurrentRow(0);
  details_->setText(details);
}

}  // namespace waymark::widgets
