// SPDX-License-Identifier: GPL-3.0-or-later
// GUI smoke test: the main window opens on a real X server, shows its title and menus, and the
// About dialog lists the build's library versions.

#include <QAction>
#include <QLabel>
#include <QMenuBar>
#include <QTimer>
#include <QtTest/QtTest>

#include "app/gui/main_window.h"
#include "widgets/about_dialog.h"

class MainWindowTest : public QObject {
  Q_OBJECT

 private slots:
  void opensAndIsShown() {
    QCOMPARE(QGuiApplication::platformName(), QStringLiteral("xcb"));
    waymark::gui::MainWindow window;
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QVERIFY(window.isVisible());
    QVERIFY(window.windowTitle().startsWith(QStringLiteral("Waymark ")));
    QVERIFY(window.menuBar()->actions().size() >= 2);
    auto* label = window.findChild<QLabel*>(QStringLiteral("workstationLabel"));
    QVERIFY(label != nullptr);
    QVERIFY2(label->text().contains(QStringLiteral("Demo cell")), qPrintable(label->text()));
  }

  void aboutDialogListsVersions() {
    waymark::widgets::AboutDialog dialog;
    QVERIFY(dialog.text().contains(QStringLiteral("Ceres Solver")));
    QVERIFY(dialog.text().contains(QStringLiteral("OpenCV")));
    QVERIFY(dialog.text().contains(QStringLiteral("VTK")));
  }

  void aboutActionOpensDialog() {
    waymark::gui::MainWindow window;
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

QTEST_MAIN(MainWindowTest)
#include "main_window_test.moc"
