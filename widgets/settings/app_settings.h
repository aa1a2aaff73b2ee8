// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// AppSettings: the application's persistent settings (QSettings), as a plain value with defaults
// and a Validate() that lists every problem. With nothing configured Waymark runs on the
// simulated demo workstation, in English, showing mm and degrees.

#include <QSettings>
#include <QString>
#include <QStringList>

namespace waymark::widgets {

enum class HardwareBackend {
  kSimulatedDemo,  // the simulated demo workstation (default)
  kReal,           // real cameras and robot at the addresses below (not implemented yet)
};

enum class UiLanguage { kEnglish, kGerman };
enum class LengthUnit { kMillimetre, kMetre };
enum class AngleUnit { kDegree, kRadian };

struct AppSettings {
  HardwareBackend backend = HardwareBackend::kSimulatedDemo;  // where images and motion come from
  QString left_camera_address = QStringLiteral("192.168.10.11");   // GigE Vision IPv4, kReal only
  QString right_camera_address = QStringLiteral("192.168.10.12");  // GigE Vision IPv4, kReal only
  QString robot_address = QStringLiteral("192.168.10.2");          // UR controller IPv4, kReal only
  QString database_path;                             // SQLite file; empty = DefaultDatabasePath()
  UiLanguage language = UiLanguage::kEnglish;        // applied at start
  LengthUnit length_unit = LengthUnit::kMillimetre;  // lengths shown in the UI
  AngleUnit angle_unit = AngleUnit::kDegree;         // angles shown in the UI

  // Every problem at once; each entry names the field (the QSettings key), its value and the rule.
  // English, for logs; the settings dialog shows its own translated messages per field.
  QStringList Validate() const;
  // database_path, or the default when empty.
  QString EffectiveDatabasePath() const;
};

// The store's default file, shared with waymark-cli: $XDG_DATA_HOME/waymark/waymark.db (or
// ~/.local/share/waymark/waymark.db).
QString DefaultDatabasePath();
// Whether `text` is a dotted IPv4 address (four numbers 0..255).
bool IsIpv4Address(const QString& text);

// Reads the settings; unknown or missing values fall back to the defaults.
AppSettings LoadSettings(QSettings& settings);
void SaveSettings(const AppSettings& app_settings, QSettings& settings);

// Language codes used for translation files ("en", "de").
QString LanguageCode(UiLanguage language);

}  // namespace waymark::widgets
