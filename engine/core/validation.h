// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Helpers for the Validate() methods of options structs (STYLE.md): collect every problem at
// once, each as "field: rule, got value", and finish a check with every problem in one message.

#include <source_location>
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

// The one way to finish an option or file check: when `problems` is not empty, throws BadInput
// (engine/core/errors.h) with "what: problem 1; problem 2; ..." (every problem, in order).
void ThrowIfProblems(std::string_view what, const std::vector<std::string>& problems,
                     std::source_location where = std::source_location::current());

}  // namespace waymark
