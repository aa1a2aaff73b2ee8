// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Shared pieces of the GUI tests: a main() that sets VTK's surface format before QApplication
// and isolates QSettings/QStandardPaths, the artefact directory for screenshots, and options for
// a main window on a small test-pattern camera pair.

#include <QApplication>
#include <QDir>
#include <QImage>
#include <QStandardPaths>
#include <QString>
#include <QtTest/QtTest>

#include "app/common/resources.h"
#include "app/gui/main_window.h"
#include "widgets/camera_view/pattern_camera_pair.h"
#include "widgets/view3d/view3d_widget.h"

namespace waymark::gui_test {

// $WAYMARK_ARTIFACTS_DIR (set by ctest to <build>/artifacts), else a temporary directory.
inline QString ArtifactsDir() {
  QString dir = qEnvironmentVariable("WAYMARK_ARTIFACTS_DIR");
  if (dir.isEmpty()) dir = QDir::temp().filePath(QStringLiteral("waymark-artifacts"));
  QDir().mkpath(dir);
  return dir;
}

inline bool SaveArtifact(const QImage& image, const QString& name) {
  return image.save(QDir(ArtifactsDir()).filePath(name));
}

inline widgets::PatternCameraPairOptions SmallPattern() {
  widgets::PatternCameraPairOptions options;
  options.width = 640;
  options.height = 512;
  options.max_rate_hz = 30.0;
  options.disparity_px = 32;
  return options;
}

inline gui::MainWindowOptions TestWindowOptions() {
  gui::MainWindowOptions options;
  options.camera_pair = std::make_shared<widgets::PatternCameraPair>(SmallPattern());
  options.demo_workstation = app::ResourceDirectory() / "demo" / "workstation.json";
  options.save_settings = false;
  return options;
}

}  // namespace waymark::gui_test

// Like QTEST_MAIN, plus the VTK surface format and isolated settings.
#define WAYMARK_GUI_TEST_MAIN(TestClass)                              \
  int main(int argc, char** argv) {                                   \
    waymark::widgets::view3d::SetDefaultSurfaceFormat();              \
    QStandardPaths::setTestModeEnabled(true);                         \
    QApplication application(argc, argv);                             \
    QApplication::setOrganizationName(QStringLiteral("WaymarkTest")); \
    QApplication::setApplicationName(QStringLiteral(#TestClass));     \
    TestClass test;                                                   \
    QTEST_SET_MAIN_SOURCE_PATH                                        \
    return QTest::qExec(&test, argc, argv);                           \
  }
