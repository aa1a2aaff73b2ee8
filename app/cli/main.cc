// SPDX-License-Identifier: GPL-3.0-or-later
// waymark-cli: the headless face of Waymark. `waymark-cli --help` lists the registered
// subcommands; each lives in commands/ and registers itself.

#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "engine/core/errors.h"
#include "engine/core/log.h"
#include "engine/core/version.h"

namespace {

void PrintHelp(std::ostream& out) {
  out << "waymark-cli " << waymark::VersionString()
      << " — teach-free setup and pick/place for mobile manipulators (headless)\n\n"
      << "Usage: waymark-cli [--help] [--version] COMMAND [ARGS...]\n\n"
      << "Commands:\n";
  for (const auto& [name, command] : waymark::cli::RegisteredCommands()) {
    out << "  " << name << std::string(name.size() < 14 ? 14 - name.size() : 1, ' ')
        << command.summary << "\n";
  }
  out << "\n`waymark-cli COMMAND --help` shows a command's options.\n"
      << "Exit status: 0 success, 1 failure, 2 bad input.\n";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace waymark::cli;
  const std::vector<std::string> args(argv + 1, argv + argc);
  CommandContext context{std::cout, std::cerr};
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    PrintHelp(std::cout);
    return args.empty() ? kExitBadInput : kExitOk;
  }
  if (args[0] == "--version") {
    std::cout << "waymark " << waymark::VersionString() << "\n";
    return kExitOk;
  }
  const auto& commands = RegisteredCommands();
  const auto it = commands.find(args[0]);
  if (it == commands.end()) {
    std::cerr << "waymark-cli: unknown command '" << args[0]
              << "'. Run `waymark-cli --help` for the list of commands.\n";
    return kExitBadInput;
  }
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  // `waymark-cli COMMAND [SUBCOMMAND ...] --help` at any depth: the usage, nothing run.
  if (AsksForHelp(rest)) {
    std::cout << it->second.usage << "\n";
    return kExitOk;
  }
  try {
    return it->second.run(rest, context);
  } catch (const HelpRequested&) {
    // Not reached from the command line (checked above); a command's own ParsedArgs use that
    // meets --help still shows the usage rather than failing.
    std::cout << it->second.usage << "\n";
    return kExitOk;
  } catch (const waymark::BadInput& error) {
    // The person reads the message; where it was raised goes to the log (debug level).
    waymark::LogDebug("cli", error.where() + ": " + error.what());
    std::cerr << "waymark-cli " << args[0] << ": " << error.what() << "\n"
              << "Run `waymark-cli " << args[0] << " --help` for usage.\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& error) {
    std::cerr << "waymark-cli " << args[0] << ": " << error.what() << "\n"
              << "Run `waymark-cli " << args[0] << " --help` for usage.\n";
    return kExitBadInput;
  } catch (const waymark::EnvironmentError& error) {
    std::cerr << "waymark-cli " << args[0] << ": " << ToString(error.kind())
              << " error: " << error.what() << "\n";
    return kExitFailure;
  } catch (const std::exception& error) {
    std::cerr << "waymark-cli " << args[0] << ": failed: " << error.what() << "\n";
    return kExitFailure;
  }
}
