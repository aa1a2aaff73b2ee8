// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The main window: navigation between the pages (Workstations, Calibration, Maps, Jobs,
// History), menus, the status bar (camera pair, robot, database) and the settings dialog. It only
// wires: every page is its own class in widgets/pages/, the views are widgets/ too.

#include <QMainWindow>
#include <filesystem>
#include <memory>

#include "engine/camera/camera_pair.h"
#include "widgets/settings/app_settings.h"

class QAction;
class QLabel;
class QListWidget;
class QStackedWidget;

namespace waymark::widgets {
class CalibrationPage;
class HistoryPage;
class JobsPage;
class LiveFrameSource;
class MapsPage;
class WorkstationsPage;
}  // namespace waymark::widgets

namespace waymark::gui {

struct MainWindowOptions {
  widgets::AppSettings settings;            // as loaded at start
  std::shared_ptr<CameraPair> camera_pair;  // the pair the live views show (never null)
  std::filesystem::path demo_workstation;   // resources/demo/workstation.json
  bool save_settings = true;                // write accepted settings to QSettings
};

// Options for the application's start: settings from QSettings, the demo workstation from the
// resource directory and its simulated camera pair (app::MakeDemoCameraPair, 2560 x 2048,
// rendering the demo scenario); the stand-in test-pattern pair when the demo cannot be loaded.
MainWindowOptions DefaultMainWindowOptions();

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  enum class Page { kWorkstations = 0, kCalibration, kMaps, kJobs, kHistory };
  static constexpr int kPageCount = 5;

  explicit MainWindow(MainWindowOptions options, QWidget* parent = nullptr);
  ~MainWindow() override;

  QAction* aboutAction() const { return about_action_; }
  QAction* quitAction() const { return quit_action_; }
  QAction* settingsAction() const { return settings_action_; }
  QAction* pageAction(Page page) const;
  QListWidget* navigation() const { return navigation_; }
  QStackedWidget* pageStack() const { return stack_; }
  QWidget* page(Page page) const;
  void showPage(Page page);

  widgets::WorkstationsPage* workstationsPage() const { return workstations_; }
  widgets::CalibrationPage* calibrationPage() const { return calibration_; }
  widgets::JobsPage* jobsPage() const { return jobs_; }
  widgets::LiveFrameSource* frameSource() const { return frame_source_; }
  const widgets::AppSettings& settings() const { return options_.settings; }

  QLabel* cameraStatusLabel() const { return camera_status_; }
  QLabel* robotStatusLabel() const { return robot_status_; }
  QLabel* databaseStatusLabel() const { return database_status_; }

 public slots:
  void showAbout();
  void showSettings();

 private:
  void createPages();
  void createMenus();
  void createStatusBar();
  void loadDemoWorkstation();
  void updateStatusBar();

  MainWindowOptions options_;
  widgets::LiveFrameSource* frame_source_ = nullptr;
  QListWidget* navigation_ = nullptr;
  QStackedWidget* stack_ = nullptr;
  widgets::WorkstationsPage* workstations_ = nullptr;
  widgets::CalibrationPage* calibration_ = nullptr;
  widgets::MapsPage* maps_ = nullptr;
  widgets::JobsPage* jobs_ = nullptr;
  widgets::HistoryPage* history_ = nullptr;
  QAction* about_action_ = nullptr;
  QAction* quit_action_ = nullptr;
  QAction* settings_action_ = nullptr;
  QAction* page_actions_[kPageCount] = {};
  QLabel* camera_status_ = nullptr;
  QLabel* robot_status_ = nullptr;
  QLabel* database_status_ = nullptr;
};

}  // namespace waymark::gui
