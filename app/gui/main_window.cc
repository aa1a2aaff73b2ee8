// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/gui/main_window.h"

#include <QAction>
#include <QApplication>
#include <QLabel>
#include <QMenuBar>
#include <QStatusBar>
#include <QVBoxLayout>

#include <exception>

#include "app/common/demo_workstation.h"
#include "app/common/resources.h"
#include "engine/core/version.h"
#include "widgets/about_dialog.h"

namespace waymark::gui {

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle(tr("Waymark %1").arg(QString::fromStdString(VersionString())));
  setObjectName(QStringLiteral("mainWindow"));
  resize(1280, 800);
  createMenus();
  createCentralPage();
  statusBar()->showMessage(tr("Cameras: simulated · Robot: simulated"));
}

void MainWindow::createMenus() {
  QMenu* file_menu = menuBar()->addMenu(tr("&File"));
  quit_action_ = file_menu->addAction(tr("&Quit"), this, &QWidget::close);
  quit_action_->setShortcut(QKeySequence::Quit);
  quit_action_->setObjectName(QStringLiteral("quitAction"));

  QMenu* help_menu = menuBar()->addMenu(tr("&Help"));
  about_action_ = help_menu->addAction(tr("&About Waymark"), this, &MainWindow::showAbout);
  about_action_->setObjectName(QStringLiteral("aboutAction"));
}

void MainWindow::createCentralPage() {
  auto* page = new QWidget(this);
  auto* layout = new QVBoxLayout(page);
  workstation_label_ = new QLabel(page);
  workstation_label_->setObjectName(QStringLiteral("workstationLabel"));
  workstation_label_->setWordWrap(true);
  try {
    const app::DemoWorkstation ws =
        app::LoadDemoWorkstation(app::ResourceDirectory() / "demo" / "workstation.json");
    workstation_label_->setText(tr("Simulated demo workstation: %1\n\n%2")
                                    .arg(QString::fromStdString(ws.name),
                                         QString::fromStdString(ws.description)));
  } catch (const std::exception& error) {
    workstation_label_->setText(tr("The demo workstation could not be loaded: %1")
                                    .arg(QString::fromLocal8Bit(error.what())));
  }
  layout->addWidget(workstation_label_);
  layout->addStretch();
  setCentralWidget(page);
}

void MainWindow::showAbout() {
  widgets::AboutDialog dialog(this);
  dialog.exec();
}

}  // namespace waymark::gui
