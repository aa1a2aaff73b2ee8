// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli calibrate handeye --images DIR --plate PLATE.json --stereo calib.json
// --out handeye.json [--db PATH] [--activate]`: the hand-eye calibration on a hand-eye capture
// directory (docs/capture.md) with a finished stereo calibration, a thin call into
// workflows::HandEyeSession: its report and verdict, the JSON file, and with --db the store.

#include <nlohmann/json.hpp>
#include <ostream>

#include "app/cli/cli_output.h"
#include "app/cli/commands/calibrate_commands.h"
#include "engine/calibration/calibration_io.h"
#include "engine/calibration/plate_description.h"
#include "engine/core/errors.h"
#include "engine/store/sqlite_store.h"
#include "engine/workflows/hand_eye_session.h"
#include "engine/workflows/hand_eye_store.h"

namespace waymark::cli {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
namespace {

constexpr const char* kUsage =
    "usage: waymark-cli calibrate handeye --images DIR --plate PLATE.json --stereo calib.json\n"
    "                                     --out handeye.json [--db PATH] [--activate]\n"
    "                                     [--robot SERIAL] [--rig SERIAL]\n"
    "  --images DIR     a hand-eye capture directory (docs/capture.md: views with robot poses)\n"
    "  --plate F        the plate description (circle marks, chessboard or ChArUco)\n"
    "  --stereo F       the stereo calibration of the cameras (calibrate stereo --out)\n"
    "  --out F          the hand-eye result (JSON)\n"
    "  --db PATH        also save it into the store at PATH ('default': the default database,\n"
    "                   as `waymark-cli db`); see it with `waymark-cli db info --db PATH`\n"
    "  --activate       with --db: make it the active hand-eye of the robot and rig\n"
    "  --robot SERIAL   with --db: the robot controller's serial (default \"unnamed-robot\")\n"
    "  --rig SERIAL     with --db: the stereo rig's serial (default: the stereo file's, else\n"
    "                   \"unnamed-rig\")\n";

nlohmann::json ResultJson(const workflows::HandEyeSessionResult& session) {
  const HandEyeResult& r = session.calibration;
  nlohmann::json chain = nlohmann::json::array();
  for (const ChainError& e : r.chain_errors) {
    chain.push_back({{"pose", e.pose},
                     {"translation_mm", e.translation_mm},
                     {"rotation_deg", e.rotation_deg},
                     {"outlier", e.outlier}});
  }
  nlohmann::json views = nlohmann::json::array();
  for (const workflows::HandEyeSessionView& v : session.views) {
    nlohmann::json view = {{"view", v.index},
                           {"base_from_flange", PoseJson(v.base_from_flange)},
                           {"accepted", v.accepted}};
    if (v.camera_from_plate) view["camera_from_plate"] = PoseJson(*v.camera_from_plate);
    if (!v.accepted) view["rejection"] = v.rejection;
    views.push_back(view);
  }
  std::vector<std::string> lines;
  for (const workflows::VerdictReason& reason : session.verdict.reasons()) {
    lines.push_back(reason.message);
  }
  return {{"schema_version", 1},
          {"kind", "handeye"},
          {"plate", session.plate_name},
          {"flange_from_camera", PoseJson(r.flange_from_camera)},
          {"base_from_plate", PoseJson(r.base_from_plate)},
          {"flange_from_camera_std", r.flange_from_camera_std},
          {"initial_method", r.initial_method},
          {"refinement", ToString(r.refinement_used)},
          {"mean_chain_translation_mm", r.mean_chain_translation_mm},
          {"max_chain_translation_mm", r.max_chain_translation_mm},
          {"mean_chain_rotation_deg", r.mean_chain_rotation_deg},
          {"max_chain_rotation_deg", r.max_chain_rotation_deg},
          {"rms_px", r.rms_px},
          {"axis_spread_deg", session.axis_spread_deg},
          {"good_enough", session.verdict.IsGood()},
          {"verdict", lines},
          {"verdict_detail", VerdictJson(session.verdict)},
          {"chain_errors", chain},
          {"views", views}};
}

int RunHandEye(const ParsedArgs& args, CommandContext& context) {
  const std::filesystem::path images = args.Required("images");
  const PlateDescription plate = LoadPlateDescription(args.Required("plate"));
  const std::string stereo_file = args.Required("stereo");
  const StereoCalibrationFile stereo = LoadStereoCalibration(stereo_file);
  const std::filesystem::path out_file = args.Required("out");
  const auto db = args.Value("db");
  if (db && db->empty()) ThrowBadInput("--db needs a path (or 'default')");
  if (!db && (args.Has("activate") || args.Value("robot") || args.Value("rig"))) {
    ThrowBadInput("--activate, --robot and --rig need --db PATH (the store to save into)");
  }

  StderrProgress progress(context.err);
  workflows::HandEyeSession session(stereo.rig, plate);
  workflows::HandEyeSessionResult result;
  try {
    result = session.RunCapture(images, {}, progress);
  } catch (const BadInput& e) {
    // The stereo file is the one to blame for an image-size mismatch: name it.
    const std::string m = e.what();
    if (m.find("the stereo calibration is for") != std::string::npos) {
      ThrowBadInput(m + " (" + stereo_file + ")");
    }
    throw;
  }
  progress.Finish();
  std::ostream& out = context.out;
  out << result.Report() << "\nVerdict: " << result.verdict.Report();
  if (!result.IsUsable()) {
    context.err << "waymark-cli calibrate handeye: " << result.message << "\n";
    return kExitFailure;
  }
  nlohmann::json json = ResultJson(result);
  if (db) {
    const std::filesystem::path path =
        *db == "default" ? store::DefaultDatabasePath() : std::filesystem::path(*db);
    const auto store = OpenCliStore(db, /*create=*/true, /*read_only=*/false);
    workflows::HandEyeSaveOptions save;
    save.robot_serial = args.Value("robot").value_or("unnamed-robot");
    save.rig_serial = args.Value("rig").value_or(
        stereo.rig_serial.empty() ? std::string("unnamed-rig") : stereo.rig_serial);
    save.activate = args.Has("activate");
    const workflows::SavedHandEye saved = workflows::SaveHandEyeCalibration(*store, result, save);
    json["store"] = {{"database", path.string()},
                     {"hand_eye_calibration_id", saved.id.value()},
                     {"robot_serial", save.robot_serial},
                     {"rig_serial", save.rig_serial},
                     {"active", save.activate}};
    out << "\nsaved into " << path.string() << " as hand-eye calibration " << saved.id.value()
        << " of robot " << save.robot_serial << " and rig " << save.rig_serial
        << (save.activate ? " (active)" : " (not active; --activate makes it active)") << "\n";
  }
  WriteJson(out_file, json);
  out << "\nwrote " << out_file.string() << "\n";
  return kExitOk;
}

}  // namespace

int RunCalibrateHandEye(const std::vector<std::string>& raw, CommandContext& context) {
  const ParsedArgs args(raw, OptionSpec{{"images", "plate", "out", "stereo", "db", "robot", "rig"},
                                        {"activate", "help"}});
  if (args.Has("help")) {
    context.out << kUsage;
    return kExitOk;
  }
  if (args.positionals().size() != 1) ThrowBadInput("calibrate handeye takes no extra arguments");
  return RunHandEye(args, context);
}

}  // namespace waymark::cli
