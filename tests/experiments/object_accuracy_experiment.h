// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Experiment `object-accuracy` (thesis 5.4) on the simulator: the demo part (the "real part"
// with rounded edges and tolerances is drawn, the CAD model is given to the detector) found by
// SBM, SBM-SOT, SBM-ECT and the joint stereo refinement (engine/detection/stereo_detection.h),
// end to end: the stereo rig is first calibrated from rendered views of the circle-mark plate
// (rendered_calibration.h) and the shape models and every detection use that ESTIMATED rig. The
// simulator's true rig measures the same images only in a labelled reference row.
//
// 1. Measurement plate (5.4.1–5.4.3, Figure 80/81): four dowel positions P0–P3 (a rectangle,
//    P0/P1 and P2/P3 along x, P0/P2 and P1/P3 along y), each placement off its nominal spot by a
//    random offset within ±0.3 mm (the plate's manufacturing tolerance, drawn per placement), a
//    "caliper value" per distance (true distance + a uniform error within ±caliper_tol / 2).
//    `grabs` static grabs per position (new sensor noise each grab):
//    - Tables 11–13: range_rep / tol_rep of X, Y, Z [mm], α, β, γ [deg] (worst of P0..P3);
//    - Figures 82/85/88, Eq. 102–107: the distances P0/P1, P2/P3, P0/P2, P1/P3, P0/P3, P1/P2 (per
//      grab), their tol, the worst / best case tol_XY against the caliper values.
// 2. `placements` random placements of the part on the plate (one plane; position and a yaw
//    whose views stay inside the shape model's pose range): deviation of Z, α, β from a best-fit
//    plane (tol_Z, tol_α, tol_β, Figures 83–90).
// 3. The 5.4.4 error cases, the part static at P0: reference (light from all sides, good
//    calibration: Table 14), focal length 0.1 mm shorter in the calibration (Table 15), poor
//    illumination (grazing light, low ambient: Table 16), the shadowed chamfer (one half of the
//    hole's chamfer dark, Figures 94–95).
// 4. Beside every figure the thesis could not measure: the true pose error against the
//    simulator's truth (mean / max mm and deg), the outlier flags (how many, how many true
//    outliers with a true error above 1 mm were missed, how many good poses were flagged).
// 5. Baseline in the same run: OpenCV's LINE-2D (cv::linemod, line2d_baseline.h) with templates
//    rendered from the CAD model over the same pose range, on the same left images: success
//    rate, pose error, time.
// 6. No-object check: `clutter_scenes` scenes without the part (clutter patterns, markers, plates)
//    at a small resolution: every detection there is false (target 0).
// Units in the results: mm and degrees, as the thesis's tables; seconds.

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/cad/cad_model.h"
#include "engine/camera/frame_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/core/progress.h"
#include "engine/detection/stereo_detection.h"
#include "engine/geometry/pose.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"
#include "tests/experiments/handeye_experiment.h"  // ExperimentReport
#include "tests/experiments/pose_spread.h"
#include "tests/experiments/rendered_calibration.h"

namespace waymark::experiments {

// Light set-ups of the part bench (5.4.4).
enum class Illumination {
  kAllSides,        // diffuse: high ambient and one light straight above (homogeneous)
  kGrazing,         // one light at 8° elevation, low ambient ("poor illumination")
  kShadowedChamfer  // one light from the side at 40°, almost no ambient: half the chamfer dark
};
const char* ToString(Illumination illumination);

// A stereo pair above the measurement plate with the demo part on it (render once, expose many
// times). The left camera looks down at the plate from `distance_m` along its optical axis,
// tilted by `tilt_deg` about its x axis (the thesis's views had α ≈ -17°).
struct PartBenchOptions {
  double distance_m = 0.44;        // left camera to the plate centre along the optical axis
  double tilt_deg = 8.0;           // camera tilt about its x axis
  double plate_size_x_mm = 360.0;  // measurement plate (a uniform aluminium plate)
  double plate_size_y_mm = 300.0;
  double plate_thickness_mm = 10.0;  // plate top above the table
  double margin_px = 20.0;           // the part's bounding box stays this far inside both images
};

class PartBench {
 public:
  // Real part drawn (scenario's demo real part), CAD part given to the detector. The scenario's
  // rig, noise, exposure and render options are used; its workstation is replaced.
  PartBench(const sim::Scenario& scenario, const PartBenchOptions& options);

  // Pose of the part lying on the plate: position of its origin in the plate frame (plate
  // centre below the middle of the stereo overlap) and rotation about the plate normal.
  Pose WorldFromPart(double x_m, double y_m, double yaw_rad) const;
  void SetPartPose(const Pose& world_from_part);
  void RemovePart();  // clutter scenes: no part
  void SetIllumination(Illumination illumination);
  // Extra planes for clutter scenes (cleared by ClearExtraPlanes).
  void AddPlane(sim::ScenePlane plane);
  void ClearExtraPlanes();

  // True when the part's bounding box projects into both images with the margin to spare.
  bool PartInView(const Pose& world_from_part) const;
  // Latitude / longitude (deg) and distance (m) of camera `right ? right : left` seen from the
  // part (the shape model's pose-range convention, shape_model.h: latitude 90° above +z).
  Eigen::Vector3d ViewAngles(const Pose& world_from_part, bool right) const;

  void Render();
  FramePair Expose(std::uint64_t exposure_index) const;

  Pose TrueLeftFromPart() const;  // ground truth at the current part pose
  const StereoRig& true_rig() const { return rig_; }
  const Pose& world_from_left() const { return world_from_left_; }
  const sim::Scenario& scenario() const { return scenario_; }
  const cad::Mesh& cad_mesh() const { return *cad_mesh_; }
  double render_seconds() const { return render_seconds_; }

 private:
  sim::Scenario scenario_;
  PartBenchOptions options_;
  sim::Scene scene_;
  std::size_t fixed_planes_ = 0;
  std::shared_ptr<const cad::Mesh> cad_mesh_;
  std::shared_ptr<const cad::Mesh> real_mesh_;
  std::unique_ptr<sim::Renderer> renderer_;
  StereoRig rig_;
  Pose world_from_left_, world_from_right_;
  Pose world_from_plate_;
  Pose world_from_part_;
  bool has_part_ = true;
  sim::RadianceImage left_, right_;
  double render_seconds_ = 0.0;
};

// Clutter for a scene without the part (the bench's part removed): a clutter pattern, square
// markers, a calibration plate and plain plates on the measurement plate, random for the seed
// (ClearExtraPlanes first).
void AddClutter(PartBench& bench, std::uint64_t seed);

// The scenario's camera resolution divided by `divisor` (1, 2, 4): full, half, quarter.
sim::Scenario ScenarioAtResolution(const sim::Scenario& scenario, int divisor);
// The estimated rig of a calibration made at the scenario's size, mapped to `small` (another
// resolution of the same cameras, SetResolution): focal lengths scaled, principal points moved
// as the true ones move. For the clutter scenes (a detector at a small size).
StereoRig ScaleRig(const StereoRig& estimate, const StereoRig& true_full,
                   const StereoRig& true_small);

struct ObjectAccuracyOptions {
  sim::Scenario scenario = sim::DefaultScenario();  // rig, noise, rendering; workstation replaced
  std::vector<detection::StereoMethod> methods = {
      detection::StereoMethod::kSbm, detection::StereoMethod::kSot, detection::StereoMethod::kEct,
      detection::StereoMethod::kJoint};
  int grabs = 70;              // static grabs per plate position (Tables 11–13)
  int placements = 70;         // random placements in the plate plane (Figures 83–90)
  int error_case_grabs = 10;   // grabs per 5.4.4 case
  int clutter_scenes = 200;    // scenes without the part (target: no detection)
  int clutter_width_px = 640;  // clutter scenes at this width (aspect kept; not above the run's)
  bool reference_true_rig = true;   // also measure with the true rig (reference row)
  int reference_grabs = 10;         // reference row: the first grabs per position measured again
  bool baseline = true;             // LINE-2D baseline
  int baseline_roll_step_deg = 15;  // LINE-2D template roll step
  double position_spacing_x_mm = 140.0;  // P0/P1 and P2/P3
  double position_spacing_y_mm = 130.0;  // P0/P2 and P1/P3
  double position_tolerance_mm = 0.3;    // ± distance tolerance of the plate positions
  double caliper_tol_mm = 0.1;           // the caliper's tolerance (full width, Eq. 102)
  double outlier_mm = 1.0;               // a pose with a larger true error is a true outlier
  double focal_error_mm = 0.1;           // 5.4.4: focal length shortened in the calibration
  PartBenchOptions bench;
  detection::PoseRange pose_range = detection::DemoPartPoseRange();  // shape models (5.4)
  detection::ShapeModelOptions model;                                // range replaced by pose_range
  detection::StereoDetectionOptions detection;                       // method replaced per row
  std::filesystem::path save_images;  // folder for the first grab of P0 (PNG pair); empty: none
  std::filesystem::path model_cache;  // shape-model cache folder; empty: build every run
  RenderedCalibrationOptions calibration;
  std::uint64_t seed = 1;  // placements, offsets and noise derive from it

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// True errors and outlier flags of a set of detections.
struct TruthSummary {
  int attempts = 0;    // images searched
  int detections = 0;  // a pose came back
  double mean_mm = 0.0, max_mm = 0.0, rms_mm = 0.0;
  double mean_deg = 0.0, max_deg = 0.0;
  std::array<double, 3> bias_mm{};      // mean (estimate - truth), left camera frame
  int flagged = 0;                      // detections with an outlier flag
  int true_outliers = 0;                // true translation error above outlier_mm
  int missed_outliers = 0;              // true outliers without a flag
  int good_flagged = 0;                 // flagged although the true error is below outlier_mm
  std::vector<std::string> flag_rules;  // "rule: count"
  double mean_seconds = 0.0, max_seconds = 0.0;  // Detect wall time
};

struct DistanceEval {
  std::string pair;  // "P0/P1"
  double nominal_mm = 0.0, true_mm = 0.0, caliper_mm = 0.0;
  int count = 0;
  double mean_mm = 0.0, min_mm = 0.0, max_mm = 0.0, std_mm = 0.0;
  double mean_minus_true_mm = 0.0;
};

struct MethodRow {
  detection::StereoMethod method = detection::StereoMethod::kEct;
  bool true_rig = false;  // the reference row
  // Plate (static).
  Spread6 repeatability;  // worst of P0..P3 per component
  std::vector<Spread6> per_position;
  TruthSummary static_truth;
  std::vector<DistanceEval> distances;
  double distance_tol_mm = 0.0;  // ± (pooled std about the pair means, ThesisTol)
  double max_abs_caliper_deviation_mm = 0.0;
  double tol_xy_w_mm = 0.0, tol_xy_b_mm = 0.0;  // Eq. 102–107
  // Placements.
  int plane_points = 0;
  std::array<double, 3> plane_range{};  // Z [mm], α, β [deg]
  std::array<double, 3> plane_tol{};
  std::array<double, 3> plane_tol_unflagged{};  // the same without the flagged poses
  int plane_points_unflagged = 0;
  TruthSummary placement_truth;
};

struct ErrorCaseRow {
  std::string name;  // "reference", "focal_-0.1mm", "poor_illumination", "shadowed_chamfer"
  detection::StereoMethod method = detection::StereoMethod::kEct;
  int detections = 0;
  std::array<double, 6> mean_pose{};        // X, Y, Z mm, α, β, γ deg (left camera frame)
  std::array<double, 6> minus_reference{};  // mean pose - the reference case's mean pose
  TruthSummary truth;
};

struct BaselineResult {
  std::string name = "LINE-2D (cv::linemod)";
  int templates = 0;
  double template_seconds = 0.0;  // rendering and training
  int images = 0;
  int found = 0;
  int successes = 0;  // found and within success_mm / success_deg of the truth
  double success_mm = 5.0, success_deg = 5.0;
  double mean_mm = 0.0, max_mm = 0.0, mean_deg = 0.0, max_deg = 0.0;  // over found
  double mean_seconds = 0.0, max_seconds = 0.0;
  // Ours on the same images (estimated rig), per method.
  struct Ours {
    detection::StereoMethod method = detection::StereoMethod::kEct;
    int found = 0, successes = 0;
    double mean_mm = 0.0, mean_deg = 0.0, mean_seconds = 0.0;
  };
  std::vector<Ours> ours;
};

struct ClutterCheck {
  int scenes = 0;
  int width_px = 0, height_px = 0;
  std::vector<std::pair<std::string, int>> detections;  // method -> scenes with a detection
  std::vector<std::string> examples;                    // "scene 3 sbm: score 0.74"
  int candidates = 0;                                   // search candidates verified (all methods)
  std::vector<std::string> rejections;  // "rule: count" of the verification's rejections
  double seconds = 0.0;
};

struct ObjectAccuracyResult {
  int width_px = 0, height_px = 0;
  std::uint64_t seed = 0;
  std::optional<RenderedCalibration> calibration;
  std::vector<std::array<double, 2>> positions_nominal_mm;  // P0..P3 in the plate plane
  std::vector<std::array<double, 2>> positions_true_mm;
  double shape_model_seconds = 0.0;  // both cameras (load time when from the cache)
  bool shape_model_cached = false;
  std::size_t shape_model_views = 0, shape_model_points = 0;
  int placement_tries = 0;
  std::vector<MethodRow> rows;  // estimated rig (per method), then the true-rig reference rows
  std::vector<ErrorCaseRow> error_cases;
  std::optional<BaselineResult> baseline;
  std::optional<ClutterCheck> clutter;
  double render_seconds = 0.0;
  double seconds = 0.0;
};

// Throws std::invalid_argument listing every problem of the options.
ObjectAccuracyResult RunObjectAccuracy(const ObjectAccuracyOptions& options,
                                       ProgressSink& progress = NullProgress::Instance());

// JSON (the thesis's values beside ours, labelled) and Markdown tables.
ExperimentReport FormatObjectAccuracy(const ObjectAccuracyResult& result,
                                      const ObjectAccuracyOptions& options);

}  // namespace waymark::experiments
