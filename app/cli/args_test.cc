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
  EXPECT_NE(message_of({"--json=1", "--scenario", "a"}).find("takes no value"),
            std::string::npos);
}

}  // namespace
}  // namespace waymark::cli
