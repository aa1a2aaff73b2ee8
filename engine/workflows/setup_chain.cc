// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/setup_chain.h"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "engine/cad/cad_model.h"
#include "engine/calibration/plate_description.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/detection/shape_model.h"
#include "engine/markers/detector_factory.h"
#include "engine/robot/kinematics.h"
#include "engine/sim/capture_plan.h"
#include "engine/sim/simulated_camera_pair.h"
#include "engine/store/content_hash.h"
#include "engine/workflows/hand_eye_session.h"
#include "engine/workflows/hand_eye_store.h"
#include "engine/workflows/map_build_session.h"
#include "engine/workflows/map_store.h"
#include "engine/workflows/sim_capture.h"
#include "engine/workflows/sim_job.h"
#include "engine/workflows/sim_job_cell.h"
#include "engine/workflows/stereo_calibration_session.h"

namespace waymark::workflows {

std::vector<std::string> SetupChainOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  if ((width_px == 0) != (height_px == 0)) {
    problems.push_back("width_px, height_px: give both or neither, got " +
                       std::to_string(width_px) + " x " + std::to_string(height_px));
  } else if (width_px != 0) {
    check(width_px >= 160 && width_px <= 8192, "width_px", width_px, "must be in [160, 8192]");
    check(height_px >= 128 && height_px <= 8192, "height_px", height_px, "must be in [128, 8192]");
  }
  check(render_threads >= 0 && render_threads <= 256, "render_threads", render_threads,
        "must be in [0, 256]");
  check(stereo_views >= 6 && stereo_views <= 200, "stereo_views", stereo_views,
        "must be in [6, 200]");
  check(hand_eye_poses >= 6 && hand_eye_poses <= 200, "hand_eye_poses", hand_eye_poses,
        "must be in [6, 200]");
  check(map_views >= 2 && map_views <= 100, "map_views", map_views, "must be in [2, 100]");
  check(map_grabs_per_view >= 1 && map_grabs_per_view <= 100, "map_grabs_per_view",
        map_grabs_per_view, "must be in [1, 100]");
  check(support_points >= 2 && support_points <= 100, "support_points", support_points,
        "must be in [2, 100]");
  if (rig_serial.empty()) problems.push_back("rig_serial: must not be empty");
  if (robot_serial.empty()) problems.push_back("robot_serial: must not be empty");
  return problems;
}

std::string ToString(ChainStep step) {
  switch (step) {
    case ChainStep::kStereo:
      return "stereo calibration";
    case ChainStep::kHandEye:
      return "hand-eye calibration";
    case ChainStep::kPickMap:
      return "M2M map of the pick station";
    case ChainStep::kPlaceMap:
      return "M2O map of the place station";
    case ChainStep::kPickPlace:
      return "pick/place";
  }
  return "?";
}

std::string ToString(ChainStepStatus status) {
  switch (status) {
    case ChainStepStatus::kDone:
      return "done";
    case ChainStepStatus::kFailed:
      return "failed";
    case ChainStepStatus::kNotInBuild:
      return "not in this build";
    case ChainStepStatus::kSkipped:
      return "skipped";
  }
  return "?";
}

bool SetupChainResult::Ok() const {
  return !steps.empty() &&
         std::all_of(steps.begin(), steps.end(), [](const ChainStepResult& s) { return s.Ok(); });
}

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The mechanical drawing's hand-eye the live session plans its poses with: the simulated
// mounting off by a few millimetres and about a degree, as a real bracket's drawing is. Only the
// planner sees it; the calibration starts from its own closed form.
Pose DrawingFlangeFromCamera(const sim::Scenario& scenario) {
  Vector6d offset;
  offset << 1.5, -2.0, 1.0, 0.8, -0.6, 0.5;  // mm, degrees
  return scenario.rig.flange_from_camera.WithFrames({}, {}) * Pose::FromXyzMmEulerDeg(offset);
}

void AddNumber(std::vector<ChainNumber>& numbers, std::string key, std::string label,
               double value) {
  numbers.push_back({std::move(key), std::move(label), value});
}

// The CAD model of the scenario's first part (what the algorithms get) and the SHA-256 of its
// file (the store's CadModelRecord); a built-in model is hashed by its name.
struct PartModel {
  cad::CadModel cad;
  std::string hash;
  std::string file;
};

PartModel LoadPartModel(const sim::Scenario& scenario) {
  const sim::PartPlacement& part = scenario.workstation.parts.front();
  PartModel m;
  m.file = part.cad_model;
  if (part.cad_model.rfind("builtin:", 0) == 0) {
    const std::shared_ptr<const cad::Mesh> mesh =
        sim::LoadPartModel(scenario, part.cad_model, part.metres_per_unit);
    m.cad = cad::ModelFromMesh(*mesh, part.name);
    m.hash = store::Sha256Hex(std::string_view(part.cad_model));
  } else {
    const std::filesystem::path path = scenario.ResolvePath(part.cad_model);
    cad::CadImportOptions import;
    import.metres_per_unit = part.metres_per_unit;
    m.cad = cad::ImportCadModel(path, import);
    std::ifstream in(path, std::ios::binary);
    const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in),
                                          std::istreambuf_iterator<char>()};
    m.hash = store::Sha256Hex(bytes);
    m.file = path.string();
  }
  // SBM-ECT refines at the feature hole (thesis 4.3.3); the demo part's is its only hole.
  if (m.cad.feature_hole < 0 && !m.cad.holes.empty()) m.cad.feature_hole = 0;
  return m;
}

// The worst true error of a map's relations (reference only): against the cell's true map.
std::pair<double, double> WorstRelationError(const mapping::MarkerMap& map,
                                             const mapping::MarkerMap& truth) {
  double mm = 0.0, deg = 0.0;
  for (const mapping::MarkerRelation& r : map.relations) {
    const mapping::MarkerRelation* t = truth.Find(r.marker);
    if (t == nullptr) continue;
    const PoseDifference d = Difference(r.marker_from_object.WithFrames({}, {}),
                                        t->marker_from_object.WithFrames({}, {}));
    mm = std::max(mm, MmFromM(d.translation_m));
    deg = std::max(deg, DegFromRad(d.rotation_rad));
  }
  return {mm, deg};
}

}  // namespace

// The simulated world: the two-station job cell (robot, platform, pair, gripper) and what the
// set-up needs of it. Ground truth lives here only.
struct SimSetupChain::Cell {
  std::unique_ptr<SimJobCell> job_cell;
  sim::PatternPlacement plate;  // the place station's calibration plate
  calibration::PlateDescription plate_description;
  PartModel part;

  sim::SimulatedCameraPair& cameras() { return job_cell->cameras(); }
  // The pair back on the flange (after it was held by hand).
  void MountPairOnFlange() {
    SimJobCell* c = job_cell.get();
    cameras().SetPoseProvider([c] { return c->TrueWorldFromLeft(); });
  }
};

SimSetupChain::SimSetupChain(sim::Scenario scenario, store::Store& store, SetupChainOptions options)
    : options_(std::move(options)), store_(store), cell_(std::make_unique<Cell>()) {
  ThrowIfProblems("setup chain options", options_.Validate());
  Cell& c = *cell_;
  scenario.render.threads = options_.render_threads;
  const sim::PatternPlacement* plate = FindCalibrationPlate(scenario);
  if (plate == nullptr) {
    ThrowBadInput(
        "workstation.patterns: the set-up needs a calibration plate (kind calibration_plate, "
        "chessboard or charuco) on the workstation; add one to the scenario");
  }
  c.plate = *plate;
  c.plate_description = DescribeScenarioPlate(c.plate);
  SimJobCellOptions cell_options;
  cell_options.width_px = options_.width_px;
  cell_options.height_px = options_.height_px;
  c.job_cell = std::make_unique<SimJobCell>(scenario, cell_options);
  c.part = LoadPartModel(c.job_cell->scenario());
}

SimSetupChain::~SimSetupChain() = default;

const sim::Scenario& SimSetupChain::scenario() const { return cell_->job_cell->scenario(); }

ChainStepResult SimSetupChain::CalibrateStereo(const CancellationToken& cancel,
                                               ProgressSink& progress) {
  const auto start = Clock::now();
  Cell& c = *cell_;
  const sim::Scenario& scenario = c.job_cell->scenario();
  ChainStepResult step;
  step.step = ChainStep::kStereo;

  // The technician takes the pair off the flange and holds it in front of the plate (in the
  // simulator: the same relative placements, planned so that both cameras see the whole plate).
  progress.Report(0.0, "stereo calibration: planning the plate placements");
  const sim::ScenePlane* plane = c.cameras().scene().FindPlane(c.plate.name);
  Require(plane != nullptr, "the scene lacks the plate pattern " + c.plate.name);
  sim::StereoCapturePlanOptions plan_options;
  plan_options.view_count = options_.stereo_views;
  plan_options.seed = scenario.seed;
  const sim::StereoCapturePlan plan =
      sim::PlanStereoCapture(scenario, plane->pattern, plan_options);

  StereoCalibrationSession session(c.plate_description, {}, &store_);
  const Pose world_from_plate = c.plate.world_from_plane.WithFrames({}, {});
  Pose world_from_left = Pose::Identity();
  c.cameras().SetPoseProvider([&world_from_left] { return world_from_left; });
  const int n = static_cast<int>(plan.placements.size());
  try {
    for (int k = 0; k < n; ++k) {
      cancel.ThrowIfCancelled();
      progress.Report(0.7 * k / n, "stereo calibration: view " + std::to_string(k + 1) + " of " +
                                       std::to_string(n));
      world_from_left =
          world_from_plate *
          plan.placements[static_cast<std::size_t>(k)].left_from_plate.WithFrames({}, {}).inverse();
      session.AddView(c.cameras().Grab());
    }
  } catch (...) {
    c.MountPairOnFlange();
    throw;
  }
  c.MountPairOnFlange();

  SubProgress solve_progress(progress, 0.7, 1.0);
  const StereoCalibrationSessionResult result =
      session.Solve(SessionCameras::kStereo, cancel, solve_progress);
  step.verdict = result.verdict;
  if (!result.solved) {
    step.status = ChainStepStatus::kFailed;
    step.message = result.message;
    step.seconds = SecondsSince(start);
    return step;
  }
  step.status = ChainStepStatus::kDone;
  int used = 0;
  for (const ViewOutcome& v : result.views) used += v.used_left && v.used_right ? 1 : 0;
  AddNumber(step.numbers, "views", "views rendered", n);
  AddNumber(step.numbers, "views_used", "used in both cameras", used);
  AddNumber(step.numbers, "rms_px", "stereo RMS [px]", result.rms_px);
  AddNumber(step.numbers, "rectification_error_px", "rectification error, Eq. 39 [px]",
            result.stereo.rectification_error_px);
  const StereoRig& rig = result.rig();
  const StereoRig truth = c.job_cell->TrueRig();
  const PoseDifference d = Difference(rig.right_from_left().WithFrames({}, {}),
                                      truth.right_from_left().WithFrames({}, {}));
  AddNumber(step.reference, "right_from_left_error_mm", "true error of right_from_left [mm]",
            MmFromM(d.translation_m));
  AddNumber(step.reference, "right_from_left_error_deg", "[deg]", DegFromRad(d.rotation_rad));
  AddNumber(step.reference, "left_fx_error_px", "of the left focal length [px]",
            rig.left().Parameters()[0] - truth.left().Parameters()[0]);
  if (result.verdict.IsUsable()) {
    const store::StereoCalibrationId id =
        session.Save(result, /*activate=*/true, options_.rig_serial);
    step.saved_id = id.value();
    step.saved = "stereo calibration " + std::to_string(id.value()) + " of rig " +
                 options_.rig_serial + " (active)";
    rig_ = rig;
  } else {
    step.message = "not saved: the calibration is not good enough";
  }
  step.seconds = SecondsSince(start);
  return step;
}

ChainStepResult SimSetupChain::CalibrateHandEye(const CancellationToken& cancel,
                                                ProgressSink& progress) {
  if (!rig_) ThrowBadInput("the hand-eye calibration needs the stereo calibration first");
  const auto start = Clock::now();
  Cell& c = *cell_;
  SimJobCell& cell = *c.job_cell;
  ChainStepResult step;
  step.step = ChainStep::kHandEye;

  // The platform docks at the place station (where the plate stands); the technician jogs the
  // robot to a pose with the plate in view and presses start.
  progress.Report(0.0, "hand-eye: docking at the place station");
  cell.DockAt(JobStation::kPlace);
  sim::Scenario docked = cell.scenario();
  docked.world_from_base = cell.TrueWorldFromBase();
  const SimHandEyeStart start_pose = PlanSimHandEyeStart(docked, c.plate);
  const robot::MoveResult moved = cell.robot().MoveJ(start_pose.joints);
  if (!moved.Moved() && moved.status != robot::MoveStatus::kIgnoredTooSmall) {
    step.status = ChainStepStatus::kFailed;
    step.message = "the robot did not reach the hand-eye start pose: " + moved.message;
    step.seconds = SecondsSince(start);
    return step;
  }
  cell.Wait()(1.0);

  HandEyeSessionOptions session_options;
  session_options.plan.pose_count = options_.hand_eye_poses;
  session_options.plan.candidates = std::max(800, 10 * options_.hand_eye_poses);
  session_options.plan.aim_offset_x_m = start_pose.aim_offset_x_m;
  session_options.plan.seed = cell.scenario().seed;
  session_options.keep_images = true;
  HandEyeSession session(*rig_, c.plate_description, session_options);
  const HandEyeRobotSetup setup{DrawingFlangeFromCamera(cell.scenario()), robot::Ur10Kinematics{},
                                cell.Wait()};
  SubProgress live_progress(progress, 0.02, 1.0);
  const HandEyeSessionResult result =
      session.RunLive(cell.robot(), c.cameras(), setup, cancel, live_progress);
  step.verdict = result.verdict;
  if (!result.IsUsable()) {
    step.status = ChainStepStatus::kFailed;
    step.message = ToString(result.status) + ": " + result.message;
    step.seconds = SecondsSince(start);
    return step;
  }
  step.status = ChainStepStatus::kDone;
  const calibration::HandEyeResult& x = result.calibration;
  AddNumber(step.numbers, "poses_visited", "poses visited", result.poses_visited);
  AddNumber(step.numbers, "poses_with_plate", "with the plate in both images",
            result.poses_with_plate);
  AddNumber(step.numbers, "mean_chain_translation_mm", "mean chain error, Eq. 87 [mm]",
            x.mean_chain_translation_mm);
  AddNumber(step.numbers, "mean_chain_rotation_deg", "[deg]", x.mean_chain_rotation_deg);
  AddNumber(step.numbers, "axis_spread_deg", "rotation axis spread [deg]", result.axis_spread_deg);
  const PoseDifference d = Difference(x.flange_from_camera.WithFrames({}, {}),
                                      cell.TrueFlangeFromCamera().WithFrames({}, {}));
  AddNumber(step.reference, "flange_from_camera_error_mm", "true error of X [mm]",
            MmFromM(d.translation_m));
  AddNumber(step.reference, "flange_from_camera_error_deg", "[deg]", DegFromRad(d.rotation_rad));
  if (result.verdict.IsUsable()) {
    HandEyeSaveOptions save;
    save.robot_serial = options_.robot_serial;
    save.rig_serial = options_.rig_serial;
    save.activate = true;
    const SavedHandEye saved = SaveHandEyeCalibration(store_, result, save);
    step.saved_id = saved.id.value();
    step.saved = "hand-eye calibration " + std::to_string(saved.id.value()) + " of robot " +
                 options_.robot_serial + " and rig " + options_.rig_serial + " (active)";
    flange_from_camera_ = x.flange_from_camera.WithFrames({}, {});
    robot_id_ = saved.robot;
  } else {
    step.message = "not saved: the calibration is not good enough";
  }
  step.seconds = SecondsSince(start);
  return step;
}

ChainStepResult SimSetupChain::BuildMap(bool pick, const CancellationToken& cancel,
                                        ProgressSink& progress) {
  if (!rig_ || !flange_from_camera_) {
    ThrowBadInput("the map creation needs the stereo and hand-eye calibrations first");
  }
  const auto start = Clock::now();
  Cell& c = *cell_;
  SimJobCell& cell = *c.job_cell;
  const JobStation station = pick ? JobStation::kPick : JobStation::kPlace;
  const SimStationTruth& truth = cell.Station(station);
  ChainStepResult step;
  step.step = pick ? ChainStep::kPickMap : ChainStep::kPlaceMap;

  // The technician jogs the arm to the map's start: the camera 450 mm above the part, looking at
  // it and its markers as the scenario's view pose does (placed with the true docking, as a
  // person looking at the live image would).
  progress.Report(0.0, "map of the " + truth.name + ": moving to the start pose");
  if (pick != (cell.docked_at() == JobStation::kPick)) cell.DockAt(station);
  const Pose world_from_start = truth.world_from_station.WithFrames({}, {}) *
                                cell.scenario().world_from_camera_view.WithFrames({}, {});
  const Pose base_from_flange = cell.TrueWorldFromBase().WithFrames({}, {}).inverse() *
                                world_from_start *
                                cell.TrueFlangeFromCamera().WithFrames({}, {}).inverse();
  const robot::NearestIkResult ik = robot::Ur10Kinematics{}.NearestSolution(
      base_from_flange.WithFrames(Frame::Base(), Frame::Flange()), cell.robot().Joints());
  cell.robot().Resume();
  robot::MoveResult moved;
  if (ik.status == robot::IkStatus::kSolved) {
    moved = cell.robot().MoveJ(ik.solution.joints);
  } else {
    moved.status = robot::MoveStatus::kUnreachable;
    moved.message = ik.message;
  }
  if (!moved.Moved() && moved.status != robot::MoveStatus::kIgnoredTooSmall) {
    step.status = ChainStepStatus::kFailed;
    step.message = "the robot did not reach the map's start pose: " + moved.message;
    step.seconds = SecondsSince(start);
    return step;
  }
  cell.Wait()(1.0);

  const MapTarget target = cell.Target(station);
  std::shared_ptr<const detection::ObjectDetector> object;
  if (target.kind == mapping::MapKind::kMarkerToObject) {
    // The part's shape models for the calibrated cameras: the camera within 25 degrees of the
    // part's +z (the map views tilt at most 25 degrees from the look pose straight above it).
    progress.Report(0.02, "map of the " + truth.name + ": building the part's shape models");
    detection::ShapeModelOptions shape;
    shape.range = detection::DemoPartPoseRange();
    shape.range.latitude_min_deg = 65.0;
    if (rig_->left().width() < 1280) shape.pyramid_levels = 3;  // the top level stays > 80 px
    SubProgress left_progress(progress, 0.02, 0.12);
    SubProgress right_progress(progress, 0.12, 0.22);
    detection::ShapeModel left = detection::CreateShapeModel(
        c.part.cad.mesh, c.part.cad.fingerprint, rig_->left(), shape, left_progress, cancel);
    detection::ShapeModel right = detection::CreateShapeModel(
        c.part.cad.mesh, c.part.cad.fingerprint, rig_->right(), shape, right_progress, cancel);
    object = std::make_shared<const detection::ObjectDetector>(c.part.cad, std::move(left),
                                                               std::move(right), *rig_);
  }
  markers::DetectorRequest request;
  request.type = cell.marker_type();
  request.size_mm = cell.marker_size_mm();
  for (const mapping::MarkerKey& k : truth.markers) request.ids.push_back(k.id);
  request.image_width_px = rig_->left().width();
  markers::DetectorResult made = markers::MakeDetector(request);
  Require(made.detector != nullptr, "the station's marker detector: " + made.failure);
  const std::shared_ptr<const markers::MarkerDetector> marker_detector(std::move(made.detector));

  MapBuildSessionOptions session_options;
  session_options.plan.views = options_.map_views;
  // Views within 12 degrees of the look pose: the part's shape models (the camera within 25
  // degrees of its +z) then cover every view with the robot's and the docking's errors to spare.
  session_options.plan.max_tilt_deg = 12.0;
  session_options.plan.min_separation_deg = 4.0;
  session_options.plan.seed = cell.scenario().seed;
  session_options.plan.candidates = std::max(session_options.plan.candidates, options_.map_views);
  session_options.grabs_per_view = options_.map_grabs_per_view;
  session_options.build.min_grabs =
      std::min(session_options.build.min_grabs, options_.map_grabs_per_view);
  // The view-consistency limits and the marker noise are set for the thesis's 2560 px sensor;
  // smaller renders of the same field of view have proportionally larger pixels and errors.
  const double pixel_scale = std::max(1.0, 2560.0 / rig_->left().width());
  session_options.build.marker_sigma_px *= pixel_scale;
  session_options.build.max_view_error_mm *= pixel_scale;
  session_options.build.max_view_error_deg *= pixel_scale;
  session_options.build.max_relation_change_mm *= pixel_scale;
  session_options.build.max_relation_change_deg *= pixel_scale;
  session_options.keep_images = true;
  MapBuildSession session(*rig_, marker_detector, object, target, session_options);
  MapRobotSetup setup;
  setup.flange_from_camera = *flange_from_camera_;
  setup.wait = cell.Wait();
  SubProgress live_progress(progress, object ? 0.22 : 0.02, 1.0);
  const MapBuildSessionResult result =
      session.RunLive(cell.robot(), c.cameras(), setup, cancel, live_progress);
  step.verdict = result.verdict;
  if (result.status != MapBuildSessionStatus::kOk) {
    step.status = ChainStepStatus::kFailed;
    step.message = ToString(result.status) + ": " + result.message;
    step.seconds = SecondsSince(start);
    return step;
  }
  step.status = ChainStepStatus::kDone;
  int accepted = 0;
  for (const auto& v : result.build.views) accepted += v.accepted ? 1 : 0;
  AddNumber(step.numbers, "views", "views", static_cast<double>(result.build.views.size()));
  AddNumber(step.numbers, "views_accepted", "accepted", accepted);
  AddNumber(step.numbers, "relations", "marker relations",
            static_cast<double>(result.build.map.relations.size()));
  double spread_mm = 0.0;
  for (const auto& r : result.build.map.relations) {
    spread_mm = std::max(spread_mm, MmFromM(r.spread_translation_m));
  }
  AddNumber(step.numbers, "max_relation_spread_mm", "largest relation spread [mm]", spread_mm);
  const auto [error_mm, error_deg] = WorstRelationError(result.build.map, cell.TrueMap(station));
  AddNumber(step.reference, "worst_relation_error_mm", "worst true relation error [mm]", error_mm);
  AddNumber(step.reference, "worst_relation_error_deg", "[deg]", error_deg);
  if (result.IsUsable()) {
    MapSaveOptions save;
    save.workstation = truth.name;
    if (object) {
      save.object_model_hash = c.part.hash;
      save.object_model_file = c.part.file;
    }
    const SavedMap saved = SaveMapBuild(store_, result, save);
    step.saved_id = saved.id.value();
    step.saved = std::string(pick ? "M2M" : "M2O") + " map " + std::to_string(saved.id.value()) +
                 " of workstation '" + truth.name + "' (active)";
    (pick ? pick_map_ : place_map_) = saved.id;
  } else {
    step.message = "not saved: the map is not good enough";
  }
  step.seconds = SecondsSince(start);
  return step;
}

ChainStepResult SimSetupChain::BuildPickMap(const CancellationToken& cancel,
                                            ProgressSink& progress) {
  return BuildMap(/*pick=*/true, cancel, progress);
}

ChainStepResult SimSetupChain::BuildPlaceMap(const CancellationToken& cancel,
                                             ProgressSink& progress) {
  return BuildMap(/*pick=*/false, cancel, progress);
}

ChainStepResult SimSetupChain::RunPickPlace(const CancellationToken& cancel,
                                            ProgressSink& progress) {
  if (!rig_ || !flange_from_camera_ || !pick_map_ || !place_map_) {
    ThrowBadInput("the pick/place needs both calibrations and both maps first");
  }
  const auto start = Clock::now();
  SimJobCell& cell = *cell_->job_cell;
  ChainStepResult step;
  step.step = ChainStep::kPickPlace;

  // What the job uses comes back from the store, as for `waymark-cli job run`.
  SimJobInputs inputs;
  inputs.rig = *rig_;
  inputs.flange_from_camera = *flange_from_camera_;
  inputs.pick_map = LoadMarkerMap(store_, *pick_map_);
  inputs.place_map = LoadMarkerMap(store_, *place_map_);
  inputs.pick_map_id = *pick_map_;
  inputs.place_map_id = *place_map_;
  inputs.store = &store_;
  inputs.robot = robot_id_;
  SimJobOptions options;
  options.kind = JobKind::kPickPlace;
  options.observer = SimObserverKind::kRendered;
  options.job.approach.support_points = options_.support_points;
  // The retreat stays below SafeRobot's largest step (100 mm): a retreat of exactly that length
  // was refused as exceeding it.
  options.job.retreat_mm = 90.0;
  progress.Report(0.0, "pick/place: docking at the pick station");
  const SimJobRun run = RunSimJob(cell, inputs, options, cancel, progress);
  step.verdict = run.result.verdict;
  step.seconds = SecondsSince(start);
  int steps_logged = 0;
  for (const JobPhase& p : run.result.phases) {
    steps_logged += p.steps_logged;
    if (p.job.IsValid()) {
      step.saved += (step.saved.empty() ? "" : ", ") + std::string(ToString(p.kind)) + " job " +
                    std::to_string(p.job.value());
      if (step.saved_id == 0) step.saved_id = p.job.value();
    }
  }
  if (!step.saved.empty()) {
    step.saved += " with " + std::to_string(steps_logged) + " logged steps";
  }
  if (!run.result.succeeded()) {
    step.status = ChainStepStatus::kFailed;
    step.message = ToString(run.result.status) + ": " + run.result.message;
  } else {
    step.status = ChainStepStatus::kDone;
  }
  AddNumber(step.numbers, "support_points", "support points per approach", options_.support_points);
  AddNumber(step.numbers, "dockings", "dockings", run.dockings);
  AddNumber(step.numbers, "motion_s", "robot motion [s]", run.result.motion_s);
  AddNumber(step.numbers, "compute_s", "compute [s]", run.result.compute_s);
  for (const SimGripTruth& t : run.truth) {
    const std::string at = ToString(t.station);
    AddNumber(step.reference, "tcp_error_" + at + "_mm", "true TCP error at " + at + " [mm]",
              t.error_mm);
    AddNumber(step.reference, "tcp_error_" + at + "_deg", "[deg]", t.error_deg);
    AddNumber(step.reference, "tcp_error_" + at + "_x_mm", "x [mm]", t.error_xyz_mm.x());
    AddNumber(step.reference, "tcp_error_" + at + "_y_mm", "y [mm]", t.error_xyz_mm.y());
    AddNumber(step.reference, "tcp_error_" + at + "_z_mm", "z [mm]", t.error_xyz_mm.z());
  }
  return step;
}

SetupChainResult SimSetupChain::Run(const CancellationToken& cancel, ProgressSink& progress,
                                    const std::function<void(const ChainStepResult&)>& on_step) {
  const auto start = Clock::now();
  SetupChainResult result;
  // Shares of the overall progress (rendering and detection dominate each step).
  const double bounds[kChainSteps + 1] = {0.0, 0.2, 0.45, 0.6, 0.8, 1.0};
  std::string blocked;  // why the later steps cannot run
  for (int k = 0; k < kChainSteps; ++k) {
    const ChainStep which = static_cast<ChainStep>(k);
    ChainStepResult step;
    if (!blocked.empty()) {
      step.step = which;
      step.status = ChainStepStatus::kSkipped;
      step.message = blocked;
    } else {
      SubProgress sub(progress, bounds[k], bounds[k + 1]);
      switch (which) {
        case ChainStep::kStereo:
          step = CalibrateStereo(cancel, sub);
          break;
        case ChainStep::kHandEye:
          step = CalibrateHandEye(cancel, sub);
          break;
        case ChainStep::kPickMap:
          step = BuildPickMap(cancel, sub);
          break;
        case ChainStep::kPlaceMap:
          step = BuildPlaceMap(cancel, sub);
          break;
        case ChainStep::kPickPlace:
          step = RunPickPlace(cancel, sub);
          break;
      }
      if (!step.Ok()) {
        blocked = "skipped: the " + ToString(which) +
                  (step.status == ChainStepStatus::kNotInBuild ? " is not in this build"
                                                               : " gave no usable result");
      }
    }
    if (on_step) on_step(step);
    result.steps.push_back(std::move(step));
  }
  progress.Report(1.0, "set-up chain finished");
  result.seconds = SecondsSince(start);
  return result;
}

}  // namespace waymark::workflows
