// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli detect object`: the object's pose from a stereo pair and its CAD model (thesis
// 4.3: SBM, SBM-SOT, SBM-ECT, joint), with the evidence and the outlier flags.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "app/cli/args.h"
#include "app/cli/cli_output.h"
#include "app/cli/command.h"
#include "engine/cad/cad_model.h"
#include "engine/calibration/calibration_io.h"
#include "engine/camera/image_io.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/detection/shape_model.h"
#include "engine/detection/stereo_detection.h"

namespace waymark::cli {
namespace {

const char kUsage[] =
    "Usage:\n"
    "  waymark-cli detect object --cad FILE --calibration RIG.json --left L.png --right R.png\n"
    "                            [--method sbm|sbm-sot|sbm-ect|joint] [--model-cache DIR]\n"
    "                            [--json]\n"
    "      The pose camera_from_object (left camera, mm and thesis Euler degrees) of the part\n"
    "      whose CAD model is FILE (STEP, STL, OBJ, PLY; mm unless the file says), found in a\n"
    "      stereo pair taken with the calibrated rig (`calibrate stereo` output).\n"
    "      --method: sbm (left image only, 4.3.1), sbm-sot (origin triangulated, 4.3.2),\n"
    "        sbm-ect (hole ellipse triangulated, 4.3.3; default), joint (both images refined\n"
    "        together from the ECT pose).\n"
    "      --model-cache DIR: the shape models are built once per CAD file and camera and kept\n"
    "        there (without it they are built for this run only, which takes a while).\n"
    "      --json: the whole result (evidence, ellipses, covariance, flags) as JSON.\n"
    "      Exit 0 with the pose (flags, if any, are listed: check them), 1 when the part is not\n"
    "      found, 2 on bad input.";

detection::StereoMethod MethodArg(const ParsedArgs& args) {
  const std::string text = args.Value("method").value_or("sbm-ect");
  const auto method = detection::StereoMethodFromString(text);
  if (!method) {
    ThrowBadInput("--method: unknown method '" + text + "' (one of sbm, sbm-sot, sbm-ect, joint)");
  }
  return *method;
}

nlohmann::json FlagsJson(const std::vector<detection::DetectionFlag>& flags) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& f : flags) {
    a.push_back({{"rule", f.rule},
                 {"value", f.value},
                 {"limit", f.limit},
                 {"unit", f.unit},
                 {"message", f.message}});
  }
  return a;
}

nlohmann::json MatchJson(const detection::ObjectMatch& m) {
  return {{"camera_from_object", PoseJson(m.camera_from_object)},
          {"score", m.score},
          {"edge_support", m.refined.edge_support},
          {"residual_px", m.refined.residual_px},
          {"search_seconds", m.search_seconds}};
}

nlohmann::json EllipseJson(const detection::EllipseFit& e) {
  return {{"centre_px", {e.centre_px.x(), e.centre_px.y()}},
          {"semi_major_px", e.semi_major_px},
          {"semi_minor_px", e.semi_minor_px},
          {"angle_deg", e.angle_rad * 180.0 / 3.14159265358979323846},
          {"residual_px", e.residual_px},
          {"points", e.points}};
}

nlohmann::json DetectionJson(const detection::StereoObjectDetection& d) {
  nlohmann::json j;
  j["method"] = detection::ToString(d.method);
  j["camera_from_object"] = PoseJson(d.camera_from_object);
  std::vector<double> sigma;
  for (int k = 0; k < 6; ++k) sigma.push_back(std::sqrt(std::max(d.covariance(k, k), 0.0)));
  j["sigma_rotation_deg"] = {sigma[0] * 180 / 3.14159265358979323846,
                             sigma[1] * 180 / 3.14159265358979323846,
                             sigma[2] * 180 / 3.14159265358979323846};
  j["sigma_translation_mm"] = {MmFromM(sigma[3]), MmFromM(sigma[4]), MmFromM(sigma[5])};
  if (d.left) j["left"] = MatchJson(*d.left);
  if (d.right) j["right"] = MatchJson(*d.right);
  if (d.ellipse_left) j["ellipse_left"] = EllipseJson(*d.ellipse_left);
  if (d.ellipse_right) j["ellipse_right"] = EllipseJson(*d.ellipse_right);
  if (d.joint) {
    j["joint"] = {{"residual_px", d.joint->residual_px},
                  {"edge_support", d.joint->edge_support},
                  {"iterations", d.joint->iterations},
                  {"converged", d.joint->converged}};
  }
  j["flags"] = FlagsJson(d.flags);
  j["seconds"] = d.seconds;
  return j;
}

detection::ShapeModel ModelFor(const cad::CadModel& cad, const CameraModel& camera,
                               const std::optional<std::string>& cache_dir,
                               StderrProgress& progress) {
  const detection::ShapeModelOptions options;
  if (cache_dir) {
    return detection::LoadOrCreateShapeModel(*cache_dir, cad.mesh, cad.fingerprint, camera, options,
                                             progress);
  }
  return detection::CreateShapeModel(cad.mesh, cad.fingerprint, camera, options, progress);
}

int RunObject(const ParsedArgs& args, CommandContext& context) {
  detection::StereoDetectionOptions options;
  options.method = MethodArg(args);
  // Every file is checked before the long work starts.
  const std::filesystem::path cad_path = args.Required("cad");
  const std::filesystem::path calibration_path = args.Required("calibration");
  const std::string left_path = args.Required("left");
  const std::string right_path = args.Required("right");
  const std::optional<std::string> cache_dir = args.Value("model-cache");
  if (cache_dir && std::filesystem::exists(*cache_dir) &&
      !std::filesystem::is_directory(*cache_dir)) {
    ThrowBadInput("--model-cache: '" + *cache_dir + "' exists and is not a folder");
  }
  const StereoRig rig = calibration::LoadStereoCalibration(calibration_path).rig;
  FramePair frames;
  frames.left = LoadGreyImage(left_path);
  frames.right = LoadGreyImage(right_path);
  cad::CadModel cad = cad::ImportCadModel(cad_path);
  if ((options.method == detection::StereoMethod::kEct ||
       options.method == detection::StereoMethod::kJoint) &&
      cad.feature_hole < 0) {
    if (cad.holes.empty()) {
      ThrowBadInput("--cad: '" + cad_path.string() + "' has no circular hole for --method " +
                    detection::ToString(options.method) + "; use --method sbm-sot");
    }
    cad.feature_hole = 0;  // the largest rim: FindCircularHoles sorts them
  }

  StderrProgress progress(context.err);
  detection::ShapeModel left_model = ModelFor(cad, rig.left(), cache_dir, progress);
  detection::ShapeModel right_model = ModelFor(cad, rig.right(), cache_dir, progress);
  const detection::ObjectDetector detector(std::move(cad), std::move(left_model),
                                           std::move(right_model), rig);
  const auto found = detector.Detect(frames, options);
  progress.Finish();
  if (!found) {
    if (args.Has("json")) {
      context.out << nlohmann::json{{"found", false}}.dump(2) << "\n";
    } else {
      context.out << "not found: no match of '" << cad_path.filename().string()
                  << "' reached the minimum score in "
                  << (options.method == detection::StereoMethod::kSbm ? "the left image"
                                                                      : "both images")
                  << "\n";
    }
    return kExitFailure;
  }
  if (args.Has("json")) {
    nlohmann::json j = DetectionJson(*found);
    j["found"] = true;
    context.out << j.dump(2) << "\n";
    return kExitOk;
  }
  const Vector6d p = found->camera_from_object.ToXyzMmEulerDeg();
  context.out << detection::ToString(found->method) << ": camera_from_object xyz_mm ["
              << Fixed(p[0], 3) << ", " << Fixed(p[1], 3) << ", " << Fixed(p[2], 3) << "] abg_deg ["
              << Fixed(p[3], 3) << ", " << Fixed(p[4], 3) << ", " << Fixed(p[5], 3) << "] ("
              << Fixed(found->seconds, 2) << " s)\n";
  if (found->flags.empty()) {
    context.out << "flags: none\n";
  } else {
    for (const auto& f : found->flags)
      context.out << "flag " << f.rule << ": " << f.message << "\n";
  }
  return kExitOk;
}

int RunDetect(const std::vector<std::string>& raw, CommandContext& context) {
  const ParsedArgs args(
      raw, OptionSpec{{"cad", "calibration", "left", "right", "method", "model-cache"}, {"json"}});
  if (args.positionals().size() != 1) {
    ThrowBadInput("detect needs one action (object), got " +
                  std::to_string(args.positionals().size()));
  }
  const std::string& action = args.positionals()[0];
  if (action == "object") return RunObject(args, context);
  ThrowBadInput("detect: unknown action '" + action + "' (object)");
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"detect", "find a part from its CAD model in a stereo pair (SBM, SOT, ECT, joint)", kUsage,
     RunDetect});

}  // namespace
}  // namespace waymark::cli
