// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/cli/args.h"

#include <gtest/gtest.h>

namespace waymark::cli {
namespace {

const OptionSpec kSpec{{"scenario", "seed"}, {"json"}};

TEST(Args, PositionalsValuesAndFlags) {
  const ParsedArgs args({"render", "--scenario", "s.json", "--json", "--seed=7"}, kSpec);
  EXPECT_EQ(args.positionals(), std::vector<std::string>{"render"});
  EXPECT_EQ(args.Required("scenario"), "s.json");
  EXPECT_TRUE(args.Has("json"));
  EXPECT_EQ(args.Integer("seed"), 7);
  EXPECT_FALSE(args.Value("out").has_value());
}

TEST(Args, BadInputNamesTheOption) {
  auto message_of = [](const std::vector<std::string>& a) -> std::string {
    try {
      const ParsedArgs parsed(a, kSpec);
      (void)parsed.Integer("seed");
      (void)parsed.Required("scenario");
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message_of({"--bogus"}).find("unknown option --bogus"), std::string::npos);
  EXPECT_NE(message_of({"--scenario"}).find("--scenario needs a value"), std::string::npos);
  EXPECT_NE(message_of({"--scenario", "a", "--scenario", "b"}).find("given twice"),
            std::string::npos);
  EXPECT_NE(message_of({"--scenario", "a", "--seed", "x1"}).find("expects an integer"),
            std::string::npos);
  EXPECT_NE(message_of({}).find("--scenario is required"), std::string::npos);
  EXPECT_NE(message_of({"--json=1", "--scenario", "a"}).find("takes no value"), std::string::npos);
}

// --help and -h anywhere, even beside unknown options or without required ones, ask for the
// usage instead of failing with "unknown option --help".
TEST(Args, HelpIsUnderstoodAtAnyPosition) {
  EXPECT_THROW(ParsedArgs({"--help"}, kSpec), HelpRequested);
  EXPECT_THROW(ParsedArgs({"render", "--scenario", "s.json", "-h"}, kSpec), HelpRequested);
  EXPECT_THROW(ParsedArgs({"--bogus", "--help"}, kSpec), HelpRequested);
  EXPECT_THROW(ParsedArgs({"stereo", "--help", "--seed"}, kSpec), HelpRequested);
  EXPECT_TRUE(AsksForHelp({"stereo", "--help"}));
  EXPECT_TRUE(AsksForHelp({"-h"}));
  EXPECT_FALSE(AsksForHelp({"stereo", "--helpful", "h", "--scenario=--help"}));
  EXPECT_FALSE(AsksForHelp({}));
  EXPECT_NO_THROW(
      ParsedArgs({"--helpful-name-is-not-help"}, OptionSpec{{}, {"helpful-name-is-not-help"}}));
}

}  // namespace
}  // namespace waymark::cli
