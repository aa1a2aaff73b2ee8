// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/pages/history_page.h"

#include <QVBoxLayout>

#include "widgets/pages/planned_notice.h"

namespace waymark::widgets {

HistoryPage::HistoryPage(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("historyPage"));
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(MakePlannedNotice(
      tr("History — coming with the database"),
      tr("Here reviewers will browse every stereo and hand-eye calibration with its metrics, "
         "every map with its observations, and the log of every job with its support points, "
         "filtered by workstation and date."),
      this));
  layout->addStretch(1);
}

}  // namespace waymark::widgets
