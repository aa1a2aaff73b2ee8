// SPDX-License-Identifier: GPL-3.0-or-later
// AppSettings: defaults (simulated demo, English, mm/deg), round trip through QSettings, and
// Validate() naming every bad field.
#include "widgets/settings/app_settings.h"

#include <gtest/gtest.h>

#include <QTemporaryDir>

namespace waymark::widgets {
namespace {

TEST(AppSettings, DefaultsAreTheSimulatedDemoInEnglishMmDeg) {
  const AppSettings s;
  EXPECT_EQ(s.backend, HardwareBackend::kSimulatedDemo);
  EXPECT_EQ(s.language, UiLanguage::kEnglish);
  EXPECT_EQ(s.length_unit, LengthUnit::kMillimetre);
  EXPECT_EQ(s.angle_unit, AngleUnit::kDegree);
  EXPECT_TRUE(s.Validate().isEmpty());
  EXPECT_TRUE(s.EffectiveDatabasePath().endsWith(QStringLiteral("waymark/waymark.db")))
      << s.EffectiveDatabasePath().toStdString();
}

TEST(AppSettings, RoundTripsThroughQSettings) {
  QTemporaryDir dir;
  ASSERT_TRUE(dir.isValid());
  const QString file = dir.filePath(QStringLiteral("waymark.ini"));
  AppSettings s;
  s.backend = HardwareBackend::kReal;
  s.left_camera_address = QStringLiteral("10.0.0.5");
  s.right_camera_address = QStringLiteral("10.0.0.6");
  s.robot_address = QStringLiteral("10.0.0.7");
  s.database_path = QStringLiteral("/tmp/x/cell.sqlite");
  s.language = UiLanguage::kGerman;
  s.length_unit = LengthUnit::kMetre;
  s.angle_unit = AngleUnit::kRadian;
  {
    QSettings settings(file, QSettings::IniFormat);
    SaveSettings(s, settings);
  }
  QSettings settings(file, QSettings::IniFormat);
  const AppSettings loaded = LoadSettings(settings);
  EXPECT_EQ(loaded.backend, HardwareBackend::kReal);
  EXPECT_EQ(loaded.left_camera_address, s.left_camera_address);
  EXPECT_EQ(loaded.right_camera_address, s.right_camera_address);
  EXPECT_EQ(loaded.robot_address, s.robot_address);
  EXPECT_EQ(loaded.database_path, s.database_path);
  EXPECT_EQ(loaded.EffectiveDatabasePath(), s.database_path);
  EXPECT_EQ(loaded.language, UiLanguage::kGerman);
  EXPECT_EQ(loaded.length_unit, LengthUnit::kMetre);
  EXPECT_EQ(loaded.angle_unit, AngleUnit::kRadian);
}

TEST(AppSettings, EmptySettingsGiveDefaults) {
  QTemporaryDir dir;
  QSettings settings(dir.filePath(QStringLiteral("empty.ini")), QSettings::IniFormat);
  const AppSettings loaded = LoadSettings(settings);
  EXPECT_EQ(loaded.backend, HardwareBackend::kSimulatedDemo);
  EXPECT_EQ(loaded.language, UiLanguage::kEnglish);
  EXPECT_TRUE(loaded.database_path.isEmpty());
}

TEST(AppSettings, ValidateNamesEveryBadField) {
  AppSettings s;
  s.backend = HardwareBackend::kReal;
  s.left_camera_address = QStringLiteral("192.168.10");
  s.right_camera_address = QStringLiteral("256.1.1.1");
  s.robot_address = QStringLiteral("robot");
  s.database_path = QStringLiteral("/tmp/dir/");
  const QStringList problems = s.Validate();
  ASSERT_EQ(problems.size(), 4);
  EXPECT_TRUE(problems[0].contains(QStringLiteral("hardware/left_camera_address")));
  EXPECT_TRUE(problems[1].contains(QStringLiteral("hardware/right_camera_address")));
  EXPECT_TRUE(problems[2].contains(QStringLiteral("hardware/robot_address")));
  EXPECT_TRUE(problems[3].contains(QStringLiteral("store/database_path")));
}

TEST(AppSettings, CamerasNeedDistinctAddresses) {
  AppSettings s;
  s.backend = HardwareBackend::kReal;
  s.right_camera_address = s.left_camera_address;
  const QStringList problems = s.Validate();
  ASSERT_EQ(problems.size(), 1);
  EXPECT_TRUE(problems[0].contains(QStringLiteral("different")));
}

TEST(AppSettings, AddressesAreNotCheckedForTheSimulatedDemo) {
  AppSettings s;
  s.left_camera_address = QStringLiteral("not an address");
  EXPECT_TRUE(s.Validate().isEmpty());
}

TEST(IsIpv4Address, AcceptsOnlyDottedQuads) {
  EXPECT_TRUE(IsIpv4Address(QStringLiteral("127.0.0.1")));
  EXPECT_TRUE(IsIpv4Address(QStringLiteral("255.255.255.255")));
  EXPECT_FALSE(IsIpv4Address(QStringLiteral("1.2.3")));
  EXPECT_FALSE(IsIpv4Address(QStringLiteral("1.2.3.4.5")));
  EXPECT_FALSE(IsIpv4Address(QStringLiteral("1.2.3.x")));
  EXPECT_FALSE(IsIpv4Address(QStringLiteral("1.2.3.-4")));
  EXPECT_FALSE(IsIpv4Address(QStringLiteral("1..3.4")));
}

}  // namespace
}  // namespace waymark::widgets
