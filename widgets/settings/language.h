// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Applying the UI language: loads Waymark's compiled translation (embedded under :/i18n) and
// Qt's own for standard dialogs, and installs them in the application.

#include <QString>
#include <memory>

#include "widgets/settings/app_settings.h"

class QTranslator;

namespace waymark::widgets {

class LanguageInstaller {
 public:
  LanguageInstaller();
  ~LanguageInstaller();
  LanguageInstaller(const LanguageInstaller&) = delete;
  LanguageInstaller& operator=(const LanguageInstaller&) = delete;

  // Replaces the installed translations; returns false when Waymark's translation for the
  // language is missing (English, the source language, succeeds without one).
  bool Install(UiLanguage language);
  // Removes the translations (back to the English source texts).
  void Remove();

 private:
  std::unique_ptr<QTranslator> waymark_;
  std::unique_ptr<QTranslator> qt_;
};

}  // namespace waymark::widgets
