// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Subcommand registry of waymark-cli. Each file in commands/ defines one command and registers
// it with a namespace-scope `const bool kRegistered = RegisterCommand({...});`.
// Exit status (DESIGN.md): 0 success, 2 bad input (message names file/field/expectation),
// 1 failure.

#include <functional>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

namespace waymark::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

struct CommandContext {
  std::ostream& out;
  std::ostream& err;
};

struct Command {
  std::string name;     // "demo", "sim", "experiment"
  std::string summary;  // one line for --help
  std::string usage;    // full usage text for `waymark-cli NAME [SUB ...] --help` (main prints it
                        // for --help or -h anywhere after NAME; the command never sees them)
  // Arguments after the command name. Throws std::invalid_argument for bad input.
  std::function<int(const std::vector<std::string>& args, CommandContext& context)> run;
};

// Returns true; aborts the program on a duplicate name (a programming error).
bool RegisterCommand(Command command);
const std::map<std::string, Command>& RegisteredCommands();

}  // namespace waymark::cli
