// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli calibrate handeye --images DIR --plate PLATE.json --stereo calib.json
// --out handeye.json`: the hand-eye calibration on a hand-eye capture directory (docs/capture.md)
// with a finished stereo calibration.

#include <nlohmann/json.hpp>
#include <ostream>

#include "app/cli/cli_output.h"
#include "app/cli/commands/calibrate_commands.h"
#include "engine/calibration/calibration_io.h"
#include "engine/calibration/hand_eye.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"

namespace waymark::cli {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
namespace {

void PrintVerdict(std::ostream& out, bool good, const std::vector<std::string>& lines) {
  out << "\nVerdict: " << (good ? "GOOD" : "NOT GOOD ENOUGH") << "\n";
  for (const auto& l : lines) out << "  - " << l << "\n";
  out << "  (rules of engine/calibration/hand_eye.h: poses, motion spread, chain errors)\n";
}

int RunHandEye(const ParsedArgs& args, CommandContext& context) {
  const Common c = LoadCommon(args);
  if (c.manifest.kind != CaptureKind::kHandEye) {
    ThrowBadInput((c.images / kCaptureManifestName).string() +
                         ": kind: expected \"handeye\" (views with robot poses), got \"" +
                         ToString(c.manifest.kind) + "\"");
  }
  const StereoCalibrationFile stereo = LoadStereoCalibration(args.Required("stereo"));
  const std::filesystem::path out_file = args.Required("out");
  StderrProgress progress(context.err);
  SubProgress detect_progress(progress, 0.0, 0.5);
  const CaptureDetections d =
      DetectCapture(c.images, c.manifest, c.plate, CaptureCameras::kBoth, {}, {}, detect_progress);
  if (d.width != stereo.rig.left().width() || d.height != stereo.rig.left().height()) {
    ThrowBadInput(args.Required("stereo") + ": calibrated for " +
                         std::to_string(stereo.rig.left().width()) + " x " +
                         std::to_string(stereo.rig.left().height()) +
                         " images, but the capture's "
                         "images are " +
                         std::to_string(d.width) + " x " + std::to_string(d.height));
  }
  SubProgress solve_progress(progress, 0.5, 1.0);
  const HandEyeResult r =
      CalibrateHandEyeCapture(d, c.manifest, c.plate, stereo.rig, true, {}, {}, solve_progress);
  std::ostream& out = context.out;
  out << "Hand-eye calibration: " << c.manifest.views.size() << " robot poses, plate "
      << c.plate.name() << "\nDetection:\n";
  PrintDetections(out, c.manifest, d, CaptureCameras::kBoth);
  if (!r.IsUsable()) {
    out << "\nHand-eye calibration failed (" << ToString(r.status) << "): " << r.message << "\n";
    context.err << "waymark-cli calibrate handeye: " << r.message << "\n";
    return kExitFailure;
  }
  const Vector6d x = r.flange_from_camera.ToXyzMmEulerDeg();
  const Vector6d x_thesis = r.flange_from_camera.inverse().ToXyzMmEulerDeg();
  out << "\nflange_from_camera: x/y/z " << Fixed(x[0], 3) << " / " << Fixed(x[1], 3) << " / "
      << Fixed(x[2], 3) << " mm, a/b/g " << Fixed(x[3], 4) << " / " << Fixed(x[4], 4) << " / "
      << Fixed(x[5], 4) << " deg (initial: " << r.initial_method << ")\n"
      << "camera_from_flange (as Table 34): " << Fixed(x_thesis[0], 2) << ", "
      << Fixed(x_thesis[1], 2) << ", " << Fixed(x_thesis[2], 2) << " mm, " << Fixed(x_thesis[3], 2)
      << ", " << Fixed(x_thesis[4], 2) << ", " << Fixed(x_thesis[5], 2) << " deg\n"
      << "Chain error (Eq. 87): mean " << Fixed(r.mean_chain_translation_mm, 3) << " mm / "
      << Fixed(r.mean_chain_rotation_deg, 4) << " deg, max " << Fixed(r.max_chain_translation_mm, 3)
      << " mm / " << Fixed(r.max_chain_rotation_deg, 4) << " deg; reprojection RMS "
      << Fixed(r.rms_px, 3) << " px\n";
  out << "| pose | chain [mm] | chain [deg] | status |\n|---|---|---|---|\n";
  for (const ChainError& e : r.chain_errors) {
    out << "| " << e.pose << " | " << Fixed(e.translation_mm, 3) << " | "
        << Fixed(e.rotation_deg, 4) << " | " << (e.outlier ? "OUTLIER" : "ok") << " |\n";
  }
  for (const int p : r.unusable_poses)
    out << "pose " << p << ": plate not seen well enough, not used\n";
  std::vector<std::string> lines = r.verdict;
  PrintVerdict(out, r.good_enough, lines);
  nlohmann::json chain = nlohmann::json::array();
  for (const ChainError& e : r.chain_errors) {
    chain.push_back({{"pose", e.pose},
                     {"translation_mm", e.translation_mm},
                     {"rotation_deg", e.rotation_deg},
                     {"outlier", e.outlier}});
  }
  WriteJson(out_file, {{"schema_version", 1},
                       {"kind", "handeye"},
                       {"flange_from_camera", PoseJson(r.flange_from_camera)},
                       {"base_from_plate", PoseJson(r.base_from_plate)},
                       {"flange_from_camera_std", r.flange_from_camera_std},
                       {"initial_method", r.initial_method},
                       {"mean_chain_translation_mm", r.mean_chain_translation_mm},
                       {"max_chain_translation_mm", r.max_chain_translation_mm},
                       {"mean_chain_rotation_deg", r.mean_chain_rotation_deg},
                       {"max_chain_rotation_deg", r.max_chain_rotation_deg},
                       {"rms_px", r.rms_px},
                       {"good_enough", r.good_enough},
                       {"verdict", r.verdict},
                       {"chain_errors", chain}});
  out << "\nwrote " << out_file.string() << "\n";
  return kExitOk;
}

}  // namespace

int RunCalibrateHandEye(const std::vector<std::string>& raw, CommandContext& context) {
  const ParsedArgs args(raw, OptionSpec{{"images", "plate", "out", "stereo"}, {}});
  if (args.positionals().size() != 1) ThrowBadInput("calibrate handeye takes no extra arguments");
  return RunHandEye(args, context);
}

}  // namespace waymark::cli
