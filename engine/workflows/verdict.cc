// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/verdict.h"

#include <algorithm>
#include <cctype>
#include <utility>

namespace waymark::workflows {

std::string_view ToString(VerdictLevel level) {
  switch (level) {
    case VerdictLevel::kGood:
      return "good";
    case VerdictLevel::kUsable:
      return "usable";
    case VerdictLevel::kNotGoodEnough:
      break;
  }
  return "not good enough";
}

void Verdict::Add(VerdictReason reason) {
  level_ = std::max(level_, reason.level);
  reasons_.push_back(std::move(reason));
}

void Verdict::Merge(const Verdict& other) {
  for (const VerdictReason& reason : other.reasons_) Add(reason);
}

std::string Verdict::Headline() const {
  std::string text(ToString(level_));
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return text;
}

std::string Verdict::Report() const {
  std::vector<const VerdictReason*> sorted;
  for (const VerdictReason& reason : reasons_) sorted.push_back(&reason);
  std::stable_sort(
      sorted.begin(), sorted.end(),
      [](const VerdictReason* a, const VerdictReason* b) { return a->level > b->level; });
  std::string text = Headline() + "\n";
  for (const VerdictReason* reason : sorted) text += "  - " + reason->message + "\n";
  return text;
}

}  // namespace waymark::workflows
