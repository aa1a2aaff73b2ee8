// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Where the application's data files (demo workstation, scenarios, CAD parts) are found:
// $WAYMARK_RESOURCES if set, else <prefix>/share/waymark next to an installed binary, else the
// source tree's resources/ (for builds run from the build tree).

#include <filesystem>

namespace waymark::app {

// Throws waymark::EnvironmentError (file system) when no resource directory exists.
std::filesystem::path ResourceDirectory();

}  // namespace waymark::app
