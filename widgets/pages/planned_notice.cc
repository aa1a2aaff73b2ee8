// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/pages/planned_notice.h"

#include <QFrame>
#include <QLabel>
#include <QVBoxLayout>

namespace waymark::widgets {

QWidget* MakePlannedNotice(const QString& title, const QString& text, QWidget* parent) {
  auto* frame = new QFrame(parent);
  frame->setObjectName(QStringLiteral("plannedNotice"));
  frame->setFrameShape(QFrame::StyledPanel);
  auto* layout = new QVBoxLayout(frame);
  auto* heading = new QLabel(title, frame);
  QFont font = heading->font();
  font.setBold(true);
  heading->setFont(font);
  heading->setWordWrap(true);
  auto* body = new QLabel(text, frame);
  body->setWordWrap(true);
  body->setTextFormat(Qt::PlainText);
  layout->addWidget(heading);
  layout->addWidget(body);
  return frame;
}

}  // namespace waymark::widgets
