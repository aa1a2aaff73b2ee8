// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/validation.h"

#include <sstream>

#include "engine/core/errors.h"

namespace waymark {

void ProblemCollector::operator()(bool ok, std::string_view field, double value,
                                  std::string_view rule) const {
  if (ok) return;
  std::ostringstream s;
  s << field << ": " << rule << ", got " << value;
  problems.push_back(s.str());
}

void ThrowIfProblems(std::string_view what, const std::vector<std::string>& problems,
                     std::source_location where) {
  if (problems.empty()) return;
  std::string message(what);
  message += ": ";
  for (std::size_t i = 0; i < problems.size(); ++i) {
    if (i > 0) message += "; ";
    message += problems[i];
  }
  ThrowBadInput(message, where);
}

}  // namespace waymark
