// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// HistoryPage (reviewer): stored calibrations, maps and job logs over time. Arrives with the
// store; until then the page says what it will hold.

#include <QWidget>

namespace waymark::widgets {

class HistoryPage : public QWidget {
  Q_OBJECT

 public:
  explicit HistoryPage(QWidget* parent = nullptr);
};

}  // namespace waymark::widgets
