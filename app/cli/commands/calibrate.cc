// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli calibrate mono|stereo|handeye`: calibrations on a capture directory
// (docs/capture.md), with a readable report on stdout and progress on stderr.
//   calibrate stereo  --images DIR --plate PLATE.json --out calib.json [--opencv-yaml F]
//                     [--ros-dir D]
//   calibrate mono    --images DIR --plate PLATE.json --camera left|right --out mono.json
//                     [--opencv-yaml F]
//   calibrate handeye --images DIR --plate PLATE.json --stereo calib.json --out handeye.json
// Exit status: 0 calibrated (the verdict may still ask for more views), 2 bad input (missing
// directory or manifest, unreadable or differently sized images, a bad plate file), 1 the
// calibration failed (plate not found in enough views, degenerate views, no convergence).

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "app/cli/args.h"
#include "app/cli/cli_output.h"
#include "app/cli/command.h"
#include "app/cli/commands/calibrate_commands.h"
#include "engine/calibration/calibration_io.h"
#include "engine/calibration/calibration_quality.h"
#include "engine/calibration/capture.h"
#include "engine/calibration/hand_eye.h"
#include "engine/calibration/plate_description.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"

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

// Verdict rules (the report prints them): reprojection RMS, rectification error (Eq. 39, the
// thesis reached 0.071 px), views used, coverage score of calibration_quality.h.
constexpr double kGoodRmsPx = 0.5;
constexpr double kGoodRectificationPx = 0.1;
constexpr int kRecommendedViews = 10;
constexpr double kGoodCoverage = 0.8;

void PrintCamera(std::ostream& out, const std::string& title, const CameraModel& c,
                 const std::vector<double>& std) {
  const std::vector<double> p = c.Parameters();
  const char* names[CameraModel::kParameterCount] = {"fx", "fy", "cx", "cy", "skew",
                                                     "k1", "k2", "k3", "p1", "p2"};
  out << title << ":";
  for (int k = 0; k < CameraModel::kParameterCount; ++k) {
    if (k == 4) continue;  // skew is fixed at 0
    out << " " << names[k] << " " << Fixed(p[static_cast<std::size_t>(k)], k < 4 ? 2 : 5);
    if (static_cast<int>(std.size()) == CameraModel::kParameterCount &&
        std[static_cast<std::size_t>(k)] > 0.0) {
      out << " ±" << Fixed(std[static_cast<std::size_t>(k)], k < 4 ? 2 : 5);
    }
  }
  out << "\n";
}

void PrintViews(std::ostream& out, const std::vector<ViewReport>& left,
                const std::vector<ViewReport>* right) {
  out << "| view | "
      << (right ? "left points | left RMS [px] | right points | right RMS [px]"
                : "points | RMS [px]")
      << " | status |\n|---|---|---|" << (right ? "---|---|" : "") << "---|\n";
  for (std::size_t i = 0; i < left.size(); ++i) {
    const ViewReport& l = left[i];
    out << "| " << i << " | " << l.points << " | " << (l.used ? Fixed(l.rms_px, 3) : "-");
    std::string status = !l.used     ? "not used: " + l.reason
                         : l.outlier ? "OUTLIER: " + l.reason
                                     : "ok";
    if (right) {
      const ViewReport& r = (*right)[i];
      out << " | " << r.points << " | " << (r.used ? Fixed(r.rms_px, 3) : "-");
      if (r.outlier && status == "ok") status = "OUTLIER (right): " + r.reason;
    }
    out << " | " << status << " |\n";
  }
}

std::vector<std::string> CoverageVerdict(const CameraModel& camera,
                                         const std::vector<Eigen::Vector3d>& points,
                                         const std::vector<PlateObservation>& views,
                                         const std::string& which, bool& good, std::ostream& out) {
  const CoverageReport coverage = AssessCoverage(camera, points, views);
  out << which << " coverage: score " << Fixed(coverage.score, 2) << " (image area "
      << Fixed(100.0 * coverage.area_fraction, 0) << " %, tilt range about x "
      << Fixed(coverage.tilt_x_range_deg, 0) << " deg, about y "
      << Fixed(coverage.tilt_y_range_deg, 0) << " deg)\n";
  std::vector<std::string> lines;
  if (coverage.score < kGoodCoverage) {
    good = false;
    for (const auto& a : coverage.advice) lines.push_back(which + ": " + a);
  }
  return lines;
}

void PrintVerdict(std::ostream& out, bool good, const std::vector<std::string>& lines,
                  bool camera_rules = true) {
  out << "\nVerdict: " << (good ? "GOOD" : "NOT GOOD ENOUGH") << "\n";
  for (const auto& l : lines) out << "  - " << l << "\n";
  if (camera_rules) {
    out << "  (rules: RMS <= " << kGoodRmsPx
        << " px, rectification error <= " << kGoodRectificationPx << " px, >= " << kRecommendedViews
        << " views used, coverage >= " << kGoodCoverage << ")\n";
  } else {
    out << "  (rules of engine/calibration/hand_eye.h: poses, motion spread, chain errors)\n";
  }
}

int RunStereo(const ParsedArgs& args, CommandContext& context) {
  const Common c = LoadCommon(args);
  const std::filesystem::path out_file = args.Required("out");
  StderrProgress progress(context.err);
  const auto start = std::chrono::steady_clock::now();
  SubProgress detect_progress(progress, 0.0, 0.4);
  const CaptureDetections d =
      DetectCapture(c.images, c.manifest, c.plate, CaptureCameras::kBoth, {}, {}, detect_progress);
  SubProgress solve_progress(progress, 0.4, 1.0);
  const StereoCalibrationResult r = CalibrateStereoCapture(d, c.plate, {}, {}, solve_progress);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::ostream& out = context.out;
  out << "Stereo calibration: " << c.manifest.views.size() << " views (" << d.width << " x "
      << d.height << "), plate " << c.plate.name() << " (" << ToString(c.plate.kind) << ")\n"
      << "Detection:\n";
  PrintDetections(out, c.manifest, d, CaptureCameras::kBoth);
  if (!r.IsUsable()) {
    out << "\nCalibration failed (" << ToString(r.status) << "): " << r.message << "\n";
    context.err << "waymark-cli calibrate stereo: " << r.message << "\n";
    return kExitFailure;
  }
  out << "\n";
  PrintViews(out, r.left_views, &r.right_views);
  const StereoRig& rig = *r.rig;
  out << "\n";
  // The joint solve reports only right_from_left's deviations; the ± here are the mono
  // initialisations' (the joint solve shares the plate poses, so they are upper bounds).
  PrintCamera(out, "Left camera (± of the mono solve)", rig.left(), r.left_initial.parameter_std);
  PrintCamera(out, "Right camera (± of the mono solve)", rig.right(),
              r.right_initial.parameter_std);
  const Vector6d e = rig.right_from_left().ToXyzMmEulerDeg();
  out << "right_from_left: x/y/z " << Fixed(e[0], 3) << " / " << Fixed(e[1], 3) << " / "
      << Fixed(e[2], 3) << " mm, a/b/g " << Fixed(e[3], 4) << " / " << Fixed(e[4], 4) << " / "
      << Fixed(e[5], 4) << " deg, baseline " << Fixed(MmFromM(rig.BaselineM()), 3) << " mm\n";
  out << "Mean error (Table 7): left " << Fixed(r.mean_error_left_px, 4) << " px, right "
      << Fixed(r.mean_error_right_px, 4) << " px; RMS " << Fixed(r.rms_px, 4) << " px\n"
      << "Rectification error (Eq. 39): " << Fixed(r.rectification_error_px, 4) << " px; best "
      << "single view (Eq. 40): view " << r.best_single_view << " with "
      << Fixed(r.best_single_view_rectification_error_px, 4) << " px\n";
  bool good = true;
  std::vector<std::string> lines;
  int used = 0;
  int outliers = 0;
  for (std::size_t i = 0; i < r.left_views.size(); ++i) {
    if (r.left_views[i].used && r.right_views[i].used) ++used;
    if (r.left_views[i].outlier || r.right_views[i].outlier) {
      ++outliers;
      lines.push_back("view " + std::to_string(i) + " is an outlier (" +
                      (r.left_views[i].outlier ? r.left_views[i].reason : r.right_views[i].reason) +
                      "); retake or delete it");
    }
  }
  if (r.rms_px > kGoodRmsPx) {
    good = false;
    lines.push_back("reprojection RMS " + Fixed(r.rms_px, 3) + " px is above " +
                    Fixed(kGoodRmsPx, 1) + " px: check focus, lighting and the plate file");
  }
  if (r.rectification_error_px > kGoodRectificationPx) {
    good = false;
    lines.push_back("rectification error " + Fixed(r.rectification_error_px, 3) + " px is above " +
                    Fixed(kGoodRectificationPx, 2) + " px");
  }
  if (used < kRecommendedViews) {
    good = false;
    lines.push_back(std::to_string(used) + " views used in both cameras; capture at least " +
                    std::to_string(kRecommendedViews));
  }
  const auto points = c.plate.Points();
  for (const auto& l :
       CoverageVerdict(rig.left(), points, Observations(d.left), "left", good, out)) {
    lines.push_back(l);
  }
  for (const auto& l :
       CoverageVerdict(rig.right(), points, Observations(d.right), "right", good, out)) {
    lines.push_back(l);
  }
  PrintVerdict(out, good && outliers == 0, lines);

  StereoCalibrationFile file;
  file.rig = rig;
  file.rig_serial = c.manifest.source;
  const std::time_t now = std::time(nullptr);
  char utc[32];
  std::strftime(utc, sizeof(utc), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  file.created_utc = utc;
  file.mean_error_left_px = r.mean_error_left_px;
  file.mean_error_right_px = r.mean_error_right_px;
  file.rectification_error_px = r.rectification_error_px;
  file.view_count = used;
  SaveStereoCalibration(out_file, file);
  out << "\nwrote " << out_file.string();
  if (const auto yaml = args.Value("opencv-yaml")) {
    ExportOpenCvStereoYaml(*yaml, rig);
    out << ", " << *yaml;
  }
  if (const auto ros = args.Value("ros-dir")) {
    std::filesystem::create_directories(*ros);
    ExportRosCameraInfo(std::filesystem::path(*ros) / "left.yaml", rig, true, "left");
    ExportRosCameraInfo(std::filesystem::path(*ros) / "right.yaml", rig, false, "right");
    out << ", " << *ros << "/left.yaml, " << *ros << "/right.yaml";
  }
  out << " (" << Fixed(seconds, 1) << " s)\n";
  return kExitOk;
}

int RunMono(const ParsedArgs& args, CommandContext& context) {
  const std::string camera = args.Required("camera");
  if (camera != "left" && camera != "right") {
    ThrowBadInput("--camera: expected left or right, got '" + camera + "'");
  }
  const bool left = camera == "left";
  const Common c = LoadCommon(args);
  const std::filesystem::path out_file = args.Required("out");
  StderrProgress progress(context.err);
  SubProgress detect_progress(progress, 0.0, 0.4);
  const CaptureCameras which = left ? CaptureCameras::kLeft : CaptureCameras::kRight;
  const CaptureDetections d =
      DetectCapture(c.images, c.manifest, c.plate, which, {}, {}, detect_progress);
  SubProgress solve_progress(progress, 0.4, 1.0);
  const MonoCalibrationResult r = CalibrateMonoCapture(d, c.plate, left, {}, {}, solve_progress);
  std::ostream& out = context.out;
  out << "Mono calibration of the " << camera << " camera: " << c.manifest.views.size()
      << " views (" << d.width << " x " << d.height << "), plate " << c.plate.name() << " ("
      << ToString(c.plate.kind) << ")\nDetection:\n";
  PrintDetections(out, c.manifest, d, which);
  if (!r.IsUsable()) {
    out << "\nCalibration failed (" << ToString(r.status) << "): " << r.message << "\n";
    context.err << "waymark-cli calibrate mono: " << r.message << "\n";
    return kExitFailure;
  }
  out << "\n";
  PrintViews(out, r.views, nullptr);
  out << "\n";
  PrintCamera(out, camera == "left" ? "Left camera" : "Right camera", r.camera, r.parameter_std);
  out << "Mean error (Table 7): " << Fixed(r.mean_error_px, 4) << " px; RMS " << Fixed(r.rms_px, 4)
      << " px; noise estimate " << Fixed(r.noise_estimate_px, 4) << " px\n";
  bool good = true;
  std::vector<std::string> lines;
  int used = 0;
  for (const ViewReport& v : r.views) {
    if (v.used) ++used;
    if (v.outlier) {
      good = false;
      lines.push_back("view " + std::to_string(v.view) + " is an outlier (" + v.reason + ")");
    }
  }
  if (r.rms_px > kGoodRmsPx) {
    good = false;
    lines.push_back("reprojection RMS " + Fixed(r.rms_px, 3) + " px is above " +
                    Fixed(kGoodRmsPx, 1) + " px");
  }
  if (used < kRecommendedViews) {
    good = false;
    lines.push_back(std::to_string(used) + " views used; capture at least " +
                    std::to_string(kRecommendedViews));
  }
  const auto points = c.plate.Points();
  for (const auto& l : CoverageVerdict(r.camera, points, Observations(left ? d.left : d.right),
                                       camera, good, out)) {
    lines.push_back(l);
  }
  PrintVerdict(out, good, lines);
  const Intrinsics& k = r.camera.intrinsics();
  const Distortion& dist = r.camera.distortion();
  nlohmann::json views = nlohmann::json::array();
  for (const ViewReport& v : r.views) {
    views.push_back({{"view", v.view},
                     {"used", v.used},
                     {"outlier", v.outlier},
                     {"reason", v.reason},
                     {"points", v.points},
                     {"rms_px", v.rms_px}});
  }
  WriteJson(out_file, {{"schema_version", 1},
                       {"kind", "mono"},
                       {"camera", camera},
                       {"width_px", r.camera.width()},
                       {"height_px", r.camera.height()},
                       {"fx", k.fx},
                       {"fy", k.fy},
                       {"cx", k.cx},
                       {"cy", k.cy},
                       {"skew", k.skew},
                       {"k1", dist.k1},
                       {"k2", dist.k2},
                       {"k3", dist.k3},
                       {"p1", dist.p1},
                       {"p2", dist.p2},
                       {"parameter_std", r.parameter_std},
                       {"rms_px", r.rms_px},
                       {"mean_error_px", r.mean_error_px},
                       {"views", views}});
  out << "\nwrote " << out_file.string();
  if (const auto yaml = args.Value("opencv-yaml")) {
    ExportOpenCvYaml(*yaml, r.camera);
    out << ", " << *yaml;
  }
  out << "\n";
  return kExitOk;
}

int RunCalibrate(const std::vector<std::string>& raw, CommandContext& context) {
  if (raw.empty()) ThrowBadInput("calibrate needs a subcommand: mono, stereo or handeye");
  const std::string& what = raw[0];
  if (what == "stereo") {
    const ParsedArgs args(raw,
                          OptionSpec{{"images", "plate", "out", "opencv-yaml", "ros-dir"}, {}});
    if (args.positionals().size() != 1)
      ThrowBadInput("calibrate stereo takes no extra arguments");
    return RunStereo(args, context);
  }
  if (what == "mono") {
    const ParsedArgs args(raw, OptionSpec{{"images", "plate", "out", "camera", "opencv-yaml"}, {}});
    if (args.positionals().size() != 1)
      ThrowBadInput("calibrate mono takes no extra arguments");
    return RunMono(args, context);
  }
  if (what == "handeye") {
    return RunCalibrateHandEye(raw, context);
  }
  ThrowBadInput("unknown calibrate subcommand '" + what +
                       "' (expected mono, stereo or handeye)");
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"calibrate", "calibrate cameras (mono, stereo) and hand-eye from a capture directory",
     "Usage:\n"
     "  waymark-cli calibrate stereo --images DIR --plate PLATE.json --out calib.json\n"
     "                               [--opencv-yaml F.yaml] [--ros-dir D]\n"
     "  waymark-cli calibrate mono --images DIR --plate PLATE.json --camera left|right\n"
     "                             --out mono.json [--opencv-yaml F.yaml]\n"
     "  waymark-cli calibrate handeye --images DIR --plate PLATE.json --stereo calib.json\n"
     "                                --out handeye.json\n"
     "DIR is a capture directory (docs/capture.md: capture.json + PNG pairs; `waymark-cli sim\n"
     "capture` renders one). PLATE.json is a plate description (resources/plates/: circle_marks,\n"
     "chessboard or charuco). Prints per-view RMS, outliers with reasons, the rectification\n"
     "error and a verdict; progress goes to stderr. Exit 0 calibrated, 2 bad input, 1 failed.",
     RunCalibrate});

}  // namespace
}  // namespace waymark::cli
