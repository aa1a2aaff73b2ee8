// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/settings/app_settings.h"

#include <QDir>
#include <QFileInfo>
#include <QStandardPaths>

#include "engine/store/store.h"

namespace waymark::widgets {
namespace {

constexpr const char* kBackend = "hardware/backend";
constexpr const char* kLeftCamera = "hardware/left_camera_address";
constexpr const char* kRightCamera = "hardware/right_camera_address";
constexpr const char* kRobot = "hardware/robot_address";
constexpr const char* kDatabase = "store/database_path";
constexpr const char* kLanguage = "ui/language";
constexpr const char* kLengthUnit = "ui/length_unit";
constexpr const char* kAngleUnit = "ui/angle_unit";

}  // namespace

bool IsIpv4Address(const QString& text) {
  const QStringList parts = text.split(QLatin1Char('.'));
  if (parts.size() != 4) return false;
  for (const QString& part : parts) {
    if (part.isEmpty() || part.size() > 3) return false;
    bool ok = false;
    const int value = part.toInt(&ok);
    if (!ok || value < 0 || value > 255) return false;
    for (QChar c : part) {
      if (!c.isDigit()) return false;
    }
  }
  return true;
}

QStringList AppSettings::Validate() const {
  QStringList problems;
  if (backend == HardwareBackend::kReal) {
    const struct {
      const char* key;
      const QString& value;
    } addresses[] = {{kLeftCamera, left_camera_address},
                     {kRightCamera, right_camera_address},
                     {kRobot, robot_address}};
    for (const auto& address : addresses) {
      if (!IsIpv4Address(address.value)) {
        problems << QStringLiteral("%1 = \"%2\": must be an IPv4 address such as 192.168.10.11")
                        .arg(QLatin1String(address.key), address.value);
      }
    }
    if (left_camera_address == right_camera_address && IsIpv4Address(left_camera_address)) {
      problems << QStringLiteral("%1 = %2 = \"%3\": the two cameras need different addresses")
                      .arg(QLatin1String(kLeftCamera), QLatin1String(kRightCamera),
                           left_camera_address);
    }
  }
  if (!database_path.isEmpty() && QFileInfo(database_path).fileName().isEmpty()) {
    problems << QStringLiteral("%1 = \"%2\": must name a file, not a directory")
                    .arg(QLatin1String(kDatabase), database_path);
  }
  return problems;
}

QString DefaultDatabasePath() {
  // The same file waymark-cli uses by default (engine/store: XDG data directory).
  return QString::fromStdString(store::DefaultDatabasePath().string());
}

QString AppSettings::EffectiveDatabasePath() const {
  return database_path.isEmpty() ? DefaultDatabasePath() : database_path;
}

QString LanguageCode(UiLanguage language) {
  return language == UiLanguage::kGerman ? QStringLiteral("de") : QStringLiteral("en");
}

AppSettings LoadSettings(QSettings& settings) {
  AppSettings s;
  const QString backend = settings.value(kBackend, QStringLiteral("simulated")).toString();
  s.backend =
      backend == QStringLiteral("real") ? HardwareBackend::kReal : HardwareBackend::kSimulatedDemo;
  s.left_camera_address = settings.value(kLeftCamera, s.left_camera_address).toString();
  s.right_camera_address = settings.value(kRightCamera, s.right_camera_address).toString();
  s.robot_address = settings.value(kRobot, s.robot_address).toString();
  s.database_path = settings.value(kDatabase, QString()).toString();
  s.language = settings.value(kLanguage).toString() == QStringLiteral("de") ? UiLanguage::kGerman
                                                                            : UiLanguage::kEnglish;
  s.length_unit = settings.value(kLengthUnit).toString() == QStringLiteral("m")
                      ? LengthUnit::kMetre
                      : LengthUnit::kMillimetre;
  s.angle_unit = settings.value(kAngleUnit).toString() == QStringLiteral("rad")
                     ? AngleUnit::kRadian
                     : AngleUnit::kDegree;
  return s;
}

void SaveSettings(const AppSettings& s, QSettings& settings) {
  settings.setValue(kBackend, s.backend == HardwareBackend::kReal ? QStringLiteral("real")
                                                                  : QStringLiteral("simulated"));
  settings.setValue(kLeftCamera, s.left_camera_address);
  settings.setValue(kRightCamera, s.right_camera_address);
  settings.setValue(kRobot, s.robot_address);
  settings.setValue(kDatabase, s.database_path);
  settings.setValue(kLanguage, LanguageCode(s.language));
  settings.setValue(kLengthUnit, s.length_unit == LengthUnit::kMetre ? QStringLiteral("m")
                                                                     : QStringLiteral("mm"));
  settings.setValue(kAngleUnit, s.angle_unit == AngleUnit::kRadian ? QStringLiteral("rad")
                                                                   : QStringLiteral("deg"));
  settings.sync();
}

}  // namespace waymark::widgets
