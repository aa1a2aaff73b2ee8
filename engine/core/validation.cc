// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/validation.h"

#include <sstream>

namespace waymark {

void ProblemCollector::operator()(bool ok, std::string_view field, double value,
                                  std::string_view rule) const {
  if (ok) return;
  std::ostringstream s;
  s << field << ": " << rule << ", got " << value;
  problems.push_back(s.str());
}

}  // namespace waymark
