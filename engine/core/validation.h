// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Helper for the Validate() methods of options structs (STYLE.md): collects every problem at
// once, each as "field: rule, got value".

#include <string>
#include <string_view>
#include <vector>

namespace waymark {

// Usage:  std::vector<std::string> problems;
//         const ProblemCollector check{problems};
//         check(size_mm > 0.0, "size_mm", size_mm, "must be > 0");
struct ProblemCollector {
  std::vector<std::string>& problems;

  // Adds "field: rule, got value" unless `ok`. The value is printed like an ostream prints a
  // double (6 significant digits).
  void operator()(bool ok, std::string_view field, double value, std::string_view rule) const;
};

}  // namespace waymark
