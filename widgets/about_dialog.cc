// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/about_dialog.h"

#include <QDialogButtonBox>
#include <QLabel>
#include <QVBoxLayout>

#include "engine/core/version.h"

namespace waymark::widgets {

AboutDialog::AboutDialog(QWidget* parent) : QDialog(parent) {
  setWindowTitle(tr("About Waymark"));
  QString html = tr("<h3>Waymark %1</h3>"
                    "<p>Teach-free setup and precise pick/place for mobile manipulators.</p>")
                     .arg(QString::fromStdString(VersionString()));
  html += QStringLiteral("<p>") + tr("Built with:") + QStringLiteral("</p><ul>");
  for (const auto& [library, version] : DependencyVersions()) {
    html += QStringLiteral("<li>%1 %2</li>")
                .arg(QString::fromStdString(library), QString::fromStdString(version));
  }
  html += QStringLiteral("</ul>");
  label_ = new QLabel(html, this);
  label_->setTextFormat(Qt::RichText);
  label_->setObjectName(QStringLiteral("aboutText"));
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Close, this);
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(label_);
  layout->addWidget(buttons);
}

QString AboutDialog::text() const { return label_->text(); }

}  // namespace waymark::widgets
