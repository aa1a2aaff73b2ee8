// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// SettingsDialog: edits AppSettings — hardware backend (simulated demo workstation, or real
// cameras and robot with their addresses, which are not implemented yet), database path,
// language and units. OK is refused while a field is invalid; every invalid field is marked and
// explained at once.

#include <QDialog>

#include "widgets/settings/app_settings.h"

class QComboBox;
class QLabel;
class QLineEdit;

namespace waymark::widgets {

class SettingsDialog : public QDialog {
  Q_OBJECT

 public:
  explicit SettingsDialog(const AppSettings& settings, QWidget* parent = nullptr);

  // The settings as currently entered.
  AppSettings settings() const;
  // Translated problems of the entered settings, one per invalid field (empty = valid).
  QStringList problems() const;

 public slots:
  void accept() override;

 private:
  void updateHardwareFields();
  void browseDatabase();

  QComboBox* backend_ = nullptr;
  QLineEdit* left_camera_ = nullptr;
  QLineEdit* right_camera_ = nullptr;
  QLineEdit* robot_ = nullptr;
  QLabel* hardware_note_ = nullptr;
  QLineEdit* database_ = nullptr;
  QComboBox* language_ = nullptr;
  QComboBox* length_unit_ = nullptr;
  QComboBox* angle_unit_ = nullptr;
  QLabel* problems_ = nullptr;
};

}  // namespace waymark::widgets
