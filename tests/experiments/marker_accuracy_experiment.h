// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Experiment `marker-accuracy` (thesis 5.5) on the simulator, for one marker type: the measurement
// plate with four markers at 170 mm (±0.1 mm print accuracy) under the stereo pair, looking
// straight down from a detection height (450 mm, and 300 / 600 mm for the height study 5.5.5):
// - 70 static detections of the plate: repeatability range_rep / tol_rep of X, Y, Z, α, β, γ
//   (Tables 17–20, Table 21);
// - 70 random placements of the plate in the table plane: distances A/B, F/G, A/F, B/G against
//   the nominal 170 mm, tol, tol_XY worst / best case (Eq. 108–123 = Eq. 98–99), deviation of
//   Z, α and β from a best-fit plane (Figures 99–110, Tables 22–23), tol_w (Table 55) and the
//   subpixel accuracy from the range of Z (Table 24, Eq. 42);
// - what the thesis could not measure: the error of every pose against the simulator's truth
//   and of every distance against the as-printed plate.
// Binocular types are evaluated with both frame constructions of stereo_pose.h (rigid fit of the
// layout and the thesis's frame from the points, Eq. 66–69); ARTM-M with DetectMono.
// End to end by default, as the thesis measured: the stereo rig is first calibrated from rendered
// views of the circle-mark plate (rendered_calibration.h), and the markers are measured with that
// ESTIMATED rig, so the calibration error reaches the numbers. A row measured with the
// simulator's TRUE rig on the very same images stays beside it as a reference (not reachable in
// practice); the difference between the two rows is the calibration's share.
// Units in the results: mm and degrees, as the thesis's tables.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/progress.h"
#include "engine/geometry/statistics.h"
#include "engine/markers/stereo_pose.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/handeye_experiment.h"
#include "tests/experiments/marker_kits.h"
#include "tests/experiments/marker_plate.h"
#include "tests/experiments/pose_spread.h"
#include "tests/experiments/rendered_calibration.h"

namespace waymark::experiments {

// The rig a row is measured with.
enum class RigSource {
  kEstimated,  // calibrated from rendered views: the result
  kTrue,       // the simulator's truth: a reference, not reachable in practice
};
// Which rigs measure (the CLI's --rig).
enum class RigChoice { kEstimated, kTrue, kBoth };
std::optional<RigChoice> ParseRigChoice(std::string_view text);  // "estimated", "true", "both"
std::string_view RigSourceName(RigSource source);                // "estimated", "true"
// "estimated rig (calibrated from rendered views)", "true rig (reference, not reachable in
// practice)".
std::string_view RigSourceLabel(RigSource source);

struct MarkerAccuracyOptions {
  int static_detections = 70;  // grabs of the static plate (Tables 17–21)
  int placements = 70;         // random plate positions in the plane
  std::vector<double> heights_mm = {300.0, 450.0, 600.0};  // detection heights (5.5.5)
  double reference_height_mm = 450.0;                      // the height of Tables 17–20 and 55
  double max_yaw_deg = 30.0;        // random in-plane rotation of the plate, ± deg
  double margin_px = 12.0;          // a marker counts as in view with this margin
  int max_placement_tries = 20000;  // rejection sampling of in-view placements
  MarkerPlateOptions plate;
  std::uint64_t seed = 1;                  // placements, print errors and noise derive from it
  RigChoice rigs = RigChoice::kBoth;       // estimated (the result) and/or true (reference)
  RenderedCalibrationOptions calibration;  // how the estimated rig is calibrated

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

struct GroundTruthErrors {
  int count = 0;
  double mean_translation_mm = 0.0;
  double rms_translation_mm = 0.0;
  double max_translation_mm = 0.0;
  double mean_rotation_deg = 0.0;
  double max_rotation_deg = 0.0;
  std::array<double, 3> mean_xyz_mm{};  // systematic part (bias) in the camera frame
};

struct DistanceRow {
  std::string pair;            // "A/B"
  SampleStats measured_mm;     // over the placements where both markers were found
  double as_printed_mm = 0.0;  // true distance on the simulated plate
  double mean_error_mm = 0.0;  // mean(measured) - as printed
};

struct HeightResult {
  double height_mm = 0.0;
  int expected_static = 0;  // markers x grabs
  int detected_static = 0;
  Spread6 repeatability;  // worst of the four markers per component
  std::vector<Spread6> repeatability_per_marker;
  GroundTruthErrors static_truth;

  bool all_four_required = true;  // false when the plate does not fit in view (300 mm)
  int placements = 0;
  int expected_placement_markers = 0;
  int detected_placement_markers = 0;
  std::vector<DistanceRow> distances;
  double distance_tol_mm = 0.0;            // ± tol of the distances about their pair means
  double max_abs_mean_deviation_mm = 0.0;  // max |170 - mean|
  // Eq. 108/112/116/120 as printed: (max dev + mtol/2 + tol/2) / 2 with tol its ± value.
  double tol_xy_w_mm = 0.0;
  double tol_xy_b_mm = 0.0;
  // Eq. 98/99 read strictly (tol as the full width 2 x ±tol, as in 5.3).
  double tol_xy_w_strict_mm = 0.0;
  double tol_xy_b_strict_mm = 0.0;
  std::array<double, 3> plane_range{};  // Z [mm], α, β [deg]
  std::array<double, 3> plane_tol{};
  double tol_w_mm = 0.0;  // Eq. 110 etc.: sqrt(tol_XY_w^2 + tol_Z^2) (Table 55)
  double tol_b_mm = 0.0;
  double subpixel_px = 0.0;  // Table 24: range_Z * B * f / (2 * z^2)
  GroundTruthErrors placement_truth;
  double distance_truth_rms_mm = 0.0;  // measured - as printed, over every distance
  double distance_truth_max_mm = 0.0;
  double true_plane_rms_mm = 0.0;  // true marker positions off the fitted plane (sanity: 0)
};

struct MethodResult {
  std::string method;  // "rigid-fit", "thesis-frame", "mono-pnp"
  RigSource rig_source = RigSource::kEstimated;
  StereoRig rig;  // the rig this row measured with (the estimate or the truth)
  std::vector<HeightResult> heights;
};

struct MarkerAccuracyResult {
  markers::MarkerType type = markers::MarkerType::kFpm;
  // Estimated-rig rows first (the first is the default, reported in the tables), then the
  // true-rig reference rows, each rig with every frame method.
  std::vector<MethodResult> methods;
  std::optional<RenderedCalibration> calibration;  // set when an estimated rig measured
  int width_px = 0;
  int height_px = 0;
  double seconds = 0.0;
};

// Calibrates the rig from renders of `scenario` first when options.rigs includes the estimate.
MarkerAccuracyResult RunMarkerAccuracy(const sim::Scenario& scenario, const MarkerKit& kit,
                                       const MarkerAccuracyOptions& options,
                                       ProgressSink& progress = NullProgress::Instance());
// The same with a calibration made beforehand by CalibrateRigFromRenders on the same scenario
// (one calibration shared by several runs); options.calibration is then not used. `calibration`
// may be null only when options.rigs is kTrue.
MarkerAccuracyResult RunMarkerAccuracyWithCalibration(
    const sim::Scenario& scenario, const MarkerKit& kit, const MarkerAccuracyOptions& options,
    const RenderedCalibration* calibration, ProgressSink& progress = NullProgress::Instance());

// JSON (with the thesis's values beside ours) and Markdown tables.
ExperimentReport FormatMarkerAccuracy(const MarkerAccuracyResult& result,
                                      const MarkerAccuracyOptions& options);

}  // namespace waymark::experiments
