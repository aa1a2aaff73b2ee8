// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/rendered_calibration.h"

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "engine/calibration/camera_calibration.h"
#include "engine/calibration/plate_detection.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/sim/simulated_camera_pair.h"
#include "tests/experiments/stereo_accuracy_experiment.h"

namespace waymark::experiments {

std::vector<std::string> RenderedCalibrationOptions::Validate() const {
  std::vector<std::string> problems;
  if (views < 6 || views > 500) {
    problems.push_back("views: must be within 6..500, got " + std::to_string(views));
  }
  if (!(max_tilt_deg > 0.0 && max_tilt_deg <= 60.0)) {
    problems.push_back("max_tilt_deg: must be within (0, 60], got " + std::to_string(max_tilt_deg));
  }
  if (perspective_iterations < 0 || perspective_iterations > 10) {
    problems.push_back("perspective_iterations: must be within 0..10, got " +
                       std::to_string(perspective_iterations));
  }
  return problems;
}

RenderedCalibration CalibrateRigFromRenders(const sim::Scenario& scenario,
                                            const RenderedCalibrationOptions& options,
                                            ProgressSink& progress) {
  ThrowIfProblems("rendered calibration options", options.Validate());
  const auto start = std::chrono::steady_clock::now();
  // The stereo-accuracy experiment's views: same placements, same plate, same renderer.
  StereoAccuracyOptions placement_options;
  placement_options.scenario = scenario;
  placement_options.views = options.views;
  placement_options.max_tilt_deg = options.max_tilt_deg;
  placement_options.seed = options.seed;
  const PlateScene plate_scene = MakePlateScene(scenario);
  const std::vector<Pose> placements = CalibrationPlacements(placement_options);

  RenderedCalibration out;
  out.options = options;
  const sim::Scenario& s = plate_scene.scenario;
  out.true_rig = StereoRig(s.rig.left.Model(), s.rig.right.Model(), s.right_from_left());
  Pose world_from_left = Pose::Identity();
  sim::SimulatedCameraPair cameras(s, [&world_from_left] { return world_from_left; });
  cameras.Open();
  std::vector<calibration::PlateDetection> left;
  std::vector<calibration::PlateDetection> right;
  for (std::size_t v = 0; v < placements.size(); ++v) {
    world_from_left = WorldFromPlate() * placements[v].inverse();
    const FramePair pair = cameras.Grab();
    ++out.views_rendered;
    calibration::PlateDetection l = calibration::DetectCirclePlate(pair.left, plate_scene.plate);
    calibration::PlateDetection r = calibration::DetectCirclePlate(pair.right, plate_scene.plate);
    if (l.found && r.found) {
      left.push_back(std::move(l));
      right.push_back(std::move(r));
    }
    progress.Report(0.95 * static_cast<double>(v + 1) / static_cast<double>(placements.size()),
                    "calibration views");
  }
  out.views_detected = static_cast<int>(left.size());
  const calibration::StereoCalibrationResult calib = CalibrateWithPerspectiveCorrection(
      s.rig.left.width_px, s.rig.left.height_px, plate_scene.plate, left, right,
      options.perspective_iterations);
  if (!calib.IsUsable() || !calib.rig) {
    throw std::runtime_error("stereo calibration from " + std::to_string(out.views_detected) +
                             " rendered views failed: " + calib.message);
  }
  out.rig = *calib.rig;
  for (std::size_t v = 0; v < calib.left_views.size(); ++v) {
    out.views_used += calib.left_views[v].used && calib.right_views[v].used ? 1 : 0;
  }
  out.rms_px = calib.rms_px;
  out.mean_error_left_px = calib.mean_error_left_px;
  out.mean_error_right_px = calib.mean_error_right_px;
  out.rectification_error_px = calib.rectification_error_px;
  out.left_parameter_std = calib.left_parameter_std;
  out.right_parameter_std = calib.right_parameter_std;
  out.extrinsic_std = calib.extrinsic_std;
  out.baseline_error_mm = MmFromM(out.rig.BaselineM() - out.true_rig.BaselineM());
  const PoseDifference d = Difference(out.true_rig.right_from_left().WithFrames({}, {}),
                                      out.rig.right_from_left().WithFrames({}, {}));
  out.right_from_left_translation_error_mm = MmFromM(d.translation_m);
  out.right_from_left_rotation_error_deg = DegFromRad(d.rotation_rad);
  out.fx_left_error_px = out.rig.left().intrinsics().fx - out.true_rig.left().intrinsics().fx;
  out.fx_right_error_px = out.rig.right().intrinsics().fx - out.true_rig.right().intrinsics().fx;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress.Report(1.0, "calibration solved");
  return out;
}

namespace {

nlohmann::json RigJson(const StereoRig& rig) {
  const auto camera = [](const CameraModel& c) {
    return nlohmann::json{{"width", c.width()},
                          {"height", c.height()},
                          {"parameters_fx_fy_cx_cy_skew_k1_k2_k3_p1_p2", c.Parameters()}};
  };
  const Pose& rfl = rig.right_from_left();
  const Eigen::Vector3d t = rfl.translation();
  const Eigen::Vector3d r = rfl.RotationVector();
  const Vector6d xyz_abg = rfl.ToXyzMmEulerDeg();
  return {{"baseline_mm", MmFromM(rig.BaselineM())},
          {"left", camera(rig.left())},
          {"right", camera(rig.right())},
          {"right_from_left_translation_m", {t.x(), t.y(), t.z()}},
          {"right_from_left_rotation_vector_rad", {r.x(), r.y(), r.z()}},
          {"right_from_left_xyz_mm_abg_deg",
           {xyz_abg[0], xyz_abg[1], xyz_abg[2], xyz_abg[3], xyz_abg[4], xyz_abg[5]}}};
}

const nlohmann::json& Field(const nlohmann::json& j, const std::string& key,
                            const std::string& where) {
  if (!j.is_object() || !j.contains(key)) ThrowBadInput(where + "." + key + ": missing");
  return j.at(key);
}

StereoRig RigFromJson(const nlohmann::json& j, const std::string& where) {
  try {
    const auto camera = [&](const std::string& side) {
      const nlohmann::json& c = Field(j, side, where);
      return CameraModel::FromParameters(
          Field(c, "width", where + "." + side).get<int>(),
          Field(c, "height", where + "." + side).get<int>(),
          Field(c, "parameters_fx_fy_cx_cy_skew_k1_k2_k3_p1_p2", where + "." + side)
              .get<std::vector<double>>());
    };
    const auto t = Field(j, "right_from_left_translation_m", where).get<std::vector<double>>();
    const auto r =
        Field(j, "right_from_left_rotation_vector_rad", where).get<std::vector<double>>();
    if (t.size() != 3 || r.size() != 3) {
      ThrowBadInput(where + ": right_from_left needs 3 translation and 3 rotation values");
    }
    return StereoRig(camera("left"), camera("right"),
                     Pose::FromTranslationRotationVector({t[0], t[1], t[2]}, {r[0], r[1], r[2]}));
  } catch (const nlohmann::json::exception& e) {
    ThrowBadInput(where + ": " + e.what());
  }
}

}  // namespace

std::string RenderedCalibrationJson(const RenderedCalibration& c) {
  const nlohmann::json j = {
      {"how",
       "stereo-accuracy pipeline: circle-mark plate views rendered with the scenario's "
       "rig, DetectCirclePlate, CalibrateWithPerspectiveCorrection"},
      {"views_requested", c.options.views},
      {"max_tilt_deg", c.options.max_tilt_deg},
      {"perspective_iterations", c.options.perspective_iterations},
      {"placement_seed", c.options.seed},
      {"views_rendered", c.views_rendered},
      {"views_detected", c.views_detected},
      {"views_used", c.views_used},
      {"rms_px", c.rms_px},
      {"mean_error_left_px", c.mean_error_left_px},
      {"mean_error_right_px", c.mean_error_right_px},
      {"rectification_error_px", c.rectification_error_px},
      {"left_parameter_std", c.left_parameter_std},
      {"right_parameter_std", c.right_parameter_std},
      {"extrinsic_std_rad_m", c.extrinsic_std},
      {"estimated_rig", RigJson(c.rig)},
      {"true_rig", RigJson(c.true_rig)},
      {"error_vs_truth",
       {{"baseline_mm", c.baseline_error_mm},
        {"right_from_left_translation_mm", c.right_from_left_translation_error_mm},
        {"right_from_left_rotation_deg", c.right_from_left_rotation_error_deg},
        {"fx_left_px", c.fx_left_error_px},
        {"fx_right_px", c.fx_right_error_px}}},
      {"seconds", c.seconds}};
  return j.dump(2);
}

RenderedCalibration RenderedCalibrationFromJson(const std::string& text) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    ThrowBadInput(std::string("calibration JSON: ") + e.what());
  }
  const nlohmann::json& j = root.contains("calibration") ? root["calibration"] : root;
  if (j.is_null()) {
    ThrowBadInput("calibration JSON: \"calibration\" is null (the run used --rig true)");
  }
  const std::string w = "calibration";
  RenderedCalibration c;
  try {
    c.options.views = Field(j, "views_requested", w).get<int>();
    c.options.max_tilt_deg = Field(j, "max_tilt_deg", w).get<double>();
    c.options.perspective_iterations = Field(j, "perspective_iterations", w).get<int>();
    c.options.seed = Field(j, "placement_seed", w).get<std::uint64_t>();
    c.views_rendered = Field(j, "views_rendered", w).get<int>();
    c.views_detected = Field(j, "views_detected", w).get<int>();
    c.views_used = Field(j, "views_used", w).get<int>();
    c.rms_px = Field(j, "rms_px", w).get<double>();
    c.mean_error_left_px = Field(j, "mean_error_left_px", w).get<double>();
    c.mean_error_right_px = Field(j, "mean_error_right_px", w).get<double>();
    c.rectification_error_px = Field(j, "rectification_error_px", w).get<double>();
    c.left_parameter_std = Field(j, "left_parameter_std", w).get<std::vector<double>>();
    c.right_parameter_std = Field(j, "right_parameter_std", w).get<std::vector<double>>();
    c.extrinsic_std = Field(j, "extrinsic_std_rad_m", w).get<std::vector<double>>();
    c.rig = RigFromJson(Field(j, "estimated_rig", w), w + ".estimated_rig");
    c.true_rig = RigFromJson(Field(j, "true_rig", w), w + ".true_rig");
    const nlohmann::json& e = Field(j, "error_vs_truth", w);
    c.baseline_error_mm = Field(e, "baseline_mm", w).get<double>();
    c.right_from_left_translation_error_mm =
        Field(e, "right_from_left_translation_mm", w).get<double>();
    c.right_from_left_rotation_error_deg =
        Field(e, "right_from_left_rotation_deg", w).get<double>();
    c.fx_left_error_px = Field(e, "fx_left_px", w).get<double>();
    c.fx_right_error_px = Field(e, "fx_right_px", w).get<double>();
    c.seconds = Field(j, "seconds", w).get<double>();
  } catch (const nlohmann::json::exception& e) {
    ThrowBadInput(w + ": " + e.what());
  }
  return c;
}

std::vector<PerturbedRig> PerturbedRigs(const RenderedCalibration& c) {
  static const char* const kNames[CameraModel::kParameterCount] = {"fx", "fy", "cx", "cy", "skew",
                                                                   "k1", "k2", "k3", "p1", "p2"};
  static const char* const kExtrinsic[6] = {"rx", "ry", "rz", "tx", "ty", "tz"};
  std::vector<PerturbedRig> out;
  const auto camera = [](const CameraModel& m, int i, double delta) {
    std::vector<double> p = m.Parameters();
    p[static_cast<std::size_t>(i)] += delta;
    return CameraModel::FromParameters(m.width(), m.height(), p);
  };
  const Pose& rfl = c.rig.right_from_left();
  for (int side = 0; side < 2; ++side) {
    const std::vector<double>& std_dev = side == 0 ? c.left_parameter_std : c.right_parameter_std;
    for (int i = 0; i < CameraModel::kParameterCount && i < static_cast<int>(std_dev.size()); ++i) {
      const double s = std_dev[static_cast<std::size_t>(i)];
      if (!(s > 0.0)) continue;
      out.push_back({std::string(side == 0 ? "left." : "right.") + kNames[i],
                     side == 0 ? StereoRig(camera(c.rig.left(), i, s), c.rig.right(), rfl)
                               : StereoRig(c.rig.left(), camera(c.rig.right(), i, s), rfl)});
    }
  }
  for (int i = 0; i < 6 && i < static_cast<int>(c.extrinsic_std.size()); ++i) {
    const double s = c.extrinsic_std[static_cast<std::size_t>(i)];
    if (!(s > 0.0)) continue;
    Eigen::Vector3d r = rfl.RotationVector();
    Eigen::Vector3d t = rfl.translation();
    (i < 3 ? r[i] : t[i - 3]) += s;
    out.push_back({std::string("right_from_left.") + kExtrinsic[i],
                   StereoRig(c.rig.left(), c.rig.right(),
                             Pose::FromTranslationRotationVector(t, r).WithFrames(rfl.target(),
                                                                                  rfl.source()))});
  }
  return out;
}

}  // namespace waymark::experiments
