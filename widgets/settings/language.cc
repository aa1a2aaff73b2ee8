// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/settings/language.h"

#include <QCoreApplication>
#include <QLibraryInfo>
#include <QTranslator>

namespace waymark::widgets {

LanguageInstaller::LanguageInstaller() = default;

LanguageInstaller::~LanguageInstaller() { Remove(); }

void LanguageInstaller::Remove() {
  if (waymark_ != nullptr) QCoreApplication::removeTranslator(waymark_.get());
  if (qt_ != nullptr) QCoreApplication::removeTranslator(qt_.get());
  waymark_.reset();
  qt_.reset();
}

bool LanguageInstaller::Install(UiLanguage language) {
  Remove();
  const QString code = LanguageCode(language);
  auto waymark = std::make_unique<QTranslator>();
  // English is the source language; its file only adds plural forms ("1 marker", "4 markers").
  if (!waymark->load(QStringLiteral(":/i18n/waymark_%1.qm").arg(code))) {
    return language == UiLanguage::kEnglish;
  }
  QCoreApplication::installTranslator(waymark.get());
  waymark_ = std::move(waymark);
  if (language == UiLanguage::kEnglish) return true;
  // Qt's own strings (standard buttons); optional, as the qttranslations package may be absent.
  auto qt = std::make_unique<QTranslator>();
  if (qt->load(QStringLiteral("qtbase_%1").arg(code),
               QLibraryInfo::path(QLibraryInfo::TranslationsPath))) {
    QCoreApplication::installTranslator(qt.get());
    qt_ = std::move(qt);
  }
  return true;
}

}  // namespace waymark::widgets
