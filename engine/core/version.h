// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The version of Waymark and of the libraries this build uses, for --version, the demo and the
// About dialog.

#include <string>
#include <utility>
#include <vector>

namespace waymark {

// "0.1.0".
std::string VersionString();

// (library, version) pairs of the build's dependencies, in a fixed order.
std::vector<std::pair<std::string, std::string>> DependencyVersions();

}  // namespace waymark
