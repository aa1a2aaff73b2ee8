// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli demo`: the headless demo. For now it prints the version, the versions of the
// libraries this build uses, and the demo workstation's summary.

#include <ostream>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "app/common/demo_workstation.h"
#include "app/common/resources.h"
#include "engine/core/errors.h"
#include "engine/core/version.h"

namespace waymark::cli {
namespace {

int RunDemo(const std::vector<std::string>& raw_args, CommandContext& context) {
  const ParsedArgs args(raw_args, OptionSpec{{"workstation"}, {}});
  if (!args.positionals().empty()) {
    ThrowBadInput("demo takes no positional arguments, got '" + args.positionals()[0] + "'");
  }
  const auto file =
      args.Value("workstation")
          .value_or((app::ResourceDirectory() / "demo" / "workstation.json").string());
  const app::DemoWorkstation workstation = app::LoadDemoWorkstation(file);

  context.out << "Waymark " << VersionString() << " (headless demo)\n\nBuilt with:\n";
  for (const auto& [library, version] : DependencyVersions()) {
    context.out << "  " << library << ": " << version << "\n";
  }
  context.out << "\n" << app::Summarize(workstation);
  context.out << "\nHardware: simulated cameras and robot (no hardware configured).\n";
  return kExitOk;
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"demo", "run the headless demo on the simulated demo workstation",
     "Usage: waymark-cli demo [--workstation FILE]\n"
     "Prints the version, the build's library versions and the demo workstation summary.\n"
     "  --workstation FILE  workstation description (default: resources/demo/workstation.json)",
     RunDemo});

}  // namespace
}  // namespace waymark::cli
