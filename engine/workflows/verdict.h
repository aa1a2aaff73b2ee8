// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Verdict: the one judgement every session gives (stereo and hand-eye calibration, maps, jobs),
// so the GUI and the CLI say the same thing. A verdict is good, usable or not good enough; each
// reason behind it carries its number, the rule's limit and where the rule comes from (the
// thesis, a session's option), in plain words for the person.
//
// The rules themselves live in the sessions (engine/workflows) and in engine/calibration; a
// verdict only collects what they found.

#include <string>
#include <string_view>
#include <vector>

namespace waymark::workflows {

// Ordered from best to worst: a verdict is the worst level of its reasons.
enum class VerdictLevel { kGood, kUsable, kNotGoodEnough };
std::string_view ToString(VerdictLevel level);  // "good", "usable", "not good enough"

// One finding. `level` is what it does to the verdict: kGood is a note that keeps the verdict
// (e.g. "view 3 left out: the two cameras disagree"), kUsable lowers a good verdict to usable,
// kNotGoodEnough fails it.
struct VerdictReason {
  VerdictLevel level = VerdictLevel::kGood;
  std::string rule;     // stable identifier of the rule, e.g. "stereo.rms_px"
  std::string source;   // where the rule comes from, e.g. "thesis Eq. 39 (0.071 px reached)"
  double value = 0.0;   // what was measured, in `unit`
  double limit = 0.0;   // the rule's limit, in `unit`
  std::string unit;     // "px", "mm", "deg", "views", "" (a score)
  std::string message;  // plain words: what was found, what was expected, what to do
};

class Verdict {
 public:
  VerdictLevel level() const { return level_; }
  const std::vector<VerdictReason>& reasons() const { return reasons_; }
  bool IsGood() const { return level_ == VerdictLevel::kGood; }
  bool IsUsable() const { return level_ != VerdictLevel::kNotGoodEnough; }  // good or usable

  // Adds a reason; the verdict becomes the worse of its level and the reason's.
  void Add(VerdictReason reason);
  // Every reason of `other` (a sub-procedure's verdict), in order.
  void Merge(const Verdict& other);

  // "GOOD", "USABLE" or "NOT GOOD ENOUGH".
  std::string Headline() const;
  // The headline, then one "  - message" line per reason, worst first, in the order added
  // within a level.
  std::string Report() const;

 private:
  VerdictLevel level_ = VerdictLevel::kGood;
  std::vector<VerdictReason> reasons_;
};

}  // namespace waymark::workflows
