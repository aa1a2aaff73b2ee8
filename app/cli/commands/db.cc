// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli db ...`: look after the store — information with the calibration history, a full
// check, an online backup, map export/import as JSON and the explicit image garbage collection.

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "app/cli/commands/calibrate_commands.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/store/map_exchange.h"
#include "engine/store/sqlite_store.h"

namespace waymark::cli {

std::unique_ptr<store::Store> OpenCliStore(const std::optional<std::string>& explicit_path,
                                           bool create, bool read_only) {
  if (explicit_path && explicit_path->empty()) ThrowBadInput("--db needs a path");
  const bool by_default = !explicit_path || *explicit_path == "default";
  const std::filesystem::path path =
      by_default ? store::DefaultDatabasePath() : std::filesystem::path(*explicit_path);
  if (create && by_default && !read_only) {
    // The default location is ours to create; an explicit --db directory must exist.
    std::error_code error;
    std::filesystem::create_directories(path.parent_path(), error);
  }
  store::SqliteStoreOptions options;
  options.read_only = read_only;
  options.create_if_missing = create && !read_only;
  return store::OpenSqliteStore(path, options);
}

namespace {

constexpr const char* kUsage =
    "Usage: waymark-cli db [--db PATH] [--read-only] SUBCOMMAND ...\n"
    "  info [--json]             schema version, sizes, record counts and the calibration\n"
    "                            history (stereo and hand-eye, per rig, newest first)\n"
    "  check                     integrity_check, foreign keys and image files (exit 1 on "
    "problems)\n"
    "  backup DEST               online backup to the new file DEST (+ DEST.images/)\n"
    "  export-map ID [--json] [--out FILE]\n"
    "                            the map as a JSON document (stdout unless --out)\n"
    "  import-map FILE           add a map exported by export-map; prints its new id\n"
    "  gc-images [--min-age-hours H]\n"
    "                            delete image files nothing refers to (default H = 24)\n"
    "  --db PATH   the database (default, or `default`: $XDG_DATA_HOME/waymark/waymark.db, else\n"
    "              ~/.local/share/waymark/waymark.db)\n"
    "  --read-only open the database read-only (SQLite mode=ro), e.g. on a read-only medium";

std::int64_t ParseId(const std::string& text, const std::string& what) {
  std::int64_t value = 0;
  const auto* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || value <= 0) {
    ThrowBadInput(what + " must be a positive integer, got '" + text + "'");
  }
  return value;
}

void RequirePositionals(const std::vector<std::string>& positionals, std::size_t count,
                        const std::string& usage) {
  if (positionals.size() != count) {
    ThrowBadInput("expected `db " + usage + "`, got " + std::to_string(positionals.size() - 1) +
                  " argument(s) after '" + positionals[0] + "'");
  }
}

std::unique_ptr<store::Store> OpenStore(const ParsedArgs& args, bool create) {
  return OpenCliStore(args.Value("db"), create, args.Has("read-only"));
}

// One calibration of the history, whatever its kind.
struct HistoryEntry {
  std::string kind;  // "stereo", "hand-eye"
  std::int64_t id = 0;
  std::string created;
  bool active = false;
  std::string figures;  // plain text: the calibration's quality figures
  nlohmann::json json;
};

// Per rig (and robot for hand-eye): every calibration, newest first, from the Store API.
std::vector<std::pair<std::string, std::vector<HistoryEntry>>> History(store::Store& s) {
  std::vector<std::pair<std::string, std::vector<HistoryEntry>>> out;
  const auto robots = s.Robots();
  for (const store::CameraRigRecord& rig : s.CameraRigs()) {
    std::vector<HistoryEntry> entries;
    for (const store::StereoCalibrationRecord& c : s.StereoCalibrationHistory(rig.id)) {
      const std::string created = store::FormatUtc(c.created);
      const auto accepted =
          std::count_if(c.views.begin(), c.views.end(), [](const auto& v) { return v.accepted; });
      entries.push_back({"stereo",
                         c.id.value(),
                         created,
                         c.active,
                         "RMS " + Fixed(c.rms_px, 3) + " px, rectification (epipolar RMS) " +
                             Fixed(c.epipolar_rms_px, 3) + " px, " + std::to_string(accepted) +
                             " of " + std::to_string(c.views.size()) + " views accepted",
                         {{"kind", "stereo"},
                          {"id", c.id.value()},
                          {"created_utc", created},
                          {"active", c.active},
                          {"rms_px", c.rms_px},
                          {"epipolar_rms_px", c.epipolar_rms_px},
                          {"views", c.views.size()},
                          {"views_accepted", accepted},
                          {"notes", c.notes}}});
    }
    for (const store::RobotRecord& robot : robots) {
      for (const store::HandEyeCalibrationRecord& c : s.HandEyeHistory(robot.id, rig.id)) {
        const std::string created = store::FormatUtc(c.created);
        entries.push_back({"hand-eye",
                           c.id.value(),
                           created,
                           c.active,
                           "robot " + robot.serial + ", " +
                               (c.method.empty() ? "" : c.method + ", ") + "translation RMS " +
                               Fixed(c.translation_rms_mm, 3) + " mm, rotation RMS " +
                               Fixed(c.rotation_rms_deg, 4) + " deg, " +
                               std::to_string(c.views.size()) + " views",
                           {{"kind", "hand-eye"},
                            {"id", c.id.value()},
                            {"created_utc", created},
                            {"active", c.active},
                            {"robot", robot.serial},
                            {"method", c.method},
                            {"translation_rms_mm", c.translation_rms_mm},
                            {"rotation_rms_deg", c.rotation_rms_deg},
                            {"views", c.views.size()}}});
      }
    }
    std::stable_sort(
        entries.begin(), entries.end(),
        [](const HistoryEntry& a, const HistoryEntry& b) { return a.created > b.created; });
    if (!entries.empty()) out.emplace_back(rig.serial, std::move(entries));
  }
  return out;
}

int RunInfo(const ParsedArgs& args, CommandContext& context) {
  auto store = OpenStore(args, false);
  const store::StoreInfo info = store->Info();
  if (args.Has("json")) {
    nlohmann::json j = {{"database", info.database_path.string()},
                        {"image_directory", info.image_directory.string()},
                        {"schema_version", info.schema_version},
                        {"sqlite_version", info.sqlite_version},
                        {"journal_mode", info.journal_mode},
                        {"size_bytes", info.page_size * info.page_count},
                        {"workstations", info.workstations},
                        {"maps", info.maps},
                        {"observations", info.observations},
                        {"stereo_calibrations", info.stereo_calibrations},
                        {"hand_eye_calibrations", info.hand_eye_calibrations},
                        {"jobs", info.jobs},
                        {"job_steps", info.job_steps},
                        {"images", info.images},
                        {"image_bytes", info.image_bytes}};
    nlohmann::json history = nlohmann::json::array();
    for (const auto& [rig, entries] : History(*store)) {
      nlohmann::json calibrations = nlohmann::json::array();
      for (const HistoryEntry& e : entries) calibrations.push_back(e.json);
      history.push_back({{"rig", rig}, {"calibrations", calibrations}});
    }
    j["calibration_history"] = history;
    context.out << j.dump(2) << "\n";
    return kExitOk;
  }
  context.out << "database:        " << info.database_path.string() << "\n"
              << "images:          " << info.image_directory.string() << "\n"
              << "schema version:  " << info.schema_version << " (SQLite " << info.sqlite_version
              << ", journal " << info.journal_mode << ")\n"
              << "size:            " << info.page_size * info.page_count << " bytes\n"
              << "workstations:    " << info.workstations << "\n"
              << "maps:            " << info.maps << " (" << info.observations << " observations)\n"
              << "calibrations:    " << info.stereo_calibrations << " stereo, "
              << info.hand_eye_calibrations << " hand-eye\n"
              << "jobs:            " << info.jobs << " (" << info.job_steps << " steps)\n"
              << "image files:     " << info.images << " (" << info.image_bytes << " bytes)\n";
  const auto history = History(*store);
  if (!history.empty()) context.out << "calibration history (per rig, newest first):\n";
  for (const auto& [rig, entries] : history) {
    context.out << "  rig " << rig << ":\n";
    for (const HistoryEntry& e : entries) {
      context.out << "    " << e.kind << " " << e.id << "  " << e.created << "  " << e.figures
                  << (e.active ? "  [active]" : "") << "\n";
    }
  }
  return kExitOk;
}

int RunCheck(const ParsedArgs& args, CommandContext& context) {
  auto store = OpenStore(args, false);
  const store::CheckReport report = store->Check();
  context.out << report.Summary() << "\n";
  if (!report.ok) {
    context.err << "waymark-cli db check: the database has problems; restore it from a backup "
                   "(`waymark-cli db backup` makes one while it is healthy)\n";
    return kExitFailure;
  }
  return kExitOk;
}

int RunBackup(const ParsedArgs& args, CommandContext& context) {
  RequirePositionals(args.positionals(), 2, "backup DEST");
  auto store = OpenStore(args, false);
  const std::filesystem::path destination = args.positionals()[1];
  store->Backup(destination);
  context.out << "backup written to " << destination.string() << " (images in "
              << store::DefaultImageDirectory(destination).string() << ")\n";
  return kExitOk;
}

int RunExportMap(const ParsedArgs& args, CommandContext& context) {
  RequirePositionals(args.positionals(), 2, "export-map ID");
  const store::MapId id(ParseId(args.positionals()[1], "map ID"));
  auto store = OpenStore(args, false);
  const std::string json = store::ExportMapJson(*store, id);
  if (const auto out = args.Value("out")) {
    std::ofstream file(*out);
    file << json << "\n";
    if (!file) {
      throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write '" + *out + "'");
    }
    context.out << "map " << id.value() << " written to " << *out << "\n";
  } else {
    context.out << json << "\n";
  }
  return kExitOk;
}

int RunImportMap(const ParsedArgs& args, CommandContext& context) {
  RequirePositionals(args.positionals(), 2, "import-map FILE");
  const std::string file = args.positionals()[1];
  std::ifstream in(file);
  if (!in) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "cannot read '" + file + "': check the path");
  }
  std::stringstream text;
  text << in.rdbuf();
  auto store = OpenStore(args, true);
  const store::MapImportResult result = store::ImportMapJson(*store, text.str(), file);
  context.out << "imported map " << result.map.value() << " from " << file;
  if (result.created_workstation) context.out << "; created its workstation";
  if (result.created_object_model) context.out << "; created its CAD model record";
  if (result.created_markers > 0)
    context.out << "; created " << result.created_markers << " marker(s)";
  if (result.dropped_image_references > 0) {
    context.out << "; " << result.dropped_image_references
                << " image reference(s) dropped (images not in this store)";
  }
  context.out << "\n";
  return kExitOk;
}

int RunGcImages(const ParsedArgs& args, CommandContext& context) {
  const long long hours = args.Integer("min-age-hours").value_or(24);
  if (hours < 0) ThrowBadInput("--min-age-hours must be >= 0, got " + std::to_string(hours));
  auto store = OpenStore(args, false);
  const store::ImageGcReport report = store->CollectImageGarbage(std::chrono::hours(hours));
  context.out << "removed " << report.rows_removed << " unreferenced image record(s) and "
              << report.files_removed << " file(s), " << report.bytes_removed << " bytes\n";
  return kExitOk;
}

int RunDb(const std::vector<std::string>& raw_args, CommandContext& context) {
  const ParsedArgs args(raw_args,
                        OptionSpec{{"db", "out", "min-age-hours"}, {"json", "read-only"}});
  if (args.positionals().empty()) {
    ThrowBadInput(
        "db needs a subcommand: info, check, backup, export-map, import-map or "
        "gc-images");
  }
  const std::string& sub = args.positionals()[0];
  const bool takes_json = sub == "info" || sub == "export-map";
  if (args.Has("json") && !takes_json) ThrowBadInput("--json is not an option of db " + sub);
  if (args.Has("out") && sub != "export-map")
    ThrowBadInput("--out is an option of db export-map only");
  if (args.Has("min-age-hours") && sub != "gc-images") {
    ThrowBadInput("--min-age-hours is an option of db gc-images only");
  }
  if (sub == "info" || sub == "check" || sub == "gc-images") {
    RequirePositionals(args.positionals(), 1, sub);
  }
  if (sub == "info") return RunInfo(args, context);
  if (sub == "check") return RunCheck(args, context);
  if (sub == "backup") return RunBackup(args, context);
  if (sub == "export-map") return RunExportMap(args, context);
  if (sub == "import-map") return RunImportMap(args, context);
  if (sub == "gc-images") return RunGcImages(args, context);
  ThrowBadInput("unknown db subcommand '" + sub +
                "' (expected info, check, backup, export-map, import-map or gc-images)");
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"db", "inspect, check, back up the store; export and import maps", kUsage, RunDb});

}  // namespace
}  // namespace waymark::cli
