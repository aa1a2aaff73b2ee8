// SPDX-License-Identifier: GPL-3.0-or-later
// waymark: the desktop application. With no hardware configured it starts on the simulated
// demo workstation, in the language chosen in the settings.

#include <QApplication>
#include <QSettings>

#include "app/gui/main_window.h"
#include "engine/core/log.h"
#include "widgets/settings/language.h"
#include "widgets/view3d/view3d_widget.h"

int main(int argc, char** argv) {
  // Every GL context must have the format VTK needs, including the window's own.
  waymark::widgets::view3d::SetDefaultSurfaceFormat();
  QApplication application(argc, argv);
  QApplication::setApplicationName(QStringLiteral("Waymark"));
  QApplication::setOrganizationName(QStringLiteral("Waymark"));

  waymark::gui::MainWindowOptions options = waymark::gui::DefaultMainWindowOptions();
  waymark::widgets::LanguageInstaller language;
  if (!language.Install(options.settings.language)) {
    waymark::LogWarning("gui", "the translation for the chosen language is missing; using English");
  }

  waymark::gui::MainWindow window(std::move(options));
  window.show();
  return QApplication::exec();
}
