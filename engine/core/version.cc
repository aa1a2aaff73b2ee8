// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/version.h"

// The generated header has the same relative name; it lives in the build tree.
#include "engine/core/version_generated.h"

namespace waymark {

std::string VersionString() { return build_info::kVersion; }

std::vector<std::pair<std::string, std::string>> DependencyVersions() {
  return {{"Eigen", build_info::kEigen},
          {"Ceres Solver", build_info::kCeres},
          {"OpenCV", build_info::kOpenCv},
          {"SQLite", build_info::kSqlite},
          {"Aravis", build_info::kAravis},
          {"nlohmann/json", build_info::kJson},
          {"Qt", build_info::kQt},
          {"VTK", build_info::kVtk},
          {"compiler", build_info::kCompiler}};
}

}  // namespace waymark
