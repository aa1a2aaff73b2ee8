// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/id.h"

#include <gtest/gtest.h>

#include <type_traits>
#include <unordered_set>

namespace waymark {
namespace {

struct MarkerTag;
struct WorkstationTag;
using MarkerId = Id<MarkerTag>;
using WorkstationId = Id<WorkstationTag>;

TEST(Id, DefaultIsInvalidAndValuesCompare) {
  EXPECT_FALSE(MarkerId().IsValid());
  EXPECT_TRUE(MarkerId(5).IsValid());
  EXPECT_EQ(MarkerId(5), MarkerId(5));
  EXPECT_LT(MarkerId(4), MarkerId(5));
  EXPECT_NE(MarkerId(4), MarkerId(5));
}

TEST(Id, DifferentTagsAreDifferentTypes) {
  static_assert(!std::is_convertible_v<MarkerId, WorkstationId>);
  static_assert(!std::is_convertible_v<std::int64_t, MarkerId>, "construction is explicit");
  SUCCEED();
}

TEST(Id, Hashable) {
  std::unordered_set<MarkerId> ids{MarkerId(1), MarkerId(2), MarkerId(1)};
  EXPECT_EQ(ids.size(), 2u);
}

}  // namespace
}  // namespace waymark
