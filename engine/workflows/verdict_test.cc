// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/verdict.h"

#include <gtest/gtest.h>

namespace waymark::workflows {
namespace {

VerdictReason Reason(VerdictLevel level, std::string message) {
  VerdictReason reason;
  reason.level = level;
  reason.rule = "test.rule";
  reason.message = std::move(message);
  return reason;
}

TEST(VerdictTest, EmptyVerdictIsGood) {
  const Verdict verdict;
  EXPECT_TRUE(verdict.IsGood());
  EXPECT_TRUE(verdict.IsUsable());
  EXPECT_EQ(verdict.Headline(), "GOOD");
  EXPECT_EQ(verdict.Report(), "GOOD\n");
}

TEST(VerdictTest, LevelIsTheWorstReasonAndNeverImproves) {
  Verdict verdict;
  verdict.Add(Reason(VerdictLevel::kGood, "note"));
  EXPECT_TRUE(verdict.IsGood());
  verdict.Add(Reason(VerdictLevel::kUsable, "few views"));
  EXPECT_EQ(verdict.level(), VerdictLevel::kUsable);
  EXPECT_TRUE(verdict.IsUsable());
  verdict.Add(Reason(VerdictLevel::kNotGoodEnough, "RMS too high"));
  verdict.Add(Reason(VerdictLevel::kGood, "another note"));
  EXPECT_EQ(verdict.level(), VerdictLevel::kNotGoodEnough);
  EXPECT_FALSE(verdict.IsUsable());
  EXPECT_EQ(verdict.Headline(), "NOT GOOD ENOUGH");
  EXPECT_EQ(verdict.reasons().size(), 4u);
}

TEST(VerdictTest, ReportListsWorstReasonsFirstKeepingTheirOrder) {
  Verdict verdict;
  verdict.Add(Reason(VerdictLevel::kGood, "a note"));
  verdict.Add(Reason(VerdictLevel::kNotGoodEnough, "first failure"));
  verdict.Add(Reason(VerdictLevel::kUsable, "a warning"));
  verdict.Add(Reason(VerdictLevel::kNotGoodEnough, "second failure"));
  EXPECT_EQ(verdict.Report(),
            "NOT GOOD ENOUGH\n  - first failure\n  - second failure\n  - a warning\n"
            "  - a note\n");
}

TEST(VerdictTest, MergeTakesEveryReasonOfTheOther) {
  Verdict part;
  part.Add(Reason(VerdictLevel::kUsable, "part"));
  Verdict whole;
  whole.Add(Reason(VerdictLevel::kGood, "whole"));
  whole.Merge(part);
  EXPECT_EQ(whole.level(), VerdictLevel::kUsable);
  ASSERT_EQ(whole.reasons().size(), 2u);
  EXPECT_EQ(whole.reasons()[1].message, "part");
}

TEST(VerdictTest, LevelNamesArePlainWords) {
  EXPECT_EQ(ToString(VerdictLevel::kGood), "good");
  EXPECT_EQ(ToString(VerdictLevel::kUsable), "usable");
  EXPECT_EQ(ToString(VerdictLevel::kNotGoodEnough), "not good enough");
}

}  // namespace
}  // namespace waymark::workflows
