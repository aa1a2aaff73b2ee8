// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// WorkstationsPage (technician, reviewer): the workstations known to this installation with the
// selected one's description and a 3D view of its cell. Today it lists the simulated demo
// workstation only; creating and editing workstations arrives with the store.

#include <QString>
#include <QWidget>

class QLabel;
class QListWidget;

namespace waymark::widgets {
namespace view3d {
class View3dWidget;
}

class WorkstationsPage : public QWidget {
  Q_OBJECT

 public:
  explicit WorkstationsPage(QWidget* parent = nullptr);

  // Shows one workstation (the demo): its name in the list and its description.
  void setWorkstation(const QString& name, const QString& details);
  view3d::View3dWidget* cellView() const { return cell_view_; }

 private:
  QListWidget* list_ = nullptr;
  QLabel* details_ = nullptr;
  view3d::View3dWidget* cell_view_ = nullptr;
};

}  // namespace waymark::widgets
