// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The About dialog: what Waymark is, its version and the versions of the libraries it was built
// with (so a support request can quote them).

#include <QDialog>

class QLabel;

namespace waymark::widgets {

class AboutDialog : public QDialog {
  Q_OBJECT

 public:
  explicit AboutDialog(QWidget* parent = nullptr);

  // The text shown, for tests.
  QString text() const;

 private:
  QLabel* label_ = nullptr;
};

}  // namespace waymark::widgets
