# SPDX-License-Identifier: GPL-3.0-or-later
configure_file(version.h.in ${PROJECT_BINARY_DIR}/generated/engine/core/version_generated.h @ONLY)
waymark_add_module(NAME core
  SOURCES errors.cc log.cc progress.cc text.cc validation.cc version.cc
  PUBLIC_DEPS Threads::Threads)
waymark_add_gtest(NAME core_test
  SOURCES errors_test.cc log_test.cc progress_test.cc id_test.cc text_test.cc validation_test.cc
  DEPS waymark::core)
