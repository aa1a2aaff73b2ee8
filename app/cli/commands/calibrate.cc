// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli calibrate mono|stereo|handeye`: calibrations on a capture directory
// (docs/capture.md), with a readable report on stdout and progress on stderr.
//   calibrate stereo  --images DIR --plate PLATE.json --out calib.json [--opencv-yaml F]
//                     [--ros-dir D] [--db PATH|default [--activate]]
//   calibrate mono    --images DIR --plate PLATE.json --camera left|right --out mono.json
//                     [--opencv-yaml F]
//   calibrate handeye --images DIR --plate PLATE.json --stereo calib.json --out handeye.json
// The procedure, its rules and its report are workflows::StereoCalibrationSession's; this file
// parses the options, runs the session, prints its report and writes the files.
// Exit status: 0 calibrated (the verdict may still ask for more views), 2 bad input (missing
// directory or manifest, unreadable or differently sized images, a bad plate file), 1 the
// calibration failed (plate not found in enough views, degenerate views, no convergence).

#include <filesystem>
#include <memory>
#include <ostream>

#include "app/cli/args.h"
#include "app/cli/cli_output.h"
#include "app/cli/command.h"
#include "app/cli/commands/calibrate_commands.h"
#include "engine/calibration/capture.h"
#include "engine/calibration/plate_description.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/store/store.h"
#include "engine/workflows/stereo_calibration_session.h"

namespace waymark::cli {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout

Common LoadCommon(const ParsedArgs& args) {
  Common c;
  c.images = args.Required("images");
  c.plate = LoadPlateDescription(args.Required("plate"));
  c.manifest = LoadCaptureManifest(c.images);
  return c;
}

// Detection failures per view and camera, in plain words.
void PrintDetections(std::ostream& out, const CaptureManifest& manifest, const CaptureDetections& d,
                     CaptureCameras cameras) {
  int missing = 0;
  for (std::size_t i = 0; i < manifest.views.size(); ++i) {
    const auto note = [&](const BoardDetection& b, const std::string& file) {
      if (b.found) return;
      ++missing;
      out << "  view " << i << " (" << file << "): " << b.message << "\n";
    };
    if (cameras != CaptureCameras::kRight) note(d.left[i], manifest.views[i].left);
    if (cameras != CaptureCameras::kLeft) note(d.right[i], manifest.views[i].right);
  }
  if (missing == 0) out << "  plate found in every image\n";
}

namespace {

// The session options from the command line (the defaults of the session otherwise).
workflows::StereoCalibrationSessionOptions SessionOptions(const ParsedArgs&) { return {}; }

// --db PATH [--activate]: the store to save into, or none.
std::unique_ptr<store::Store> StoreOf(const ParsedArgs& args) {
  if (args.Has("activate") && !args.Has("db")) {
    ThrowBadInput("--activate needs --db PATH (the store to save the calibration into)");
  }
  if (!args.Has("db")) return nullptr;
  return OpenCliStore(args.Value("db"), /*create=*/true, /*read_only=*/false);
}

// Runs a session on a capture directory: stereo (both cameras) or mono (one).
int RunSession(const ParsedArgs& args, CommandContext& context, workflows::SessionCameras cameras) {
  const std::filesystem::path images = args.Required("images");
  const std::string plate_file = args.Required("plate");
  const std::filesystem::path out_file = args.Required("out");
  const std::unique_ptr<store::Store> store = StoreOf(args);
  if (store && cameras != workflows::SessionCameras::kStereo) {
    ThrowBadInput("--db: the store keeps stereo calibrations; calibrate stereo to save one");
  }
  workflows::StereoCalibrationSession session(LoadPlateDescription(plate_file),
                                              SessionOptions(args), store.get());
  StderrProgress progress(context.err);
  SubProgress detect_progress(progress, 0.0, 0.4);
  session.AddCaptureDirectory(images, cameras, {}, detect_progress);
  SubProgress solve_progress(progress, 0.4, 1.0);
  const workflows::StereoCalibrationSessionResult result =
      session.Solve(cameras, {}, solve_progress);
  progress.Finish();
  std::ostream& out = context.out;
  out << session.Report(result);
  const std::string name =
      cameras == workflows::SessionCameras::kStereo ? "calibrate stereo" : "calibrate mono";
  if (!result.solved) {
    context.err << "waymark-cli " << name << ": " << result.message << "\n";
    return kExitFailure;
  }
  workflows::SessionExportPaths paths;
  paths.json = out_file;
  if (const auto yaml = args.Value("opencv-yaml")) paths.opencv_yaml = *yaml;
  if (const auto ros = args.Value("ros-dir")) paths.ros_dir = *ros;
  const auto written = session.Export(result, paths);
  std::vector<std::string> names;
  for (const auto& f : written) names.push_back(f.string());
  out << "\nwrote " << Join(names, ", ") << " (" << Fixed(result.seconds, 1) << " s)\n";
  if (store) {
    const bool activate = args.Has("activate");
    const store::StereoCalibrationId id = session.Save(result, activate);
    out << "saved into the store as stereo calibration " << id.value() << " of rig \""
        << (session.source().empty() ? "unknown rig" : session.source()) << "\""
        << (activate ? ", now the rig's active calibration" : " (not activated)") << "\n";
  }
  return kExitOk;
}

int RunCalibrate(const std::vector<std::string>& raw, CommandContext& context) {
  if (raw.empty()) ThrowBadInput("calibrate needs a subcommand: mono, stereo or handeye");
  const std::string& what = raw[0];
  if (what == "stereo") {
    const ParsedArgs args(
        raw, OptionSpec{{"images", "plate", "out", "opencv-yaml", "ros-dir", "db"}, {"activate"}});
    if (args.positionals().size() != 1) ThrowBadInput("calibrate stereo takes no extra arguments");
    return RunSession(args, context, workflows::SessionCameras::kStereo);
  }
  if (what == "mono") {
    const ParsedArgs args(raw, OptionSpec{{"images", "plate", "out", "camera", "opencv-yaml"}, {}});
    if (args.positionals().size() != 1) ThrowBadInput("calibrate mono takes no extra arguments");
    const std::string camera = args.Required("camera");
    if (camera != "left" && camera != "right") {
      ThrowBadInput("--camera: expected left or right, got '" + camera + "'");
    }
    return RunSession(
        args, context,
        camera == "left" ? workflows::SessionCameras::kLeft : workflows::SessionCameras::kRight);
  }
  if (what == "handeye") {
    return RunCalibrateHandEye(raw, context);
  }
  ThrowBadInput("unknown calibrate subcommand '" + what + "' (expected mono, stereo or handeye)");
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"calibrate", "calibrate cameras (mono, stereo) and hand-eye from a capture directory",
     "Usage:\n"
     "  waymark-cli calibrate stereo --images DIR --plate PLATE.json --out calib.json\n"
     "                               [--opencv-yaml F.yaml] [--ros-dir D]\n"
     "                               [--db PATH|default [--activate]]\n"
     "  waymark-cli calibrate mono --images DIR --plate PLATE.json --camera left|right\n"
     "                             --out mono.json [--opencv-yaml F.yaml]\n"
     "  waymark-cli calibrate handeye --images DIR --plate PLATE.json --stereo calib.json\n"
     "                                --out handeye.json\n"
     "DIR is a capture directory (docs/capture.md: capture.json + PNG pairs; `waymark-cli sim\n"
     "capture` renders one). PLATE.json is a plate description (resources/plates/: circle_marks,\n"
     "chessboard or charuco). Prints per-view RMS, outliers with reasons, the rectification\n"
     "error and a verdict; progress goes to stderr. --db saves the stereo calibration with its\n"
     "views and images into the store (`default`: the store `waymark-cli db` uses); --activate\n"
     "makes it the rig's active calibration. Exit 0 calibrated, 2 bad input, 1 failed.",
     RunCalibrate});

}  // namespace
}  // namespace waymark::cli
