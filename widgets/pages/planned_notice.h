// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A framed note on a page that says what the page will hold once a later issue fills it, so no
// page pretends to work before it does.

#include <QString>

class QWidget;

namespace waymark::widgets {

// A word-wrapped, framed label: bold `title` then `text` (plain text, paragraphs split by \n).
QWidget* MakePlannedNotice(const QString& title, const QString& text, QWidget* parent);

}  // namespace waymark::widgets
