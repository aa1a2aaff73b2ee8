// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/pages/maps_page.h"

#include <QVBoxLayout>

#include "widgets/pages/planned_notice.h"

namespace waymark::widgets {

MapsPage::MapsPage(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("mapsPage"));
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(MakePlannedNotice(
      tr("Marker-to-object maps — coming with the mapping wizard"),
      tr("Here you will build the map between the 3D markers around a workpiece and the "
         "workpiece itself: the robot looks at the part from several views, Waymark projects the "
         "CAD contours into the live images, and you accept or reject each view. The page will "
         "list the stored maps of each workstation with their spread (mm, degrees) and every "
         "observation, accepted or rejected, with the reason."),
      this));
  layout->addStretch(1);
}

}  // namespace waymark::widgets
