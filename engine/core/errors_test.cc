// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/errors.h"

#include <gtest/gtest.h>

#include <string>

namespace waymark {
namespace {

TEST(Errors, InvalidArgumentCarriesFileAndLine) {
  try {
    ThrowInvalidArgument("focal length must be positive");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("errors_test.cc:"), std::string::npos) << what;
    EXPECT_NE(what.find("focal length must be positive"), std::string::npos) << what;
    EXPECT_EQ(what.find('/'), std::string::npos) << "path should be shortened: " << what;
  }
}

TEST(Errors, BadInputKeepsTheLocationOutOfTheMessage) {
  try {
    ThrowBadInput("plate.json: rows: missing");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& error) {  // bad-input handlers catch it too
    EXPECT_STREQ(error.what(), "plate.json: rows: missing");
    const auto* bad = dynamic_cast<const BadInput*>(&error);
    ASSERT_NE(bad, nullptr);
    EXPECT_NE(bad->where().find("errors_test.cc:"), std::string::npos) << bad->where();
  }
}

TEST(Errors, RequirePassesAndFails) {
  EXPECT_NO_THROW(Require(true, "never shown"));
  EXPECT_THROW(Require(false, "shown"), std::invalid_argument);
}

TEST(Errors, EnvironmentErrorKeepsKindAndMessage) {
  const EnvironmentError error(EnvironmentKind::kDatabase, "database is locked");
  EXPECT_EQ(error.kind(), EnvironmentKind::kDatabase);
  EXPECT_STREQ(error.what(), "database is locked");
  EXPECT_EQ(ToString(EnvironmentKind::kCamera), "camera");
  EXPECT_EQ(ToString(EnvironmentKind::kFileSystem), "file system");
}

}  // namespace
}  // namespace waymark
