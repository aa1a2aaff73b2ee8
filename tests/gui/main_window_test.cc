// SPDX-License-Identifier: GPL-3.0-or-later
// The main window on a real X server: opens on the demo workstation, every navigation entry (and
// its Go-menu action) shows its page, the status bar names the camera pair, the robot and the
// database, the settings dialog refuses bad fields, and screenshots of the main pages are
// written to $WAYMARK_ARTIFACTS_DIR.

#include <QAction>
#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QMenuBar>
#include <QStackedWidget>
#include <QTabWidget>
#include <QTimer>

#include "gui_test_support.h"
#include "widgets/about_dialog.h"
#include "widgets/camera_view/stereo_camera_view.h"
#include "widgets/pages/calibration_page.h"
#include "widgets/pages/jobs_page.h"
#include "widgets/pages/workstations_page.h"
#include "widgets/settings/settings_dialog.h"
#include "widgets/view3d/cell_scene.h"
#include "widgets/view3d/view3d_widget.h"

using waymark::gui::MainWindow;

class MainWindowTest : public QObject {
  Q_OBJECT

 private slots:
  // The application starts on the demo's simulated pair (app::MakeDemoCameraPair), not on the
  // test-pattern stand-in, at the thesis resolution.
  void defaultOptionsUseTheSimulatedDemoPair() {
    const waymark::gui::MainWindowOptions options = waymark::gui::DefaultMainWindowOptions();
    QVERIFY(options.camera_pair != nullptr);
    QVERIFY(dynamic_cast<waymark::widgets::PatternCameraPair*>(options.camera_pair.get()) ==
            nullptr);
    QCOMPARE(options.camera_pair->Width(), 2560);
    QCOMPARE(options.camera_pair->Height(), 2048);
    QVERIFY(std::filesystem::is_regular_file(options.demo_workstation));
  }

  void opensOnTheDemoWorkstation() {
    QCOMPARE(QGuiApplication::platformName(), QStringLiteral("xcb"));
    MainWindow window(waymark::gui_test::TestWindowOptions());
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QVERIFY(window.windowTitle().startsWith(QStringLiteral("Waymark ")));
    QVERIFY(window.menuBar()->actions().size() >= 3);
    QCOMPARE(window.pageStack()->currentWidget(), window.page(MainWindow::Page::kWorkstations));
    auto* label = window.findChild<QLabel*>(QStringLiteral("workstationLabel"));
    QVERIFY(label != nullptr);
    QVERIFY2(label->text().contains(QStringLiteral("Demo cell")), qPrintable(label->text()));
    // The part's size from its CAD mesh and the markers the scenario renders
    // (resources/demo/README.md: one source).
    QVERIFY2(label->text().contains(QStringLiteral("(100 × 60 × 20 mm)")),
             qPrintable(label->text()));
    QVERIFY2(label->text().contains(QStringLiteral("FPM 5 (60 mm), FPM 6 (60 mm), FPM 7 (60 mm), "
                                                   "FPM 8 (60 mm)")),
             qPrintable(label->text()));
    // The cell is in the 3D view: part, markers, robot, cameras.
    auto* view = window.workstationsPage()->cellView();
    QTRY_VERIFY_WITH_TIMEOUT(view->renderCount() > 0, 10000);
    QCOMPARE(view->scene().Counts().part, 1);
    QCOMPARE(view->scene().Counts().markers, 4);
    QCOMPARE(view->scene().Counts().cameras, 2);

    QVERIFY2(window.cameraStatusLabel()->text().contains(QStringLiteral("simulated")),
             qPrintable(window.cameraStatusLabel()->text()));
    QVERIFY(window.robotStatusLabel()->text().contains(QStringLiteral("simulated")));
    QVERIFY2(
        window.databaseStatusLabel()->text().contains(window.settings().EffectiveDatabasePath()),
        qPrintable(window.databaseStatusLabel()->text()));
  }

  void everyNavigationEntryShowsItsPage() {
    MainWindow window(waymark::gui_test::TestWindowOptions());
    window.resize(1400, 900);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    const QString names[MainWindow::kPageCount] = {
        QStringLiteral("workstationsPage"), QStringLiteral("calibrationPage"),
        QStringLiteral("mapsPage"), QStringLiteral("jobsPage"), QStringLiteral("historyPage")};
    QCOMPARE(window.navigation()->count(), MainWindow::kPageCount);
    for (int i = 0; i < MainWindow::kPageCount; ++i) {
      window.navigation()->setCurrentRow(i);
      QWidget* shown = window.pageStack()->currentWidget();
      QCOMPARE(shown->objectName(), names[i]);
      QTRY_VERIFY(shown->isVisible());
      // Back to the first page, then the Go menu's action must bring this page again.
      window.showPage(MainWindow::Page::kWorkstations);
      window.pageAction(static_cast<MainWindow::Page>(i))->trigger();
      QCOMPARE(window.pageStack()->currentWidget()->objectName(), names[i]);
      QCOMPARE(window.navigation()->currentRow(), i);
    }
  }

  void livePagesShowTheCameraPair() {
    MainWindow window(waymark::gui_test::TestWindowOptions());
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QVERIFY(!window.frameSource()->isStreaming());  // no live view visible on Workstations
    window.showPage(MainWindow::Page::kJobs);
    auto* camera = window.jobsPage()->cameraView();
    QTRY_VERIFY_WITH_TIMEOUT(camera->framesShown() >= 2, 10000);
    QVERIFY(window.frameSource()->isStreaming());
    QTRY_VERIFY(window.cameraStatusLabel()->text().contains(QStringLiteral("streaming")));
    window.showPage(MainWindow::Page::kMaps);
    QVERIFY(!window.frameSource()->isStreaming());
  }

  void screenshotsOfTheMainPages() {
    MainWindow window(waymark::gui_test::TestWindowOptions());
    window.resize(1400, 900);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    const struct {
      MainWindow::Page page;
      const char* file;
    } shots[] = {{MainWindow::Page::kWorkstations, "page_workstations.png"},
                 {MainWindow::Page::kCalibration, "page_calibration.png"},
                 {MainWindow::Page::kMaps, "page_maps.png"},
                 {MainWindow::Page::kJobs, "page_jobs.png"},
                 {MainWindow::Page::kHistory, "page_history.png"}};
    for (const auto& shot : shots) {
      window.showPage(shot.page);
      if (shot.page == MainWindow::Page::kWorkstations) {
        QTRY_VERIFY_WITH_TIMEOUT(window.workstationsPage()->cellView()->renderCount() > 0, 10000);
      }
      if (shot.page == MainWindow::Page::kCalibration) {
        auto* camera = window.calibrationPage()->stereoPage()->cameraView();
        const auto before = camera->framesShown();
        QTRY_VERIFY_WITH_TIMEOUT(camera->framesShown() >= before + 3, 10000);
      }
      if (shot.page == MainWindow::Page::kJobs) {
        auto* camera = window.jobsPage()->cameraView();
        const auto before = camera->framesShown();
        QTRY_VERIFY_WITH_TIMEOUT(camera->framesShown() >= before + 3, 10000);
        QTRY_VERIFY_WITH_TIMEOUT(window.jobsPage()->cellView()->renderCount() > 0, 10000);
      }
      QTest::qWait(100);
      const QImage image = window.grab().toImage();
      QVERIFY(!image.isNull());
      QVERIFY(waymark::gui_test::SaveArtifact(image, QString::fromLatin1(shot.file)));
    }
  }

  void settingsDialogRefusesBadFields() {
    waymark::widgets::AppSettings settings;
    waymark::widgets::SettingsDialog dialog(settings);
    dialog.show();
    QVERIFY(QTest::qWaitForWindowExposed(&dialog));
    auto* backend = dialog.findChild<QComboBox*>(QStringLiteral("backendCombo"));
    auto* left = dialog.findChild<QLineEdit*>(QStringLiteral("leftCameraEdit"));
    auto* robot = dialog.findChild<QLineEdit*>(QStringLiteral("robotEdit"));
    auto* problems = dialog.findChild<QLabel*>(QStringLiteral("settingsProblems"));
    QVERIFY(backend && left && robot && problems);
    QVERIFY(!left->isEnabled());  // addresses only matter for real hardware
    backend->setCurrentIndex(1);  // real cameras and robot
    QVERIFY(left->isEnabled());
    left->setText(QStringLiteral("192.168.10"));
    robot->setText(QStringLiteral("robot"));
    dialog.accept();
    QVERIFY(dialog.isVisible());  // refused
    QVERIFY(problems->isVisible());
    QCOMPARE(dialog.problems().size(), 2);
    QVERIFY(problems->text().contains(QStringLiteral("Left camera")));
    QVERIFY(problems->text().contains(QStringLiteral("Robot controller")));
    left->setText(QStringLiteral("192.168.10.21"));
    robot->setText(QStringLiteral("192.168.10.2"));
    dialog.accept();
    QCOMPARE(dialog.result(), static_cast<int>(QDialog::Accepted));
    const waymark::widgets::AppSettings entered = dialog.settings();
    QCOMPARE(entered.backend, waymark::widgets::HardwareBackend::kReal);
    QCOMPARE(entered.left_camera_address, QStringLiteral("192.168.10.21"));
  }

  void realHardwareIsNotPretendedInTheStatusBar() {
    auto options = waymark::gui_test::TestWindowOptions();
    options.settings.backend = waymark::widgets::HardwareBackend::kReal;
    MainWindow window(std::move(options));
    QVERIFY(window.cameraStatusLabel()->text().contains(QStringLiteral("not implemented")));
    QVERIFY(window.robotStatusLabel()->text().contains(QStringLiteral("not implemented")));
  }

  void aboutDialogListsVersions() {
    waymark::widgets::AboutDialog dialog;
    QVERIFY(dialog.text().contains(QStringLiteral("Ceres Solver")));
    QVERIFY(dialog.text().contains(QStringLiteral("OpenCV")));
    QVERIFY(dialog.text().contains(QStringLiteral("VTK")));
  }

  void aboutActionOpensDialog() {
    MainWindow window(waymark::gui_test::TestWindowOptions());
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    bool seen = false;
    QTimer::singleShot(200, [&seen] {
      auto* dialog = qobject_cast<QDialog*>(QApplication::activeModalWidget());
      if (dialog != nullptr) {
        seen = true;
        dialog->reject();
      }
    });
    window.aboutAction()->trigger();
    QVERIFY(seen);
  }
};

WAYMARK_GUI_TEST_MAIN(MainWindowTest)
#include "main_window_test.moc"
