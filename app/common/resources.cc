// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/common/resources.h"

#include <cstdlib>
#include <system_error>

#include "engine/core/errors.h"

namespace waymark::app {
namespace {

std::filesystem::path ExecutableDirectory() {
  std::error_code error;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::path() : exe.parent_path();
}

}  // namespace

std::filesystem::path ResourceDirectory() {
  if (const char* env = std::getenv("WAYMARK_RESOURCES"); env != nullptr && *env != '\0') {
    if (std::filesystem::is_directory(env)) return env;
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           std::string("WAYMARK_RESOURCES points to '") + env +
                               "', which is not a directory. Unset it or point it to the "
                               "resources folder of a Waymark installation.");
  }
  const auto exe_dir = ExecutableDirectory();
  if (!exe_dir.empty()) {
    const auto installed = exe_dir.parent_path() / WAYMARK_INSTALL_RESOURCES_SUBDIR;
    if (std::filesystem::is_regular_file(installed / "demo" / "workstation.json")) {
      return installed;
    }
  }
  const std::filesystem::path source = WAYMARK_SOURCE_RESOURCES_DIR;
  if (std::filesystem::is_directory(source)) return source;
  throw EnvironmentError(EnvironmentKind::kFileSystem,
                         "Waymark's resources were not found (looked next to the program and in " +
                             source.string() + "). Set WAYMARK_RESOURCES to their folder.");
}

}  // namespace waymark::app
