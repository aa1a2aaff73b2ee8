// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The stereo calibration an experiment must measure with: the scenario's rig calibrated from
// rendered views of its calibration plate, as a technician would calibrate before measuring
// (thesis 5.2: 60 views of the circle-mark plate, a third flat, the rest tilted). Experiments
// that measured with the simulator's true rig flattered themselves: no calibration error reached
// their numbers, while the thesis's did include it.
//
// The pipeline is the stereo-accuracy experiment's (stereo_accuracy_experiment.h): its
// calibration placements (CalibrationPlacements), rendered by SimulatedCameraPair, detected by
// DetectCirclePlate, solved by CalibrateWithPerspectiveCorrection. No third pipeline.
//
// The truth (true_rig) is kept beside the estimate only for the reference rows and the
// comparisons the thesis could not make; it never reaches a measurement made with `rig`.
// Units: metres and pixels inside, mm / px / degrees in the summary fields.

#include <cstdint>
#include <string>
#include <vector>

#include "engine/camera/stereo_rig.h"
#include "engine/core/progress.h"
#include "engine/sim/scenario.h"

namespace waymark::experiments {

struct RenderedCalibrationOptions {
  int views = 60;                  // calibration placements (thesis 5.2: 60 images)
  double max_tilt_deg = 30.0;      // tilt of the tilted two thirds of the views, degrees
  int perspective_iterations = 2;  // mark-centre correction + recalibration rounds
  std::uint64_t seed = 1;          // placements (the scenario's seed drives noise and print)

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

struct RenderedCalibration {
  RenderedCalibrationOptions options;  // what it was made with
  StereoRig rig;                       // the estimate: what measurements use
  StereoRig true_rig;                  // the scenario's rig: reference rows and comparisons only
  int views_rendered = 0;
  int views_detected = 0;           // plate found in both images
  int views_used = 0;               // used by the final solve in both cameras
  double rms_px = 0.0;              // final joint solve
  double mean_error_left_px = 0.0;  // Table 7
  double mean_error_right_px = 0.0;
  double rectification_error_px = 0.0;  // Eq. 39
  // Reported standard deviations: per camera the 10 parameters of CameraModel::Parameters()
  // ([fx, fy, cx, cy, skew, k1, k2, k3, p1, p2]), right_from_left [rx, ry, rz rad, tx, ty, tz m]
  // (rotation vector and translation, the solver's parametrisation).
  std::vector<double> left_parameter_std;
  std::vector<double> right_parameter_std;
  std::vector<double> extrinsic_std;
  // Against the truth (not measurable in practice).
  double baseline_error_mm = 0.0;  // |t| estimated - true
  double right_from_left_translation_error_mm = 0.0;
  double right_from_left_rotation_error_deg = 0.0;
  double fx_left_error_px = 0.0;  // estimate - truth
  double fx_right_error_px = 0.0;
  double seconds = 0.0;
};

// Renders, detects and calibrates. Throws std::invalid_argument for bad options or a scenario
// without a calibration plate, std::runtime_error when the calibration fails (the message
// names the solver's reason).
RenderedCalibration CalibrateRigFromRenders(const sim::Scenario& scenario,
                                            const RenderedCalibrationOptions& options,
                                            ProgressSink& progress = NullProgress::Instance());

// JSON of everything above (rigs with full precision), and back: one calibration can serve several
// experiment runs (`waymark-cli experiment marker-accuracy --calibration R.json`). The reader
// accepts the object itself or an experiment output holding it under "calibration"; it throws
// BadInput naming the field when something is missing.
std::string RenderedCalibrationJson(const RenderedCalibration& calibration);
RenderedCalibration RenderedCalibrationFromJson(const std::string& json);

// The estimated rig with one calibrated parameter moved by its reported standard deviation, for
// every parameter with a non-zero one ("left.fx", "right_from_left.ty", ...). A quantity q
// measured with the rig has a calibration-induced standard deviation of at most
// sum_i |q(rig_i) - q(rig)| whatever the parameters' correlations (the standard deviation of a
// sum is at most the sum of the standard deviations), to first order.
struct PerturbedRig {
  std::string parameter;
  StereoRig rig;
};
std::vector<PerturbedRig> PerturbedRigs(const RenderedCalibration& calibration);

}  // namespace waymark::experiments
