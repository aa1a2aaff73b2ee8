// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Small, strict parser for subcommand arguments: positionals and `--name value` / `--flag`
// options. Unknown options, missing values and repeated options throw std::invalid_argument
// with the option's name, so the CLI exits with status 2 and a message that says what to fix.
// `--help` and `-h` are understood by every command at any depth: they throw HelpRequested,
// and main prints the command's usage with exit status 0.

#include <exception>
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

// Thrown by ParsedArgs for `--help` or `-h`: the caller wants the usage, not a run.
class HelpRequested : public std::exception {
 public:
  const char* what() const noexcept override { return "help requested"; }
};

// True when any argument is `--help` or `-h` (main checks this before running a command, so a
// command does no work and needs no other argument when its usage is asked for).
bool AsksForHelp(const std::vector<std::string>& args);

class ParsedArgs {
 public:
  // Throws HelpRequested for `--help` / `-h` (wherever they stand), BadInput for bad options.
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
