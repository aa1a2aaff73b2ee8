// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The main window: title, menus, status bar. It only wires; pages and views are widgets/.

#include <QMainWindow>

class QAction;
class QLabel;

namespace waymark::gui {

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);

  QAction* aboutAction() const { return about_action_; }
  QAction* quitAction() const { return quit_action_; }

 public slots:
  void showAbout();

 private:
  void createMenus();
  void createCentralPage();

  QAction* about_action_ = nullptr;
  QAction* quit_action_ = nullptr;
  QLabel* workstation_label_ = nullptr;
};

}  // namespace waymark::gui
