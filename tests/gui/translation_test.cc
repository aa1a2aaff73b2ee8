// SPDX-License-Identifier: GPL-3.0-or-later
// German loads: with the German translation installed (embedded .qm, looked up by the qualified
// class names the code uses), known actions, navigation entries and page texts are German;
// removing it brings English back, with English plural forms.

#include <QAction>
#include <QLabel>
#include <QListWidget>

#include "gui_test_support.h"
#include "widgets/settings/language.h"
#include "widgets/settings/settings_dialog.h"

using waymark::gui::MainWindow;
using waymark::widgets::LanguageInstaller;
using waymark::widgets::UiLanguage;

class TranslationTest : public QObject {
  Q_OBJECT

 private slots:
  void germanLoads() {
    LanguageInstaller language;
    QVERIFY(language.Install(UiLanguage::kGerman));
    MainWindow window(waymark::gui_test::TestWindowOptions());
    QCOMPARE(window.quitAction()->text(), QStringLiteral("&Beenden"));
    QCOMPARE(window.settingsAction()->text(), QStringLiteral("&Einstellungen …"));
    QCOMPARE(window.aboutAction()->text(), QStringLiteral("Ü&ber Waymark"));
    QCOMPARE(window.navigation()->item(0)->text(), QStringLiteral("Arbeitsplätze"));
    QCOMPARE(window.navigation()->item(1)->text(), QStringLiteral("Kalibrierung"));
    QVERIFY2(window.robotStatusLabel()->text().startsWith(QStringLiteral("Roboter: simuliert")),
             qPrintable(window.robotStatusLabel()->text()));
    auto* label = window.findChild<QLabel*>(QStringLiteral("workstationLabel"));
    QVERIFY(label->text().contains(QStringLiteral("Simulierter Demo-Arbeitsplatz")));
    QVERIFY2(label->text().contains(QStringLiteral("4 Marker")), qPrintable(label->text()));
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    waymark::gui_test::SaveArtifact(window.grab().toImage(),
                                    QStringLiteral("page_workstations_de.png"));

    waymark::widgets::SettingsDialog dialog{waymark::widgets::AppSettings{}};
    QCOMPARE(dialog.windowTitle(), QStringLiteral("Einstellungen"));
  }

  void englishAfterRemoving() {
    LanguageInstaller language;
    QVERIFY(language.Install(UiLanguage::kGerman));
    language.Remove();
    QVERIFY(language.Install(UiLanguage::kEnglish));
    MainWindow window(waymark::gui_test::TestWindowOptions());
    QCOMPARE(window.quitAction()->text(), QStringLiteral("&Quit"));
    QCOMPARE(window.navigation()->item(0)->text(), QStringLiteral("Workstations"));
    auto* label = window.findChild<QLabel*>(QStringLiteral("workstationLabel"));
    QVERIFY2(label->text().contains(QStringLiteral("4 markers")), qPrintable(label->text()));
  }
};

WAYMARK_GUI_TEST_MAIN(TranslationTest)
#include "translation_test.moc"
