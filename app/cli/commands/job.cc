// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli job run --scenario S.json --kind pick|place|pick-place --db PATH ...`: one job on
// the simulated two-station cell of a scenario (workflows/sim_job_cell.h), with the calibrations
// and maps a technician made (the store's active stereo calibration, hand-eye and the stations'
// maps), through the job sessions (workflows/job_session.h), logged into the same store. Prints
// the job report and the simulator's true TCP error at pick and place (reference numbers), and
// writes the JSON result with --out. Exit 0 when the job succeeded, 1 when it failed, 2 on bad
// input.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <ostream>

#include "app/cli/args.h"
#include "app/cli/cli_output.h"
#include "app/cli/command.h"
#include "app/cli/commands/calibrate_commands.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/validation.h"
#include "engine/sim/scenario.h"
#include "engine/store/sqlite_store.h"
#include "engine/workflows/job_inputs.h"
#include "engine/workflows/sim_job.h"

namespace waymark::cli {
namespace {

constexpr const char* kUsage =
    "Usage: waymark-cli job run --scenario S.json --kind pick|place|pick-place [--db PATH]\n"
    "                           [--rig SERIAL] [--robot SERIAL] [--observer rendered|projected]\n"
    "                           [--width W --height H] [--seed N] [--support-points N]\n"
    "                           [--extrapolation none|thesis-linear|robust|learned]\n"
    "                           [--out R.json]\n"
    "Runs a job on the simulated cell of the scenario: its workstation is the place station (the\n"
    "part on its M2O markers), a pick station with a copy of the part and its markers (ids + 4,\n"
    "an M2M map) stands along the table. pick: at the pick station; place: at the place station\n"
    "(the part put into the gripper); pick-place: pick, the platform redocks at the place\n"
    "station (a new random base pose), place.\n"
    "  --scenario S.json  the scenario (resources/demo/scenario.json: the demo workstation)\n"
    "  --kind K           pick, place or pick-place\n"
    "  --db PATH          the store with the active stereo calibration, hand-eye and maps (M2M\n"
    "                     of \"pick station\", M2O of \"place station\"), and where the job is\n"
    "                     logged ('default' or absent: the default database)\n"
    "  --rig SERIAL       the camera rig (default: the only one with an active calibration)\n"
    "  --robot SERIAL     the robot (default: the only one with an active hand-eye for the rig)\n"
    "  --observer O       rendered (default: images rendered, markers detected) or projected\n"
    "                     (the markers' points projected with pixel noise: fast, no images)\n"
    "  --width W --height H  camera resolution (the stereo calibration's must match)\n"
    "  --seed N           the simulator's seed (robot errors, docking, noise)\n"
    "  --support-points N support points of the approach (default 15, thesis 5.8)\n"
    "  --extrapolation M  the extrapolation to offset 0 (default robust)\n"
    "  --out R.json       the job, its support points and the true TCP errors as JSON\n";

workflows::JobKind ParseKind(const std::string& text) {
  if (text == "pick") return workflows::JobKind::kPick;
  if (text == "place") return workflows::JobKind::kPlace;
  if (text == "pick-place") return workflows::JobKind::kPickPlace;
  ThrowBadInput("--kind: expected pick, place or pick-place, got '" + text + "'");
}

workflows::SimObserverKind ParseObserver(const std::string& text) {
  if (text == "rendered") return workflows::SimObserverKind::kRendered;
  if (text == "projected") return workflows::SimObserverKind::kProjected;
  ThrowBadInput("--observer: expected rendered or projected, got '" + text + "'");
}

servoing::ExtrapolationMethod ParseMethod(const std::string& text) {
  for (const auto m :
       {servoing::ExtrapolationMethod::kNone, servoing::ExtrapolationMethod::kThesisLinear,
        servoing::ExtrapolationMethod::kRobust, servoing::ExtrapolationMethod::kLearned}) {
    if (text == servoing::ToString(m)) return m;
  }
  ThrowBadInput("--extrapolation: expected none, thesis-linear, robust or learned, got '" + text +
                "'");
}

nlohmann::json PhaseJson(const workflows::JobPhase& p) {
  nlohmann::json points = nlohmann::json::array();
  for (const servoing::SupportPoint& sp : p.approach.support_points) {
    points.push_back({{"index", sp.index},
                      {"offset_mm", sp.offset_m * 1000.0},
                      {"markers_used", sp.markers_used},
                      {"base_from_object", PoseJson(sp.base_from_object)},
                      {"base_from_flange", PoseJson(sp.base_from_flange)},
                      {"detection_s", sp.detection_s},
                      {"motion_s", sp.motion_s}});
  }
  nlohmann::json j = {{"kind", workflows::ToString(p.kind)},
                      {"workstation", p.workstation},
                      {"status", workflows::ToString(p.status)},
                      {"message", p.message},
                      {"approach", servoing::ToString(p.approach.status)},
                      {"support_points", points},
                      {"gripper_holding", p.gripper_holding},
                      {"retreated", p.retreated},
                      {"steps_logged", p.steps_logged},
                      {"motion_s", p.approach.motion_s},
                      {"compute_s", p.approach.compute_s},
                      {"seconds", p.seconds}};
  if (p.job.IsValid()) j["job_id"] = p.job.value();
  const servoing::ExtrapolationResult& e = p.approach.extrapolation;
  if (e.ok) {
    j["extrapolation"] = {{"method", servoing::ToString(e.method)},
                          {"order", e.order},
                          {"base_from_object", PoseJson(e.base_from_object)}};
  }
  return j;
}

int RunJob(const ParsedArgs& args, CommandContext& context) {
  const std::filesystem::path scenario_file = args.Required("scenario");
  const workflows::JobKind kind = ParseKind(args.Required("kind"));
  workflows::SimJobOptions options;
  options.kind = kind;
  options.observer = ParseObserver(args.Value("observer").value_or("rendered"));
  if (const auto m = args.Value("extrapolation")) {
    options.job.approach.extrapolation.method = ParseMethod(*m);
  }
  if (const auto n = args.Integer("support-points")) {
    if (*n < 2 || *n > 100) {
      ThrowBadInput("--support-points: expected 2..100, got " + std::to_string(*n));
    }
    options.job.approach.support_points = static_cast<int>(*n);
  }
  workflows::SimJobCellOptions cell_options;
  const auto width = args.Integer("width");
  const auto height = args.Integer("height");
  if (width.has_value() != height.has_value()) {
    ThrowBadInput("--width and --height go together");
  }
  if (width) {
    if (*width < 64 || *height < 64 || *width > 10000 || *height > 10000) {
      ThrowBadInput("--width/--height: expected 64..10000 pixels, got " + std::to_string(*width) +
                    " x " + std::to_string(*height));
    }
    cell_options.width_px = static_cast<int>(*width);
    cell_options.height_px = static_cast<int>(*height);
  }
  if (const auto seed = args.Integer("seed")) {
    if (*seed < 0)
      ThrowBadInput("--seed: expected a non-negative integer, got " + std::to_string(*seed));
    cell_options.seed = static_cast<std::uint64_t>(*seed);
  }
  ThrowIfProblems("job options", options.Validate());
  if (!std::filesystem::is_regular_file(scenario_file)) {
    ThrowBadInput("--scenario: no such file '" + scenario_file.string() + "'");
  }
  const sim::Scenario scenario = sim::LoadScenario(scenario_file);
  const auto out_file = args.Value("out");

  // The technician's calibrations and maps (the active ones of the store).
  const auto store = OpenCliStore(args.Value("db"), /*create=*/false, /*read_only=*/false);
  const workflows::JobCalibration calibration = workflows::LoadActiveCalibration(
      *store, args.Value("rig").value_or(""), args.Value("robot").value_or(""));
  workflows::SimJobCell cell(scenario, cell_options);
  if (calibration.rig.left().width() != cell.cameras().Width() ||
      calibration.rig.left().height() != cell.cameras().Height()) {
    ThrowBadInput("the active stereo calibration of rig '" + calibration.rig_serial + "' is for " +
                  std::to_string(calibration.rig.left().width()) + " x " +
                  std::to_string(calibration.rig.left().height()) + " images, the cameras give " +
                  std::to_string(cell.cameras().Width()) + " x " +
                  std::to_string(cell.cameras().Height()) + ": set --width/--height to match");
  }
  workflows::SimJobInputs inputs;
  inputs.rig = calibration.rig;
  inputs.flange_from_camera = calibration.flange_from_camera;
  inputs.store = store.get();
  inputs.robot = calibration.robot;
  if (kind != workflows::JobKind::kPlace) {
    const workflows::JobMap m = workflows::LoadActiveMap(
        *store, cell.Station(workflows::JobStation::kPick).name, mapping::MapKind::kMarkerToMarker);
    inputs.pick_map = m.map;
    inputs.pick_map_id = m.id;
  }
  if (kind != workflows::JobKind::kPick) {
    const workflows::JobMap m =
        workflows::LoadActiveMap(*store, cell.Station(workflows::JobStation::kPlace).name,
                                 mapping::MapKind::kMarkerToObject);
    inputs.place_map = m.map;
    inputs.place_map_id = m.id;
  }

  StderrProgress progress(context.err);
  const workflows::SimJobRun run = workflows::RunSimJob(cell, inputs, options, {}, progress);
  progress.Finish();
  std::ostream& out = context.out;
  out << run.result.Report();
  out << "\nSimulator ground truth (reference only, not seen by the job):\n";
  nlohmann::json truth = nlohmann::json::array();
  for (const workflows::SimGripTruth& t : run.truth) {
    out << "  true TCP error at " << workflows::ToString(t.station) << ": " << Fixed(t.error_mm, 3)
        << " mm, " << Fixed(t.error_deg, 3) << " deg (x " << Fixed(t.error_xyz_mm.x(), 3) << ", y "
        << Fixed(t.error_xyz_mm.y(), 3) << ", z " << Fixed(t.error_xyz_mm.z(), 3)
        << " mm in the grasp frame)"
        << (t.station == workflows::JobStation::kPick
                ? (t.holding_after ? ", part gripped" : ", closed empty")
                : "")
        << "\n";
    truth.push_back(
        {{"station", workflows::ToString(t.station)},
         {"tcp_error_mm", t.error_mm},
         {"tcp_error_deg", t.error_deg},
         {"tcp_error_xyz_mm", {t.error_xyz_mm.x(), t.error_xyz_mm.y(), t.error_xyz_mm.z()}},
         {"holding_after", t.holding_after}});
  }
  if (run.truth.empty()) out << "  the gripper did not act\n";
  if (out_file) {
    nlohmann::json phases = nlohmann::json::array();
    for (const workflows::JobPhase& p : run.result.phases) phases.push_back(PhaseJson(p));
    std::vector<std::string> verdict;
    for (const workflows::VerdictReason& r : run.result.verdict.reasons()) {
      verdict.push_back(r.message);
    }
    const nlohmann::json json = {
        {"schema_version", 1},
        {"kind", workflows::ToString(kind)},
        {"status", workflows::ToString(run.result.status)},
        {"succeeded", run.result.succeeded()},
        {"message", run.result.message},
        {"observer", workflows::ToString(options.observer)},
        {"support_points", options.job.approach.support_points},
        {"extrapolation", servoing::ToString(options.job.approach.extrapolation.method)},
        {"verdict_level", std::string(workflows::ToString(run.result.verdict.level()))},
        {"verdict", verdict},
        {"phases", phases},
        {"dockings", run.dockings},
        {"motion_s", run.result.motion_s},
        {"compute_s", run.result.compute_s},
        {"seconds", run.result.seconds},
        {"stereo_calibration_id", calibration.stereo_id.value()},
        {"hand_eye_calibration_id", calibration.hand_eye_id.value()},
        {"simulator_truth", truth}};
    WriteJson(*out_file, json);
    out << "\nwrote " << *out_file << "\n";
  }
  if (!run.result.succeeded()) {
    context.err << "waymark-cli job run: " << run.result.message << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

int RunJobCommand(const std::vector<std::string>& raw, CommandContext& context) {
  const ParsedArgs args(
      raw, OptionSpec{{"scenario", "kind", "db", "rig", "robot", "observer", "width", "height",
                       "seed", "support-points", "extrapolation", "out"},
                      {}});
  if (args.positionals().empty()) ThrowBadInput("job needs a subcommand: run");
  if (args.positionals()[0] != "run") {
    ThrowBadInput("job: unknown subcommand '" + args.positionals()[0] + "' (expected run)");
  }
  if (args.positionals().size() != 1) ThrowBadInput("job run takes no extra arguments");
  return RunJob(args, context);
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"job", "run a pick, place or pick-place job on the simulated cell", kUsage, RunJobCommand});

}  // namespace
}  // namespace waymark::cli
