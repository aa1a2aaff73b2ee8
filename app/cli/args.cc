// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/cli/args.h"

#include <charconv>

#include "engine/core/errors.h"

namespace waymark::cli {

bool AsksForHelp(const std::vector<std::string>& args) {
  for (const std::string& arg : args) {
    if (arg == "--help" || arg == "-h") return true;
  }
  return false;
}

ParsedArgs::ParsedArgs(const std::vector<std::string>& args, const OptionSpec& spec) {
  // Before anything else: `--help` after a bad option still shows the usage.
  if (AsksForHelp(args)) throw HelpRequested();
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg.rfind("--", 0) != 0 || arg == "--") {
      positionals_.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::optional<std::string> inline_value;
    if (const auto eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    if (spec.flags.count(name) != 0) {
      if (inline_value) ThrowBadInput("option --" + name + " takes no value");
      flags_.insert(name);
    } else if (spec.with_value.count(name) != 0) {
      if (values_.count(name) != 0) ThrowBadInput("option --" + name + " given twice");
      if (inline_value) {
        values_[name] = *inline_value;
      } else if (i + 1 < args.size()) {
        values_[name] = args[++i];
      } else {
        ThrowBadInput("option --" + name + " needs a value");
      }
    } else {
      ThrowBadInput("unknown option --" + name);
    }
  }
}

bool ParsedArgs::Has(const std::string& name) const {
  return flags_.count(name) != 0 || values_.count(name) != 0;
}

std::optional<std::string> ParsedArgs::Value(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::string ParsedArgs::Required(const std::string& name) const {
  const auto value = Value(name);
  if (!value) ThrowBadInput("option --" + name + " is required");
  return *value;
}

std::optional<long long> ParsedArgs::Integer(const std::string& name) const {
  const auto value = Value(name);
  if (!value) return std::nullopt;
  long long parsed = 0;
  const auto* end = value->data() + value->size();
  const auto [ptr, ec] = std::from_chars(value->data(), end, parsed);
  if (ec != std::errc() || ptr != end) {
    ThrowBadInput("option --" + name + " expects an integer, got '" + *value + "'");
  }
  return parsed;
}

}  // namespace waymark::cli
