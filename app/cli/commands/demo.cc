// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli demo`: the headless demo, README command 1 without a display. The whole teach-free
// set-up and a pick/place on the simulated demo workstation through the sessions the GUI drives
// (workflows::SimSetupChain, engine/workflows/setup_chain.h): stereo calibration, hand-eye, map
// creation, pick/place with a platform redocking, each saved into the store (default:
// store::DefaultDatabasePath()). Progress on stderr; each step's verdict on stdout, then the true
// TCP error at pick and place (simulator ground truth); --json for the same as JSON.

#include <charconv>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <tuple>
#include <utility>

#include "app/cli/args.h"
#include "app/cli/cli_output.h"
#include "app/cli/command.h"
#include "app/cli/commands/calibrate_commands.h"
#include "app/common/demo_workstation.h"
#include "app/common/resources.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/validation.h"
#include "engine/core/version.h"
#include "engine/sim/scenario.h"
#include "engine/store/store.h"
#include "engine/workflows/setup_chain.h"

namespace waymark::cli {
namespace {

using workflows::ChainStepResult;
using workflows::ChainStepStatus;

constexpr const char* kUsage =
    "Usage: waymark-cli demo [--workstation FILE] [--db PATH] [--seed N] [--quick]\n"
    "                        [--resolution WxH] [--json]\n"
    "The teach-free set-up and a pick/place on the simulated demo workstation, through the\n"
    "sessions the GUI uses: 1. stereo calibration (rendered plate views), 2. hand-eye (the\n"
    "simulated UR10 drives the automatic poses), 3. the M2M map of the pick station and 4. the\n"
    "M2O map of the place station, 5. pick/place with a platform redocking between them. Each\n"
    "step is saved into the store and its verdict printed; last, the true TCP error at pick and\n"
    "place (simulator ground truth). A step this build lacks says so.\n"
    "  --workstation FILE  workstation description (default: resources/demo/workstation.json)\n"
    "  --db PATH           the store to save into (default: the default database, as\n"
    "                      `waymark-cli db`; 'default' names it too)\n"
    "  --seed N            scenario seed: robot errors, noise, placements (default: the\n"
    "                      scenario's)\n"
    "  --quick             a quicker run: fewer stereo views, hand-eye poses and support points\n"
    "  --resolution WxH    camera image size (default 1280x1024; the scenario's aspect ratio;\n"
    "                      below it the part's detection fails the M2O map)\n"
    "  --json              print the result as JSON on stdout instead of the text\n";

// The default run's settings: a few minutes at most on two cores (README command 1). Half the
// sensor's side: below it the part's detection (SBM-ECT) fails too often for the M2O map (at
// 960 x 768 it is not found at the start pose, at 640 x 512 no view passes its checks).
constexpr int kDefaultWidth = 1280;
constexpr int kDefaultHeight = 1024;
constexpr int kQuickWidth = 1280;
constexpr int kQuickHeight = 1024;

// "WxH" -> width, height; BadInput naming the option otherwise.
std::pair<int, int> ParseResolution(const std::string& text) {
  const auto x = text.find('x');
  int w = 0;
  int h = 0;
  const auto parse = [](std::string_view s, int& v) {
    const auto [end, error] = std::from_chars(s.data(), s.data() + s.size(), v);
    return error == std::errc() && end == s.data() + s.size() && !s.empty();
  };
  if (x == std::string::npos || !parse(std::string_view(text).substr(0, x), w) ||
      !parse(std::string_view(text).substr(x + 1), h)) {
    ThrowBadInput("--resolution: expected WIDTHxHEIGHT in pixels (e.g. 1280x1024), got '" + text +
                  "'");
  }
  return {w, h};
}

workflows::SetupChainOptions ChainOptions(const ParsedArgs& args) {
  workflows::SetupChainOptions o;
  const bool quick = args.Has("quick");
  o.width_px = quick ? kQuickWidth : kDefaultWidth;
  o.height_px = quick ? kQuickHeight : kDefaultHeight;
  if (quick) {
    o.stereo_views = 12;  // 10 views must be used in both cameras
    o.hand_eye_poses = 8;
    o.map_views = 6;  // the M2O map needs two views that pass every detection check
    o.map_grabs_per_view = 2;
    // 5 support points (350 -> 250 mm) left only two pick-station markers in view at the last
    // one, and the M2M map's check dropped both as inconsistent (seed 1): keep the default 7.
  }
  if (const auto r = args.Value("resolution")) {
    std::tie(o.width_px, o.height_px) = ParseResolution(*r);
  }
  std::vector<std::string> problems;
  for (const std::string& p : o.Validate()) {
    // Only the image size comes from the person here: name the option.
    problems.push_back(p.rfind("width_px", 0) == 0 || p.rfind("height_px", 0) == 0
                           ? "--resolution (" + p + ")"
                           : p);
  }
  ThrowIfProblems("demo options", problems);
  return o;
}

std::string Number(double value) {
  if (value == std::round(value) && std::abs(value) < 1e6) {
    return std::to_string(static_cast<long long>(value));  // counts
  }
  const double a = std::abs(value);
  return Fixed(value, a >= 100.0 ? 1 : a >= 1.0 ? 2 : a >= 0.01 ? 3 : 4);
}

std::string NumbersLine(const std::vector<workflows::ChainNumber>& numbers) {
  std::vector<std::string> parts;
  for (const auto& n : numbers) parts.push_back(n.label + " " + Number(n.value));
  return Join(parts, ", ");
}

std::string Headline(const ChainStepResult& step) {
  switch (step.status) {
    case ChainStepStatus::kDone:
      return step.verdict.Headline();
    case ChainStepStatus::kFailed:
      return "FAILED";
    case ChainStepStatus::kNotInBuild:
      return "NOT IN THIS BUILD";
    case ChainStepStatus::kSkipped:
      return "SKIPPED";
  }
  return "?";
}

void PrintStep(std::ostream& out, const ChainStepResult& step) {
  const int number = static_cast<int>(step.step) + 1;
  out << "\nStep " << number << " of " << workflows::kChainSteps << ", "
      << workflows::ToString(step.step) << ": " << Headline(step) << "\n";
  if (!step.numbers.empty()) out << "  " << NumbersLine(step.numbers) << "\n";
  for (const auto& r : step.verdict.reasons()) {
    out << "  - " << r.message << "\n";
  }
  if (!step.message.empty()) out << "  " << step.message << "\n";
  if (!step.saved.empty()) out << "  saved as " << step.saved << "\n";
  if (!step.reference.empty()) {
    out << "  reference (simulator truth): " << NumbersLine(step.reference) << "\n";
  }
  if (step.status == ChainStepStatus::kDone || step.status == ChainStepStatus::kFailed) {
    out << "  (" << Fixed(step.seconds, 1) << " s)\n";
  }
}

const ChainStepResult* FindStep(const workflows::SetupChainResult& result,
                                workflows::ChainStep which) {
  for (const auto& s : result.steps) {
    if (s.step == which) return &s;
  }
  return nullptr;
}

const workflows::ChainNumber* FindNumber(const std::vector<workflows::ChainNumber>& numbers,
                                         const std::string& key) {
  for (const auto& n : numbers) {
    if (n.key == key) return &n;
  }
  return nullptr;
}

// The closing lines: the true TCP error at pick and place, or why there is none.
void PrintTcpError(std::ostream& out, const workflows::SetupChainResult& result) {
  const ChainStepResult* job = FindStep(result, workflows::ChainStep::kPickPlace);
  out << "\nTrue TCP error (simulator ground truth, never seen by the job):\n";
  bool any = false;
  for (const std::string at : {"pick", "place"}) {
    const std::string key = "tcp_error_" + at;
    const auto* mm = job ? FindNumber(job->reference, key + "_mm") : nullptr;
    if (mm == nullptr) continue;
    any = true;
    const auto value = [&](const std::string& suffix) {
      const auto* n = FindNumber(job->reference, key + suffix);
      return n ? Fixed(n->value, 3) : std::string("?");
    };
    out << "  at " << at << ": " << Fixed(mm->value, 3) << " mm, " << value("_deg") << " deg (x "
        << value("_x_mm") << ", y " << value("_y_mm") << ", z " << value("_z_mm")
        << " mm in the grasp frame)\n";
  }
  if (!any) {
    out << "  none: the pick/place " << (job ? workflows::ToString(job->status) : "did not run")
        << (job && !job->message.empty() ? " (" + job->message + ")" : "")
        << ", so the gripper did not act\n";
  }
}

nlohmann::json NumbersJson(const std::vector<workflows::ChainNumber>& numbers) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& n : numbers) j[n.key] = n.value;
  return j;
}

nlohmann::json ResultJson(const workflows::SetupChainResult& result,
                          const app::DemoWorkstation& workstation,
                          const workflows::SetupChainOptions& options, std::uint64_t seed,
                          const std::filesystem::path& database) {
  nlohmann::json steps = nlohmann::json::array();
  for (const ChainStepResult& s : result.steps) {
    nlohmann::json j = {{"step", workflows::ToString(s.step)},
                        {"status", workflows::ToString(s.status)},
                        {"in_build", s.status != ChainStepStatus::kNotInBuild},
                        {"ok", s.Ok()},
                        {"message", s.message},
                        {"numbers", NumbersJson(s.numbers)},
                        {"reference", NumbersJson(s.reference)},
                        {"seconds", s.seconds}};
    if (s.status == ChainStepStatus::kDone) {
      j["verdict"] = VerdictJson(s.verdict);
      j["headline"] = s.verdict.Headline();
    }
    if (s.saved_id != 0) j["saved"] = {{"what", s.saved}, {"id", s.saved_id}};
    steps.push_back(j);
  }
  const ChainStepResult* job = FindStep(result, workflows::ChainStep::kPickPlace);
  nlohmann::json tcp = nullptr;
  if (job != nullptr && job->status == ChainStepStatus::kDone) tcp = NumbersJson(job->reference);
  return {{"schema_version", 1},
          {"kind", "demo"},
          {"version", VersionString()},
          {"workstation", workstation.name},
          {"database", database.string()},
          {"resolution_px", {options.width_px, options.height_px}},
          {"seed", seed},
          {"steps", steps},
          {"true_tcp_error", tcp},
          {"ok", result.Ok()},
          {"seconds", result.seconds}};
}

int RunDemo(const std::vector<std::string>& raw_args, CommandContext& context) {
  const ParsedArgs args(raw_args,
                        OptionSpec{{"workstation", "db", "seed", "resolution"}, {"quick", "json"}});
  if (!args.positionals().empty()) {
    ThrowBadInput("demo takes no positional arguments, got '" + args.positionals()[0] + "'");
  }
  const auto file =
      args.Value("workstation")
          .value_or((app::ResourceDirectory() / "demo" / "workstation.json").string());
  const app::DemoWorkstation workstation = app::LoadDemoWorkstation(file);
  const workflows::SetupChainOptions options = ChainOptions(args);
  sim::Scenario scenario = sim::LoadScenario(workstation.scenario_file);
  if (const auto seed = args.Integer("seed")) {
    if (*seed < 0) ThrowBadInput("--seed must be >= 0, got " + std::to_string(*seed));
    scenario.seed = static_cast<std::uint64_t>(*seed);
  }
  const auto db = args.Value("db");
  if (db && db->empty()) ThrowBadInput("--db needs a path (or 'default')");
  const std::filesystem::path database =
      !db || *db == "default" ? store::DefaultDatabasePath() : std::filesystem::path(*db);
  const auto store = OpenCliStore(db, /*create=*/true, /*read_only=*/false);
  const bool json = args.Has("json");

  std::ostream& out = context.out;
  if (!json) {
    out << "Waymark " << VersionString() << " (headless demo): the teach-free set-up and a "
        << "pick/place on the simulated demo workstation\n\n"
        << app::Summarize(workstation) << "\nHardware: simulated cameras (" << options.width_px
        << " x " << options.height_px
        << ") and robot (UR10 with the scenario's kinematic errors), seed " << scenario.seed
        << ".\nStore: " << database.string() << "\n";
  }
  StderrProgress progress(context.err);
  workflows::SimSetupChain chain(std::move(scenario), *store, options);
  const workflows::SetupChainResult result =
      chain.Run({}, progress, [&](const ChainStepResult& step) {
        if (!json) {
          PrintStep(out, step);
          out.flush();
        }
      });
  progress.Finish();
  if (json) {
    out << ResultJson(result, workstation, options, chain.scenario().seed, database).dump(2)
        << "\n";
  } else {
    PrintTcpError(out, result);
    int done = 0, missing = 0;
    for (const auto& s : result.steps) {
      done += s.Ok() ? 1 : 0;
      missing += s.status == ChainStepStatus::kNotInBuild ? 1 : 0;
    }
    out << "\nDemo finished in " << Fixed(result.seconds, 1) << " s: " << done << " of "
        << workflows::kChainSteps << " steps done with a usable result";
    if (missing > 0) out << ", " << missing << " not in this build";
    out << ".\n";
  }
  // A step that ran and failed is a failure; a step this build lacks is not (it says so).
  for (const auto& s : result.steps) {
    if (s.status == ChainStepStatus::kFailed ||
        (s.status == ChainStepStatus::kDone && !s.verdict.IsUsable())) {
      return kExitFailure;
    }
  }
  return kExitOk;
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"demo", "run the headless demo: the set-up and a pick/place on the simulated workstation",
     kUsage, RunDemo});

}  // namespace
}  // namespace waymark::cli
