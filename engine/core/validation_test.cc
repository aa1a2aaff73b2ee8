// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/validation.h"

#include <gtest/gtest.h>

#include "engine/core/errors.h"

namespace waymark {
namespace {

TEST(ProblemCollectorTest, CollectsOnlyFailedChecksInOrder) {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(true, "a", 1.0, "must be > 0");
  check(false, "size_mm", -2.5, "must be > 0");
  check(false, "count", 3, "must be >= 4");
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0], "size_mm: must be > 0, got -2.5");
  EXPECT_EQ(problems[1], "count: must be >= 4, got 3");
}

TEST(ThrowIfProblemsTest, QuietWithoutProblems) { EXPECT_NO_THROW(ThrowIfProblems("options", {})); }

TEST(ThrowIfProblemsTest, JoinsEveryProblemAndKeepsTheLocationOutOfTheMessage) {
  try {
    ThrowIfProblems("detector options", {"a: must be > 0, got 0", "b: must be finite"});
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    EXPECT_STREQ(e.what(), "detector options: a: must be > 0, got 0; b: must be finite");
    EXPECT_NE(e.where().find("validation_test.cc:"), std::string::npos) << e.where();
  }
}

}  // namespace
}  // namespace waymark
