// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/cli/command.h"

#include <cstdio>
#include <cstdlib>

namespace waymark::cli {
namespace {

// Function-local static: safe to use from other files' static initialisers.
std::map<std::string, Command>& Registry() {
  static std::map<std::string, Command> registry;
  return registry;
}

}  // namespace

bool RegisterCommand(Command command) {
  auto& registry = Registry();
  if (registry.count(command.name) != 0) {
    std::fprintf(stderr, "waymark-cli: command '%s' registered twice\n", command.name.c_str());
    std::abort();
  }
  std::string name = command.name;
  registry.emplace(std::move(name), std::move(command));
  return true;
}

const std::map<std::string, Command>& RegisteredCommands() { return Registry(); }

}  // namespace waymark::cli
