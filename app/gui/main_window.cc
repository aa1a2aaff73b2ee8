// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/gui/main_window.h"

#include <QAction>
#include <QApplication>
#include <QLabel>
#include <QListWidget>
#include <QMenuBar>
#include <QSettings>
#include <QSplitter>
#include <QStackedWidget>
#include <QStatusBar>
#include <QStringList>
#include <QTimer>
#include <exception>

#include "app/common/demo_devices.h"
#include "app/common/demo_workstation.h"
#include "app/common/resources.h"
#include "app/gui/demo_cell_scene.h"
#include "engine/core/errors.h"
#include "engine/core/log.h"
#include "engine/core/version.h"
#include "widgets/about_dialog.h"
#include "widgets/camera_view/live_frame_source.h"
#include "widgets/camera_view/pattern_camera_pair.h"
#include "widgets/pages/calibration_page.h"
#include "widgets/pages/history_page.h"
#include "widgets/pages/jobs_page.h"
#include "widgets/pages/maps_page.h"
#include "widgets/pages/workstations_page.h"
#include "widgets/settings/settings_dialog.h"
#include "widgets/view3d/cell_scene.h"
#include "widgets/view3d/view3d_widget.h"

namespace waymark::gui {

MainWindowOptions DefaultMainWindowOptions() {
  MainWindowOptions options;
  QSettings settings;
  options.settings = widgets::LoadSettings(settings);
  // The simulated stereo pair of the demo workstation (the scenario its layout is read from),
  // rendered at the thesis resolution; the test-pattern pair when the demo cannot be loaded (the
  // Workstations page then says why).
  try {
    options.demo_workstation = app::ResourceDirectory() / "demo" / "workstation.json";
    app::DemoCameraOptions camera_options;
    camera_options.render_threads = 1;  // leave the other core to the GUI
    options.camera_pair =
        app::MakeDemoCameraPair(app::LoadDemoWorkstation(options.demo_workstation), camera_options);
  } catch (const std::exception& error) {
    LogWarning("gui", std::string("demo workstation not loaded, showing the test pattern: ") +
                          error.what());
    options.camera_pair = std::make_shared<widgets::PatternCameraPair>();
  }
  return options;
}

MainWindow::MainWindow(MainWindowOptions options, QWidget* parent)
    : QMainWindow(parent), options_(std::move(options)) {
  Require(options_.camera_pair != nullptr, "MainWindowOptions.camera_pair must not be null");
  setWindowTitle(tr("Waymark %1").arg(QString::fromStdString(VersionString())));
  setObjectName(QStringLiteral("mainWindow"));
  resize(1280, 800);
  frame_source_ = new widgets::LiveFrameSource(options_.camera_pair, this);
  createPages();
  createMenus();
  createStatusBar();
  loadDemoWorkstation();
  showPage(Page::kWorkstations);
}

MainWindow::~MainWindow() = default;

void MainWindow::createPages() {
  workstations_ = new widgets::WorkstationsPage(this);
  calibration_ = new widgets::CalibrationPage(this);
  maps_ = new widgets::MapsPage(this);
  jobs_ = new widgets::JobsPage(this);
  history_ = new widgets::HistoryPage(this);
  calibration_->stereoPage()->setFrameSource(frame_source_);
  jobs_->setFrameSource(frame_source_);

  stack_ = new QStackedWidget(this);
  stack_->setObjectName(QStringLiteral("pageStack"));
  navigation_ = new QListWidget(this);
  navigation_->setObjectName(QStringLiteral("navigation"));
  navigation_->setMaximumWidth(220);
  const QString titles[kPageCount] = {tr("Workstations"), tr("Calibration"), tr("Maps"), tr("Jobs"),
                                      tr("History")};
  QWidget* pages[kPageCount] = {workstations_, calibration_, maps_, jobs_, history_};
  for (int i = 0; i < kPageCount; ++i) {
    navigation_->addItem(titles[i]);
    stack_->addWidget(pages[i]);
  }
  connect(navigation_, &QListWidget::currentRowChanged, stack_, &QStackedWidget::setCurrentIndex);

  auto* splitter = new QSplitter(this);
  splitter->addWidget(navigation_);
  splitter->addWidget(stack_);
  splitter->setStretchFactor(0, 0);
  splitter->setStretchFactor(1, 1);
  splitter->setSizes({180, 1100});
  setCentralWidget(splitter);
}

void MainWindow::createMenus() {
  QMenu* file_menu = menuBar()->addMenu(tr("&File"));
  settings_action_ = file_menu->addAction(tr("&Settings…"), this, &MainWindow::showSettings);
  settings_action_->setShortcut(QKeySequence::Preferences);
  settings_action_->setObjectName(QStringLiteral("settingsAction"));
  file_menu->addSeparator();
  quit_action_ = file_menu->addAction(tr("&Quit"), this, &QWidget::close);
  quit_action_->setShortcut(QKeySequence::Quit);
  quit_action_->setObjectName(QStringLiteral("quitAction"));

  QMenu* go_menu = menuBar()->addMenu(tr("&Go"));
  const QString titles[kPageCount] = {tr("&Workstations"), tr("&Calibration"), tr("&Maps"),
                                      tr("&Jobs"), tr("&History")};
  for (int i = 0; i < kPageCount; ++i) {
    QAction* action = go_menu->addAction(titles[i]);
    action->setShortcut(QKeySequence(Qt::CTRL | static_cast<Qt::Key>(Qt::Key_1 + i)));
    connect(action, &QAction::triggered, this, [this, i] { showPage(static_cast<Page>(i)); });
    page_actions_[i] = action;
  }

  QMenu* help_menu = menuBar()->addMenu(tr("&Help"));
  about_action_ = help_menu->addAction(tr("&About Waymark"), this, &MainWindow::showAbout);
  about_action_->setObjectName(QStringLiteral("aboutAction"));
}

void MainWindow::createStatusBar() {
  camera_status_ = new QLabel(this);
  camera_status_->setObjectName(QStringLiteral("cameraStatusLabel"));
  robot_status_ = new QLabel(this);
  robot_status_->setObjectName(QStringLiteral("robotStatusLabel"));
  database_status_ = new QLabel(this);
  database_status_->setObjectName(QStringLiteral("databaseStatusLabel"));
  statusBar()->addWidget(camera_status_);
  statusBar()->addWidget(robot_status_);
  statusBar()->addPermanentWidget(database_status_);
  auto* timer = new QTimer(this);
  connect(timer, &QTimer::timeout, this, &MainWindow::updateStatusBar);
  timer->start(1000);
  updateStatusBar();
}

void MainWindow::updateStatusBar() {
  const CameraPairStatus status = options_.camera_pair->Status();
  QString state;
  switch (status.state) {
    case CameraPairState::kOpen:
      state = frame_source_->isStreaming() ? tr("streaming") : tr("open");
      break;
    case CameraPairState::kClosed:
      state = tr("closed");
      break;
    case CameraPairState::kError:
      state = tr("error: %1").arg(QString::fromStdString(status.last_error));
      break;
  }
  const bool real = options_.settings.backend == widgets::HardwareBackend::kReal;
  // The camera pair is always the simulated stand-in today; say so even when real hardware is
  // selected in the settings.
  camera_status_->setText(
      real ? tr("Cameras: real pair selected (%1, %2) but not implemented yet — simulated (%3), %4")
                 .arg(options_.settings.left_camera_address, options_.settings.right_camera_address,
                      QString::fromStdString(status.description), state)
           : tr("Cameras: simulated (%1), %2")
                 .arg(QString::fromStdString(status.description), state));
  robot_status_->setText(
      real ? tr("Robot: real robot selected (%1) but not implemented yet — simulated, not "
                "connected")
                 .arg(options_.settings.robot_address)
           : tr("Robot: simulated (nominal UR10 kinematics), not connected"));
  database_status_->setText(tr("Database: %1").arg(options_.settings.EffectiveDatabasePath()));
}

void MainWindow::loadDemoWorkstation() {
  try {
    const app::DemoWorkstation ws = app::LoadDemoWorkstation(options_.demo_workstation);
    QString details =
        tr("Simulated demo workstation: %1\n\n%2")
            .arg(QString::fromStdString(ws.name), QString::fromStdString(ws.description));
    details += QStringLiteral("\n\n") + tr("Part: %1 (%2 × %3 × %4 mm)")
                                            .arg(QString::fromStdString(ws.part_name))
                                            .arg(ws.part_size_mm[0], 0, 'g', 6)
                                            .arg(ws.part_size_mm[1], 0, 'g', 6)
                                            .arg(ws.part_size_mm[2], 0, 'g', 6);
    details +=
        QStringLiteral("\n") + tr("%n marker(s)", nullptr, static_cast<int>(ws.markers.size()));
    QStringList markers;  // type and id are names, not words: "FPM 5 (60 mm)"
    for (const app::DemoMarker& marker : ws.markers) {
      markers << QStringLiteral("%1 %2 (%3 mm)")
                     .arg(QString::fromStdString(marker.type).toUpper())
                     .arg(marker.id)
                     .arg(marker.size_mm, 0, 'g', 6);
    }
    if (!markers.isEmpty()) details += QStringLiteral(": ") + markers.join(QStringLiteral(", "));
    workstations_->setWorkstation(QString::fromStdString(ws.name), details);
    const widgets::view3d::CellSnapshot cell = BuildDemoCellSnapshot(ws);
    workstations_->cellView()->scene().SetCell(cell);
    workstations_->cellView()->resetView();
    jobs_->cellView()->scene().SetCell(cell);
    jobs_->cellView()->resetView();
  } catch (const std::exception& error) {
    workstations_->setWorkstation(tr("(none)"), tr("The demo workstation could not be loaded: %1")
                                                    .arg(QString::fromLocal8Bit(error.what())));
  }
}

QAction* MainWindow::pageAction(Page page) const { return page_actions_[static_cast<int>(page)]; }

QWidget* MainWindow::page(Page page) const { return stack_->widget(static_cast<int>(page)); }

void MainWindow::showPage(Page page) { navigation_->setCurrentRow(static_cast<int>(page)); }

void MainWindow::showAbout() {
  widgets::AboutDialog dialog(this);
  dialog.exec();
}

void MainWindow::showSettings() {
  widgets::SettingsDialog dialog(options_.settings, this);
  if (dialog.exec() != QDialog::Accepted) return;
  options_.settings = dialog.settings();
  if (options_.save_settings) {
    QSettings settings;
    widgets::SaveSettings(options_.settings, settings);
  }
  updateStatusBar();
}

}  // namespace waymark::gui
