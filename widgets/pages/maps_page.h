// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// MapsPage (technician, reviewer): the marker-to-object (M2O) and marker-to-marker maps of the
// workstations. Building a map under supervision and browsing stored maps arrive with the mapping
// sessions and the store; until then the page says what it will hold.

#include <QWidget>

namespace waymark::widgets {

class MapsPage : public QWidget {
  Q_OBJECT

 public:
  explicit MapsPage(QWidget* parent = nullptr);
};

}  // namespace waymark::widgets
