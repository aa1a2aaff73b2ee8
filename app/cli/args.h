// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Small, strict parser for subcommand arguments: positionals and `--name value` / `--flag`
// options. Unknown options, missing values and repeated options throw std::invalid_argument
// with the option's name, so the CLI exits with status 2 and a message that says what to fix.

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace waymark::cli {

struct OptionSpec {
  std::set<std::string> with_value;  // e.g. {"scenario", "out", "seed"}
  std::set<std::string> flags;       // e.g. {"json", "help"}
};

class ParsedArgs {
 public:
  ParsedArgs(const std::vector<std::string>& args, const OptionSpec& spec);

  const std::vector<std::string>& positionals() const { return positionals_; }
  bool Has(const std::string& name) const;
  std::optional<std::string> Value(const std::string& name) const;
  // Throws std::invalid_argument("--name is required ...") when absent.
  std::string Required(const std::string& name) const;
  // Parses an integer option; throws naming the option when it is not an integer.
  std::optional<long long> Integer(const std::string& name) const;

 private:
  std::vector<std::string> positionals_;
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
};

}  // namespace waymark::cli
