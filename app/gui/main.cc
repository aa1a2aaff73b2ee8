// SPDX-License-Identifier: GPL-3.0-or-later
// waymark: the desktop application. With no hardware configured it starts on the simulated
// demo workstation.

#include <QApplication>
#include <QLibraryInfo>
#include <QLocale>
#include <QTranslator>

#include "app/gui/main_window.h"

int main(int argc, char** argv) {
  QApplication application(argc, argv);
  QApplication::setApplicationName(QStringLiteral("Waymark"));
  QApplication::setOrganizationName(QStringLiteral("Waymark"));

  QTranslator translator;
  if (translator.load(QLocale(), QStringLiteral("waymark"), QStringLiteral("_"),
                      QStringLiteral(":/i18n"))) {
    QApplication::installTranslator(&translator);
  }

  waymark::gui::MainWindow window;
  window.show();
  return QApplication::exec();
}
