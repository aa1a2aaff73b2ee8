// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/settings/settings_dialog.h"

#include <QComboBox>
#include <QDialogButtonBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QVBoxLayout>

namespace waymark::widgets {
namespace {

void MarkInvalid(QLineEdit* edit, bool invalid) {
  edit->setStyleSheet(invalid ? QStringLiteral("QLineEdit { border: 2px solid #d04040; }")
                              : QString());
}

}  // namespace

SettingsDialog::SettingsDialog(const AppSettings& settings, QWidget* parent) : QDialog(parent) {
  setWindowTitle(tr("Settings"));
  setObjectName(QStringLiteral("settingsDialog"));

  auto* hardware = new QGroupBox(tr("Hardware"), this);
  backend_ = new QComboBox(hardware);
  backend_->setObjectName(QStringLiteral("backendCombo"));
  backend_->addItem(tr("Simulated demo workstation"),
                    static_cast<int>(HardwareBackend::kSimulatedDemo));
  backend_->addItem(tr("Real cameras and robot"), static_cast<int>(HardwareBackend::kReal));
  left_camera_ = new QLineEdit(settings.left_camera_address, hardware);
  left_camera_->setObjectName(QStringLiteral("leftCameraEdit"));
  right_camera_ = new QLineEdit(settings.right_camera_address, hardware);
  right_camera_->setObjectName(QStringLiteral("rightCameraEdit"));
  robot_ = new QLineEdit(settings.robot_address, hardware);
  robot_->setObjectName(QStringLiteral("robotEdit"));
  hardware_note_ = new QLabel(
      tr("Real hardware is not implemented yet: Waymark keeps running on the simulated demo "
         "workstation until the camera and robot drivers are available."),
      hardware);
  hardware_note_->setWordWrap(true);
  auto* hardware_form = new QFormLayout(hardware);
  hardware_form->addRow(tr("Backend:"), backend_);
  hardware_form->addRow(tr("Left camera (IPv4):"), left_camera_);
  hardware_form->addRow(tr("Right camera (IPv4):"), right_camera_);
  hardware_form->addRow(tr("Robot controller (IPv4):"), robot_);
  hardware_form->addRow(hardware_note_);

  auto* storage = new QGroupBox(tr("Storage"), this);
  database_ = new QLineEdit(settings.database_path, storage);
  database_->setObjectName(QStringLiteral("databaseEdit"));
  database_->setPlaceholderText(DefaultDatabasePath());
  auto* browse = new QPushButton(tr("Browse…"), storage);
  connect(browse, &QPushButton::clicked, this, &SettingsDialog::browseDatabase);
  auto* database_row = new QHBoxLayout;
  database_row->addWidget(database_, 1);
  database_row->addWidget(browse);
  auto* storage_form = new QFormLayout(storage);
  storage_form->addRow(tr("Database file:"), database_row);

  auto* display = new QGroupBox(tr("Display"), this);
  language_ = new QComboBox(display);
  language_->setObjectName(QStringLiteral("languageCombo"));
  // Language names in their own language, so anyone can find theirs.
  language_->addItem(QStringLiteral("English"), static_cast<int>(UiLanguage::kEnglish));
  language_->addItem(QStringLiteral("Deutsch"), static_cast<int>(UiLanguage::kGerman));
  length_unit_ = new QComboBox(display);
  length_unit_->setObjectName(QStringLiteral("lengthUnitCombo"));
  length_unit_->addItem(tr("Millimetres (mm)"), static_cast<int>(LengthUnit::kMillimetre));
  length_unit_->addItem(tr("Metres (m)"), static_cast<int>(LengthUnit::kMetre));
  angle_unit_ = new QComboBox(display);
  angle_unit_->setObjectName(QStringLiteral("angleUnitCombo"));
  angle_unit_->addItem(tr("Degrees (°)"), static_cast<int>(AngleUnit::kDegree));
  angle_unit_->addItem(tr("Radians (rad)"), static_cast<int>(AngleUnit::kRadian));
  auto* display_form = new QFormLayout(display);
  display_form->addRow(tr("Language:"), language_);
  display_form->addRow(tr("Lengths:"), length_unit_);
  display_form->addRow(tr("Angles:"), angle_unit_);
  auto* restart_note =
      new QLabel(tr("A new language takes effect when Waymark is restarted."), display);
  restart_note->setWordWrap(true);
  display_form->addRow(restart_note);

  problems_ = new QLabel(this);
  problems_->setObjectName(QStringLiteral("settingsProblems"));
  problems_->setWordWrap(true);
  problems_->setStyleSheet(QStringLiteral("color: #d04040;"));
  problems_->hide();

  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
  connect(buttons, &QDialogButtonBox::accepted, this, &SettingsDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);

  auto* layout = new QVBoxLayout(this);
  layout->addWidget(hardware);
  layout->addWidget(storage);
  layout->addWidget(display);
  layout->addWidget(problems_);
  layout->addWidget(buttons);

  backend_->setCurrentIndex(backend_->findData(static_cast<int>(settings.backend)));
  language_->setCurrentIndex(language_->findData(static_cast<int>(settings.language)));
  length_unit_->setCurrentIndex(length_unit_->findData(static_cast<int>(settings.length_unit)));
  angle_unit_->setCurrentIndex(angle_unit_->findData(static_cast<int>(settings.angle_unit)));
  connect(backend_, &QComboBox::currentIndexChanged, this, &SettingsDialog::updateHardwareFields);
  updateHardwareFields();
}

AppSettings SettingsDialog::settings() const {
  AppSettings s;
  s.backend = static_cast<HardwareBackend>(backend_->currentData().toInt());
  s.left_camera_address = left_camera_->text().trimmed();
  s.right_camera_address = right_camera_->text().trimmed();
  s.robot_address = robot_->text().trimmed();
  s.database_path = database_->text().trimmed();
  s.language = static_cast<UiLanguage>(language_->currentData().toInt());
  s.length_unit = static_cast<LengthUnit>(length_unit_->currentData().toInt());
  s.angle_unit = static_cast<AngleUnit>(angle_unit_->currentData().toInt());
  return s;
}

QStringList SettingsDialog::problems() const {
  const AppSettings s = settings();
  QStringList problems;
  const bool real = s.backend == HardwareBackend::kReal;
  const bool left_bad = real && !IsIpv4Address(s.left_camera_address);
  const bool right_bad = real && !IsIpv4Address(s.right_camera_address);
  const bool robot_bad = real && !IsIpv4Address(s.robot_address);
  const bool same = real && !left_bad && s.left_camera_address == s.right_camera_address;
  if (left_bad) {
    problems << tr("Left camera: \"%1\" is not an IPv4 address (expected e.g. 192.168.10.11).")
                    .arg(s.left_camera_address);
  }
  if (right_bad) {
    problems << tr("Right camera: \"%1\" is not an IPv4 address (expected e.g. 192.168.10.12).")
                    .arg(s.right_camera_address);
  }
  if (same) problems << tr("Left and right camera have the same address; each needs its own.");
  if (robot_bad) {
    problems << tr("Robot controller: \"%1\" is not an IPv4 address (expected e.g. "
                   "192.168.10.2).")
                    .arg(s.robot_address);
  }
  const bool database_bad =
      !s.database_path.isEmpty() && QFileInfo(s.database_path).fileName().isEmpty();
  if (database_bad) {
    problems << tr("Database file: \"%1\" is a directory; enter a file name such as "
                   "waymark.sqlite.")
                    .arg(s.database_path);
  }
  MarkInvalid(left_camera_, left_bad || same);
  MarkInvalid(right_camera_, right_bad || same);
  MarkInvalid(robot_, robot_bad);
  MarkInvalid(database_, database_bad);
  return problems;
}

void SettingsDialog::accept() {
  const QStringList found = problems();
  if (!found.isEmpty()) {
    problems_->setText(found.join(QLatin1Char('\n')));
    problems_->show();
    return;
  }
  QDialog::accept();
}

void SettingsDialog::updateHardwareFields() {
  const bool real = backend_->currentData().toInt() == static_cast<int>(HardwareBackend::kReal);
  left_camera_->setEnabled(real);
  right_camera_->setEnabled(real);
  robot_->setEnabled(real);
  hardware_note_->setVisible(real);
}

void SettingsDialog::browseDatabase() {
  const QString start = database_->text().isEmpty() ? DefaultDatabasePath() : database_->text();
  const QString file = QFileDialog::getSaveFileName(
      this, tr("Database file"), start, tr("SQLite databases (*.sqlite *.db);;All files (*)"),
      nullptr, QFileDialog::DontConfirmOverwrite);
  if (!file.isEmpty()) database_->setText(file);
}

}  // namespace waymark::widgets
