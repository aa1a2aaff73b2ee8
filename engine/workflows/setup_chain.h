// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// SimSetupChain: the whole teach-free set-up and a pick/place, on the simulated two-station cell
// of a scenario (sim_job_cell.h: the scenario's workstation is the place station, a copy of its
// part and markers the pick station), through the same sessions the GUI's wizards drive, each
// step saved into the store:
//  1. stereo calibration: StereoCalibrationSession on rendered views of the place station's
//     calibration plate (placements of sim::PlanStereoCapture, the pair held by hand);
//  2. hand-eye: HandEyeSession::RunLive, the simulated UR10 (with the scenario's robot errors)
//     carrying the pair, from a start pose above the plate; step 1's stereo calibration;
//  3. the pick station's M2M map and 4. the place station's M2O map: MapBuildSession::RunLive
//     from each station's look pose (steps 1 and 2's calibrations), saved with SaveMapBuild;
//  5. pick/place with a platform redocking: PickPlaceJob through RunSimJob (sim_job.h), the maps
//     read back from the store, the job logged there.
// A step that is not part of this build says so (ChainStepStatus::kNotInBuild); nothing is
// faked. Every step's result carries its session's Verdict and its main numbers.
//
// Ground truth stays in here: the simulator's true values appear only as labelled reference
// numbers of a step (ChainStepResult::reference: the true error of what the step estimated, and
// the true TCP error at pick and place), never as an input of a session. The start poses (where a
// technician would jog the robot: the plate or the part in view) are placed with the truth.
//
// Frames and units: as the sessions (metres and radians inside; the numbers in mm and degrees,
// named with their unit).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/camera/stereo_rig.h"
#include "engine/core/progress.h"
#include "engine/geometry/pose.h"
#include "engine/sim/scenario.h"
#include "engine/store/store.h"
#include "engine/workflows/verdict.h"

namespace waymark::workflows {

struct SetupChainOptions {
  int width_px = 0;            // render size of both cameras; 0 (with height_px): the scenario's
  int height_px = 0;           // aspect ratio within 1 % of the scenario's (sim::SetResolution)
  int render_threads = 0;      // renderer threads; 0: all hardware threads
  int stereo_views = 12;       // plate placements of the stereo calibration, [6, 200]
  int hand_eye_poses = 12;     // automatic hand-eye poses, [6, 200]
  int map_views = 6;           // map views per station, [2, 100]
  int map_grabs_per_view = 2;  // stereo pairs per map view (thesis: 35), [1, 100]
  int support_points = 7;      // support points of each approach (thesis 5.8: 7, 15, 30), [2, 100]
  std::string rig_serial = "demo-rig";     // the stereo rig's serial in the store
  std::string robot_serial = "demo-ur10";  // the robot controller's serial in the store

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

enum class ChainStep { kStereo, kHandEye, kPickMap, kPlaceMap, kPickPlace };
constexpr int kChainSteps = 5;
// "stereo calibration", "hand-eye calibration", "M2M map of the pick station", "M2O map of the
// place station", "pick/place"
std::string ToString(ChainStep step);

enum class ChainStepStatus {
  kDone,        // the session ran and gave a result (its verdict says how good)
  kFailed,      // the session ran and gave no usable result (message says why)
  kNotInBuild,  // this build has no session for the step
  kSkipped,     // an earlier step failed or is missing
};
std::string ToString(ChainStepStatus status);  // "done", "failed", "not in this build", ...

// A number of a step: name with its unit ("rms_px"), value, and a label for people.
struct ChainNumber {
  std::string key;    // stable JSON key, unit in the name
  std::string label;  // plain words with the unit, e.g. "stereo RMS [px]"
  double value = 0.0;
};

struct ChainStepResult {
  ChainStep step = ChainStep::kStereo;
  ChainStepStatus status = ChainStepStatus::kSkipped;
  Verdict verdict;      // the session's (kDone)
  std::string message;  // kFailed, kNotInBuild, kSkipped: why, in plain words
  std::string saved;    // what was saved, e.g. "stereo calibration 1 of rig demo-rig (active)"
  std::int64_t saved_id = 0;           // its store id (0: nothing saved)
  std::vector<ChainNumber> numbers;    // the session's own numbers (what the GUI shows)
  std::vector<ChainNumber> reference;  // simulator ground truth: true errors (reference only)
  double seconds = 0.0;                // wall time

  bool Ok() const { return status == ChainStepStatus::kDone && verdict.IsUsable(); }
};

struct SetupChainResult {
  std::vector<ChainStepResult> steps;  // in order, every step (skipped ones included)
  double seconds = 0.0;
  bool Ok() const;  // every step done with a usable verdict
};

class SimSetupChain {
 public:
  // Builds the simulated two-station cell of `scenario` (the platform docked at the pick
  // station). Throws BadInput for invalid options, a scenario without a calibration plate, and
  // one the job cell refuses (no part, fewer than two markers).
  SimSetupChain(sim::Scenario scenario, store::Store& store, SetupChainOptions options = {});
  ~SimSetupChain();
  SimSetupChain(const SimSetupChain&) = delete;
  SimSetupChain& operator=(const SimSetupChain&) = delete;

  // The steps one by one (each needs the previous one's result: BadInput otherwise).
  ChainStepResult CalibrateStereo(const CancellationToken& cancel = {},
                                  ProgressSink& progress = NullProgress::Instance());
  ChainStepResult CalibrateHandEye(const CancellationToken& cancel = {},
                                   ProgressSink& progress = NullProgress::Instance());
  ChainStepResult BuildPickMap(const CancellationToken& cancel = {},
                               ProgressSink& progress = NullProgress::Instance());
  ChainStepResult BuildPlaceMap(const CancellationToken& cancel = {},
                                ProgressSink& progress = NullProgress::Instance());
  ChainStepResult RunPickPlace(const CancellationToken& cancel = {},
                               ProgressSink& progress = NullProgress::Instance());

  // Every step in order; after a step without a usable result the later ones are kSkipped.
  // `on_step` (optional) sees each step's result as soon as it is known.
  SetupChainResult Run(const CancellationToken& cancel = {},
                       ProgressSink& progress = NullProgress::Instance(),
                       const std::function<void(const ChainStepResult&)>& on_step = {});

  const sim::Scenario& scenario() const;
  const SetupChainOptions& options() const { return options_; }

 private:
  struct Cell;
  SetupChainOptions options_;
  store::Store& store_;
  std::unique_ptr<Cell> cell_;
  ChainStepResult BuildMap(bool pick, const CancellationToken& cancel, ProgressSink& progress);

  std::optional<StereoRig> rig_;            // step 1
  std::optional<Pose> flange_from_camera_;  // step 2
  store::RobotId robot_id_;                 // step 2's robot record
  std::optional<store::MapId> pick_map_;    // step 3
  std::optional<store::MapId> place_map_;   // step 4
};

}  // namespace waymark::workflows
