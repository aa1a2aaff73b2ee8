// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/map_accuracy_experiment.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "engine/cad/cad_model.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/detection/stereo_detection.h"
#include "engine/geometry/pose_stats.h"
#include "engine/mapping/map_use.h"
#include "engine/markers/fpm_detector.h"
#include "engine/markers/stereo_pose.h"
#include "engine/robot/kinematics.h"
#include "engine/sim/simulated_camera_pair.h"
#include "engine/workflows/map_build_session.h"
#include "tests/experiments/sim_cell.h"

namespace waymark::experiments {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
using mapping::MarkerKey;
using mapping::MarkerMap;
using mapping::MarkerRelation;
using workflows::MapBuildSession;
using workflows::MapBuildSessionResult;

constexpr double kOffViewMm = 0.5;
constexpr int kM2mReference = 13;  // thesis Figure 119: the marker in the middle is the object  //
                                   // issue 14: a view more than this off must be rejected

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

MarkerKey Fpm(int id) { return {markers::MarkerType::kFpm, id}; }

Pose Plain(const Pose& pose) { return pose.WithFrames({}, {}); }

// --- thesis values (5.6), [X Y Z mm, α β γ deg] --------------------------------------------

struct ThesisPose {
  int id;
  std::array<double, 6> v;
};
const ThesisPose kFigure117[] = {{5, {94.22, 62.44, -3.52, 0.16, -0.05, 90.38}},
                                 {6, {56.08, 84.23, -3.55, -0.09, -0.17, 0.26}},
                                 {7, {87.94, 132.84, -3.64, -0.26, 0.09, 269.22}},
                                 {8, {132.48, 86.08, -3.68, 0.04, 0.28, 179.85}}};
const ThesisPose kTable25[] = {{5, {52.72, 19.22, 454.19, 1.25, 352.69, 181.16}},
                               {6, {52.73, 19.22, 454.28, 1.24, 352.71, 181.13}},
                               {7, {52.74, 19.21, 454.41, 1.23, 352.65, 181.14}},
                               {8, {52.76, 19.23, 454.29, 1.26, 352.68, 181.14}}};
const std::array<double, 6> kTable26Map = {52.74, 19.22, 454.29, 1.25, 352.68, 181.14};
const std::array<double, 6> kTable26Ect = {52.77, 19.00, 454.53, 0.95, 352.46, 181.14};
const std::array<double, 6> kTable27Range = {0.02, 0.02, 0.11, 0.04, 0.04, 0.01};
const std::array<double, 6> kTable27Tol = {0.02, 0.02, 0.11, 0.05, 0.04, 0.01};
const ThesisPose kTable28[] = {{10, {11.52, 26.80, 455.07, 1.18, 352.45, 181.62}},
                               {11, {11.53, 26.82, 455.10, 1.18, 352.37, 181.63}},
                               {12, {11.55, 26.80, 455.11, 1.18, 352.42, 181.64}},
                               {14, {11.54, 26.82, 455.03, 1.14, 352.47, 181.63}}};
const std::array<double, 6> kTable29Map = {11.53, 26.81, 455.08, 1.17, 352.44, 181.63};
const std::array<double, 6> kTable29M13 = {11.52, 26.81, 455.16, 1.18, 352.44, 181.65};
const std::array<double, 6> kTable30Range = {0.01, 0.01, 0.05, 0.03, 0.04, 0.01};
const std::array<double, 6> kTable30Tol = {0.01, 0.01, 0.05, 0.04, 0.04, 0.01};

// --- the simulated cell ---------------------------------------------------------------------

// The cell's cameras as the session sees them, recording the truth of every grab (the robot's
// reported pose and the true left camera pose), and able to switch to another simulated pair
// of the same cell (another light) without the session knowing.
class RecordingCameras final : public CameraPair {
 public:
  RecordingCameras(sim::SimulatedRobot& robot, sim::SimulatedCameraPair& pair)
      : robot_(robot), active_(&pair) {}

  void Use(sim::SimulatedCameraPair& pair) { active_ = &pair; }

  void Open() override { active_->Open(); }
  void Close() override { active_->Close(); }
  CameraPairStatus Status() const override { return active_->Status(); }
  FramePair Grab() override {
    FramePair frames = active_->Grab();
    records_.push_back({Plain(robot_.BaseFromFlange()), Plain(active_->TrueWorldFromLeft())});
    return frames;
  }
  void SetExposureUs(double exposure_us) override { active_->SetExposureUs(exposure_us); }
  double ExposureUs() const override { return active_->ExposureUs(); }
  void SetGainDb(double gain_db) override { active_->SetGainDb(gain_db); }
  double GainDb() const override { return active_->GainDb(); }
  int Width() const override { return active_->Width(); }
  int Height() const override { return active_->Height(); }

  // The true left camera pose of the last grab made at the reported pose `base_from_flange`
  // (within 0.1 mm / 0.006°: views are tens of mm apart).
  std::optional<Pose> TrueWorldFromLeftAt(const Pose& base_from_flange) const {
    for (auto it = records_.rbegin(); it != records_.rend(); ++it) {
      const PoseDifference d = Difference(it->reported, Plain(base_from_flange));
      if (d.translation_m < 1e-4 && d.rotation_rad < 1e-4) return it->true_world_from_left;
    }
    return std::nullopt;
  }
  Pose LastTrueWorldFromLeft() const { return records_.back().true_world_from_left; }

 private:
  struct Record {
    Pose reported;
    Pose true_world_from_left;
  };
  sim::SimulatedRobot& robot_;
  sim::SimulatedCameraPair* active_;
  std::vector<Record> records_;
};

// One workstation: the robot started at the scenario's view pose, its cameras, the truth.
struct MapCell {
  SimCell cell;
  std::unique_ptr<RecordingCameras> cameras;
  robot::JointVector start_joints{};
  Pose world_from_object;                 // M2O: the part; M2M: the reference marker
  std::map<int, Pose> world_from_marker;  // FPM id -> true pose

  sim::SimulatedRobot& robot() { return *cell.robot; }
  void Settle(double seconds = 1.0) { cell.robot->AdvanceClock(seconds); }
  // Back to the start pose, settled.
  void GoToStart() {
    const robot::MoveResult r = cell.robot->MoveJ(start_joints);
    Require(r.Moved() || r.status == robot::MoveStatus::kIgnoredTooSmall,
            "the robot did not return to the start pose: " + r.message);
    Settle();
  }
  // The true pose of the object in the left camera frame at `true_world_from_left`.
  Pose TrueCameraFromObject(const Pose& true_world_from_left) const {
    return true_world_from_left.inverse() * world_from_object;
  }
};

MapCell MakeMapCell(const sim::Scenario& scenario, std::optional<int> reference_marker) {
  MapCell m;
  m.cell = MakeRobotCell(scenario, scenario.world_from_camera_view, false);
  m.start_joints = m.cell.robot->Joints();
  m.cameras = std::make_unique<RecordingCameras>(*m.cell.robot, *m.cell.cameras);
  for (const sim::PatternPlacement& p : scenario.workstation.patterns) {
    if (p.kind == sim::PatternKind::kFpm)
      m.world_from_marker[p.marker_id] = Plain(p.world_from_plane);
  }
  if (reference_marker) {
    Require(m.world_from_marker.count(*reference_marker) == 1,
            "the M2M scenario has no FPM marker " + std::to_string(*reference_marker));
    m.world_from_object = m.world_from_marker.at(*reference_marker);
  } else {
    Require(!scenario.workstation.parts.empty(), "the M2O scenario has no part");
    m.world_from_object = Plain(scenario.workstation.parts.front().world_from_object);
  }
  m.Settle();
  return m;
}

sim::Scenario Prepared(sim::Scenario scenario, const MapAccuracyOptions& o) {
  scenario.seed = o.seed;
  if (scenario.rig.left.width_px != o.width_px || scenario.rig.left.height_px != o.height_px) {
    sim::SetResolution(scenario, o.width_px, o.height_px);
  }
  return scenario;
}

// --- truth ------------------------------------------------------------------------------------

struct ErrorAccumulator {
  std::vector<PoseDifference> d;
  void Add(const Pose& estimate, const Pose& truth) { d.push_back(Difference(estimate, truth)); }
  TruthError Summary() const {
    TruthError t;
    t.count = static_cast<int>(d.size());
    for (const PoseDifference& e : d) {
      t.mean_mm += MmFromM(e.translation_m) / t.count;
      t.mean_deg += DegFromRad(e.rotation_rad) / t.count;
      t.max_mm = std::max(t.max_mm, MmFromM(e.translation_m));
      t.max_deg = std::max(t.max_deg, DegFromRad(e.rotation_rad));
    }
    return t;
  }
};

// --- static grabs (Tables 25–30) -------------------------------------------------------------

struct StaticGrab {
  std::vector<markers::MarkerPose3d> markers;  // every marker seen with a pose
  Pose true_camera_from_object;
};

MarkerMap WithRelations(const MarkerMap& map, const std::vector<MarkerRelation>& relations,
                        mapping::RelationMethod method) {
  MarkerMap m = map;
  m.relations = relations;
  m.method = method;
  return m;
}

StaticRow EvaluateStatic(const MarkerMap& map, const StereoRig& rig,
                         const std::vector<StaticGrab>& grabs, const mapping::LocateOptions& lo,
                         std::optional<int> reference_marker) {
  StaticRow row;
  row.method = map.method;
  row.grabs = static_cast<int>(grabs.size());
  std::map<int, std::vector<Pose>> through;
  std::vector<Pose> located;
  ErrorAccumulator errors;
  std::vector<Pose> truths;
  for (const StaticGrab& g : grabs) {
    std::vector<markers::MarkerPose3d> seen;
    for (const markers::MarkerPose3d& m : g.markers) {
      if (!reference_marker || m.id != *reference_marker) seen.push_back(m);
    }
    const mapping::LocateResult r = mapping::LocateObject(map, rig, seen, lo);
    if (!r.dropped.empty()) ++row.grabs_with_drops;
    for (const mapping::MarkerUse& u : r.markers) {
      if (u.in_map) through[u.marker.id].push_back(u.camera_from_object);
    }
    if (!r.located()) continue;
    located.push_back(Plain(*r.camera_from_object));
    errors.Add(located.back(), g.true_camera_from_object);
    truths.push_back(g.true_camera_from_object);
  }
  row.located = static_cast<int>(located.size());
  row.truth = errors.Summary();
  if (located.empty()) return row;
  const Pose mean = MeanPose(located).mean;
  const Vector6d reference = PoseComponents(mean);
  row.mean = reference;
  std::vector<Vector6d> samples;
  for (const Pose& p : located) samples.push_back(PoseComponents(p, &reference));
  row.repeatability = SpreadOf(samples);
  ErrorAccumulator mean_error;
  mean_error.Add(mean, MeanPose(truths).mean);
  row.mean_truth = mean_error.Summary();
  for (const auto& [id, poses] : through) {
    row.per_marker.emplace_back(id, PoseComponents(MeanPose(poses).mean, &reference));
    row.per_marker_seen.emplace_back(id, static_cast<int>(poses.size()));
  }
  return row;
}

// --- views against the truth ------------------------------------------------------------------

// Per view of a session result: the true object pose in the view's (true) camera frame, from
// the recorded grabs at the view's reported robot pose.
std::vector<std::optional<Pose>> ViewTruths(const MapBuildSessionResult& r, const MapCell& cell) {
  std::vector<std::optional<Pose>> out;
  for (const workflows::ViewEvidence& e : r.evidence) {
    std::optional<Pose> truth;
    if (e.base_from_flange) {
      if (const auto w = cell.cameras->TrueWorldFromLeftAt(*e.base_from_flange)) {
        truth = cell.TrueCameraFromObject(*w);
      }
    }
    out.push_back(truth);
  }
  out.resize(r.build.views.size());
  return out;
}

ViewCase CheckViews(const std::string& name, const MapBuildSessionResult& r,
                    const std::vector<std::optional<Pose>>& truths, const std::set<int>& altered) {
  ViewCase c;
  c.name = name;
  c.status = workflows::ToString(r.status);
  for (std::size_t j = 0; j < r.build.views.size(); ++j) {
    const mapping::ViewRecord& v = r.build.views[j];
    ViewCheck check;
    check.view = static_cast<int>(j);
    check.altered = altered.count(static_cast<int>(j)) > 0;
    check.accepted = v.accepted;
    std::vector<std::string> rules;
    for (const mapping::ViewReason& reason : v.proposal.reasons) rules.push_back(reason.rule);
    check.reasons = Join(rules, "; ");
    if (j < truths.size() && truths[j] && v.summary.camera_from_object) {
      const PoseDifference d = Difference(Plain(v.summary.camera_from_object->mean), *truths[j]);
      check.has_truth = true;
      check.true_error_mm = MmFromM(d.translation_m);
      check.true_error_deg = DegFromRad(d.rotation_rad);
      if (check.true_error_mm > kOffViewMm) {
        ++c.off_views;
        if (!check.accepted) ++c.off_rejected;
      } else {
        ++c.good_views;
        if (!check.accepted) ++c.good_rejected;
      }
    }
    c.views.push_back(check);
  }
  return c;
}

// The map a result carries (joint when there is one) on the static grabs.
TruthError ThroughMap(const MapBuildSessionResult& r, const StereoRig& rig,
                      const std::vector<StaticGrab>& grabs, const mapping::LocateOptions& lo,
                      std::optional<int> reference_marker) {
  if (!r.build.IsUsable()) return {};
  return EvaluateStatic(r.build.map, rig, grabs, lo, reference_marker).truth;
}

// --- building and measuring one map -----------------------------------------------------------

// `bad` views spread over those with an object pose (a view without one cannot be made wrong).
std::set<int> BadViewIndices(const mapping::MapBuildResult& build, int bad) {
  std::vector<int> with_object;
  for (std::size_t j = 0; j < build.views.size(); ++j) {
    if (build.views[j].summary.camera_from_object) with_object.push_back(static_cast<int>(j));
  }
  std::set<int> out;
  const int n = static_cast<int>(with_object.size());
  for (int k = 0; k < std::min(bad, n); ++k) {
    out.insert(with_object[static_cast<std::size_t>(
        std::min(n - 1, static_cast<int>(std::floor((k + 0.5) * n / bad))))]);
  }
  return out;
}

Eigen::Vector3d TowardsLight(double elevation_deg, double azimuth_deg) {
  const double e = RadFromDeg(elevation_deg), a = RadFromDeg(azimuth_deg);
  return Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
}

// The robot back at a view's reported pose (joint move to the nearest IK solution), settled.
bool Revisit(MapCell& cell, const Pose& base_from_flange) {
  const robot::Ur10Kinematics kinematics;
  const auto ik = kinematics.NearestSolution(
      base_from_flange.WithFrames(Frame::Base(), Frame::Flange()), cell.robot().Joints());
  if (ik.status != robot::IkStatus::kSolved) return false;
  const robot::MoveResult r = cell.robot().MoveJ(ik.solution.joints);
  if (!r.Moved() && r.status != robot::MoveStatus::kIgnoredTooSmall) return false;
  cell.Settle();
  return true;
}

struct MapSetup {
  const MapAccuracyOptions* o = nullptr;
  const StereoRig* rig = nullptr;
  Pose flange_from_camera;
  std::shared_ptr<const markers::FpmDetector> fpm;
  std::shared_ptr<const detection::ObjectDetector> object;  // M2O
  double sigma_px = 0.03;
};

MapRun RunOneMap(MapCell& cell, const MapSetup& s, mapping::MapKind kind,
                 std::optional<int> reference_marker, ProgressSink& progress) {
  const MapAccuracyOptions& o = *s.o;
  const StereoRig& rig = *s.rig;
  MapRun run;
  run.kind = kind;

  workflows::MapTarget target;
  target.kind = kind;
  if (reference_marker) target.reference_marker = Fpm(*reference_marker);
  workflows::MapBuildSessionOptions so;
  so.plan.views = o.views;
  so.plan.seed = o.seed;
  if (o.max_tilt_deg > 0.0) so.plan.max_tilt_deg = o.max_tilt_deg;
  so.grabs_per_view = o.grabs_per_view;
  so.build.marker_sigma_px = s.sigma_px;
  so.build.min_grabs = std::min(so.build.min_grabs, o.grabs_per_view);  // quick runs: K < 3
  MapBuildSession session(
      rig, s.fpm, kind == mapping::MapKind::kMarkerToObject ? s.object : nullptr, target, so);
  const workflows::MapRobotSetup setup{s.flange_from_camera, robot::Ur10Kinematics{},
                                       [&cell](double t) { cell.Settle(t); }};

  // 1. The map, live.
  SubProgress build_progress(progress, 0.0, 0.6);
  const auto build_start = Clock::now();
  const MapBuildSessionResult built =
      session.RunLive(cell.robot(), *cell.cameras, setup, {}, build_progress);
  run.build_seconds = SecondsSince(build_start);
  run.status = workflows::ToString(built.status);
  run.message = built.message;
  run.verdict = built.verdict.Headline();
  run.joint_report = built.build.joint_report;
  run.views = static_cast<int>(built.build.views.size());
  for (const mapping::ViewRecord& v : built.build.views) run.views_accepted += v.accepted ? 1 : 0;
  const std::vector<std::optional<Pose>> truths = ViewTruths(built, cell);
  run.cases.push_back(CheckViews("as built", built, truths, {}));
  if (!built.build.IsUsable()) return run;

  // Figure 117: the relations beside the truth.
  for (const MarkerRelation& r : built.build.view_mean) {
    RelationRow row;
    row.id = r.marker.id;
    row.views = r.views;
    row.eq52 = PoseComponents(Plain(r.marker_from_object));
    if (cell.world_from_marker.count(r.marker.id) == 0) continue;
    const Pose truth = cell.world_from_marker.at(r.marker.id).inverse() * cell.world_from_object;
    row.truth = PoseComponents(truth, &row.eq52);
    const PoseDifference d = Difference(Plain(r.marker_from_object), truth);
    row.eq52_error_mm = MmFromM(d.translation_m);
    row.eq52_error_deg = DegFromRad(d.rotation_rad);
    for (const MarkerRelation& j : built.build.joint) {
      if (j.marker != r.marker) continue;
      row.has_joint = true;
      row.joint = PoseComponents(Plain(j.marker_from_object), &row.eq52);
      const PoseDifference dj = Difference(Plain(j.marker_from_object), truth);
      row.joint_error_mm = MmFromM(dj.translation_m);
      row.joint_error_deg = DegFromRad(dj.rotation_rad);
      row.joint_sigma_mm =
          MmFromM(std::sqrt(j.covariance.bottomRightCorner<3, 3>().diagonal().maxCoeff()));
    }
    run.relations.push_back(row);
  }

  // 2. Static grabs from the start pose (Tables 25–27 / 28–30), the direct detection beside.
  mapping::LocateOptions lo;
  lo.marker_sigma_px = s.sigma_px;
  lo.use_reference_marker = false;  // M2M: the object through the other markers
  cell.GoToStart();
  std::vector<StaticGrab> grabs;
  DirectRow direct;
  direct.name = kind == mapping::MapKind::kMarkerToObject
                    ? "SBM-ECT (direct)"
                    : "marker " + std::to_string(*reference_marker) + " (direct)";
  ErrorAccumulator direct_errors;
  std::vector<Pose> direct_poses;
  std::optional<detection::PosePrior> prior;
  double direct_seconds = 0.0;
  SubProgress static_progress(progress, 0.6, 0.8);
  for (int k = 0; k < o.static_grabs; ++k) {
    static_progress.Report(static_cast<double>(k) / o.static_grabs, "static grabs");
    cell.Settle(0.1);
    const FramePair frames = cell.cameras->Grab();
    StaticGrab g;
    g.true_camera_from_object = cell.TrueCameraFromObject(cell.cameras->LastTrueWorldFromLeft());
    g.markers = markers::DetectStereo(*s.fpm, frames, rig).markers;
    if (reference_marker) {
      for (const markers::MarkerPose3d& m : g.markers) {
        if (m.id != *reference_marker) continue;
        ++direct.found;
        direct_poses.push_back(Plain(m.camera_from_marker));
        direct_errors.Add(direct_poses.back(), g.true_camera_from_object);
      }
      ++direct.attempts;
    } else if (k < o.direct_grabs && s.object) {
      // The thesis's direct detection: searched whole at first, then with the first pose as
      // the prior (a tracker would do so; the search is the same, only its range is smaller).
      detection::StereoDetectionOptions d = so.detection;
      d.prior = prior;
      const auto t0 = Clock::now();
      const auto found = s.object->Detect(frames, d);
      direct_seconds += SecondsSince(t0);
      ++direct.attempts;
      if (found) {
        ++direct.found;
        if (found->flagged()) ++direct.flagged;
        direct_poses.push_back(Plain(found->camera_from_object));
        direct_errors.Add(direct_poses.back(), g.true_camera_from_object);
        if (!prior) prior = detection::PosePrior{found->camera_from_object, 0.005, 2.0};
      }
    }
    grabs.push_back(std::move(g));
  }
  if (!direct_poses.empty()) direct.mean = PoseComponents(MeanPose(direct_poses).mean);
  direct.truth = direct_errors.Summary();
  direct.mean_seconds =
      direct.attempts > 0 && !reference_marker ? direct_seconds / direct.attempts : 0.0;
  run.direct = direct;
  run.rows.push_back(EvaluateStatic(
      WithRelations(built.build.map, built.build.view_mean, mapping::RelationMethod::kViewMean),
      rig, grabs, lo, reference_marker));
  if (!built.build.joint.empty()) {
    run.rows.push_back(EvaluateStatic(
        WithRelations(built.build.map, built.build.joint, mapping::RelationMethod::kJoint), rig,
        grabs, lo, reference_marker));
  }
  run.cases.front().through_map = ThroughMap(built, rig, grabs, lo, reference_marker);

  // 3. Two views whose object detection is wrong (M2O): the proposal must reject them.
  if (kind == mapping::MapKind::kMarkerToObject && o.bad_views > 0) {
    const std::set<int> bad = BadViewIndices(built.build, o.bad_views);
    // (a) Bad light: those views grabbed again under one grazing light.
    sim::Scenario dark = cell.cell.scenario;
    dark.lights = {sim::LightOptions{}};
    dark.lights.front().direction = TowardsLight(o.bad_light_elevation_deg, 0.0);
    dark.lights.front().intensity = 0.9;
    dark.ambient = 0.15;
    sim::SimulatedRobot* robot = cell.cell.robot.get();
    const Pose world_from_base = Plain(dark.world_from_base);
    const Pose flange_from_camera = Plain(dark.rig.flange_from_camera);
    sim::SimulatedCameraPair dark_pair(dark, [=] {
      return world_from_base * Plain(robot->TrueBaseFromFlange()) * flange_from_camera;
    });
    dark_pair.Open();
    std::vector<mapping::ViewObservation> views = built.input.views;
    std::vector<workflows::ViewEvidence> evidence = built.evidence;
    std::vector<std::optional<Pose>> case_truths = truths;
    std::set<int> relit;
    SubProgress bad_progress(progress, 0.8, 0.9);
    for (const int j : bad) {
      bad_progress.Report(static_cast<double>(relit.size()) / bad.size(), "bad-light views");
      if (j >= static_cast<int>(evidence.size()) || !evidence[j].base_from_flange) continue;
      if (!Revisit(cell, *evidence[j].base_from_flange)) continue;
      cell.cameras->Use(dark_pair);
      mapping::ViewObservation view;
      for (int k = 0; k < o.grabs_per_view; ++k) {
        cell.Settle(0.1);
        view.grabs.push_back(session.Observe(cell.cameras->Grab()));
      }
      case_truths[j] = cell.TrueCameraFromObject(cell.cameras->LastTrueWorldFromLeft());
      cell.cameras->Use(*cell.cell.cameras);
      views[j] = std::move(view);
      relit.insert(j);
    }
    const MapBuildSessionResult lit = session.Solve(views, evidence);
    ViewCase light_case = CheckViews("bad light", lit, case_truths, relit);
    light_case.through_map = ThroughMap(lit, rig, grabs, lo, reference_marker);
    run.cases.push_back(light_case);

    // (b) Injected: every grab's object pose of those views moved by a known wrong offset.
    std::vector<mapping::ViewObservation> injected = built.input.views;
    const Pose offset(Eigen::Matrix3d(Eigen::AngleAxisd(RadFromDeg(o.injected_error_deg),
                                                        Eigen::Vector3d::UnitX())),
                      Eigen::Vector3d(MFromMm(o.injected_error_mm), 0.0, 0.0));
    for (const int j : bad) {
      if (j >= static_cast<int>(injected.size())) continue;
      for (mapping::GrabObservation& g : injected[j].grabs) {
        if (g.object) g.object->camera_from_object = g.object->camera_from_object * offset;
      }
    }
    const MapBuildSessionResult wrong = session.Solve(injected, built.evidence);
    ViewCase injected_case = CheckViews("injected (labelled)", wrong, truths, bad);
    injected_case.through_map = ThroughMap(wrong, rig, grabs, lo, reference_marker);
    run.cases.push_back(injected_case);
  }

  // 4. Each marker moved after the map was built.
  const MarkerMap& map = built.build.map;
  SubProgress moved_progress(progress, 0.9, 1.0);
  int moved_index = 0;
  for (const MarkerRelation& relation : map.relations) {
    moved_progress.Report(static_cast<double>(moved_index) / map.relations.size(), "moved markers");
    const int id = relation.marker.id;
    Eigen::Vector3d direction;
    switch (moved_index++ % 4) {
      case 0:
        direction = Eigen::Vector3d::UnitX();
        break;
      case 1:
        direction = Eigen::Vector3d::UnitY();
        break;
      case 2:
        direction = Eigen::Vector3d::UnitZ();
        break;
      default:
        direction = Eigen::Vector3d(1.0, 1.0, 0.0).normalized();
        break;
    }
    MovedMarkerRow row;
    row.id = id;
    row.shift_mm = o.moved_marker_mm * direction;
    sim::Scenario moved = cell.cell.scenario;
    for (sim::PatternPlacement& p : moved.workstation.patterns) {
      if (p.kind != sim::PatternKind::kFpm || p.marker_id != id) continue;
      p.world_from_plane =
          Pose(p.world_from_plane.rotation(),
               p.world_from_plane.translation() + MFromMm(o.moved_marker_mm) * direction,
               p.world_from_plane.target(), p.world_from_plane.source());
    }
    sim::SimulatedRobot* robot = cell.cell.robot.get();
    const Pose world_from_base = Plain(moved.world_from_base);
    const Pose flange_from_camera = Plain(moved.rig.flange_from_camera);
    sim::SimulatedCameraPair moved_pair(moved, [=] {
      return world_from_base * Plain(robot->TrueBaseFromFlange()) * flange_from_camera;
    });
    moved_pair.Open();
    cell.cameras->Use(moved_pair);
    cell.GoToStart();
    ErrorAccumulator errors;
    std::vector<markers::StereoDetections> detections;
    double moved_sum = 0.0;
    for (int k = 0; k < o.moved_grabs; ++k) {
      cell.Settle(0.1);
      const FramePair frames = cell.cameras->Grab();
      const Pose truth = cell.TrueCameraFromObject(cell.cameras->LastTrueWorldFromLeft());
      detections.push_back(markers::DetectStereo(*s.fpm, frames, rig));
      std::vector<markers::MarkerPose3d> seen;
      for (const markers::MarkerPose3d& m : detections.back().markers) {
        if (!reference_marker || m.id != *reference_marker) seen.push_back(m);
      }
      const mapping::LocateResult r = mapping::LocateObject(map, rig, seen, lo);
      ++row.grabs;
      bool this_dropped = false, other_dropped = false;
      for (const MarkerKey& k2 : r.dropped) (k2.id == id ? this_dropped : other_dropped) = true;
      row.dropped += this_dropped ? 1 : 0;
      row.others_dropped += other_dropped ? 1 : 0;
      for (const mapping::MarkerUse& u : r.markers) {
        if (u.marker.id == id) moved_sum += u.moved_mm;
      }
      if (r.located()) {
        ++row.located;
        errors.Add(Plain(*r.camera_from_object), truth);
      }
    }
    cell.cameras->Use(*cell.cell.cameras);
    row.mean_moved_mm = row.grabs > 0 ? moved_sum / row.grabs : 0.0;
    row.truth = errors.Summary();
    if (reference_marker) {
      // CheckMap re-observes every map marker; the reference marker is not one of them.
      for (markers::StereoDetections& d : detections) {
        std::erase_if(d.markers,
                      [&](const markers::MarkerPose3d& m) { return m.id == *reference_marker; });
      }
    }
    const mapping::MapCheckResult check = mapping::CheckMap(map, rig, detections, lo);
    row.check_status = mapping::ToString(check.status);
    row.check_message = check.message;
    int named = 0;
    bool named_this = false;
    for (const mapping::MarkerCheck& m : check.markers) {
      if (!m.moved) continue;
      ++named;
      named_this = named_this || m.marker.id == id;
    }
    row.check_named = named_this && named == 1;
    run.moved.push_back(row);
  }
  cell.GoToStart();
  return run;
}

// --- report -----------------------------------------------------------------------------------

json Array6(const Vector6d& v) { return {v[0], v[1], v[2], v[3], v[4], v[5]}; }

json TruthJson(const TruthError& t) {
  return {{"count", t.count},
          {"mean_mm", t.mean_mm},
          {"max_mm", t.max_mm},
          {"mean_deg", t.mean_deg},
          {"max_deg", t.max_deg}};
}

std::string Cells(const Vector6d& v, int digits = 2) {
  std::string s;
  for (int i = 0; i < 6; ++i) s += " " + Fixed(v[i], digits) + " |";
  return s;
}
std::string Cells(const std::array<double, 6>& v, int digits = 2) {
  std::string s;
  for (double x : v) s += " " + Fixed(x, digits) + " |";
  return s;
}
std::string Pm(const std::array<double, 6>& v, int digits = 3) {
  std::string s;
  for (double x : v) s += " ±" + Fixed(x, digits) + " |";
  return s;
}
std::string TruthCells(const TruthError& t) {
  if (t.count == 0) return " — | — |";
  return " " + Fixed(t.mean_mm, 4) + " / " + Fixed(t.max_mm, 4) + " | " + Fixed(t.mean_deg, 4) +
         " / " + Fixed(t.max_deg, 4) + " |";
}
const char* Method(mapping::RelationMethod m) {
  return m == mapping::RelationMethod::kJoint ? "joint" : "Eq. 52 mean";
}
const std::array<double, 6>* ThesisOf(const ThesisPose* table, std::size_t n, int id) {
  for (std::size_t i = 0; i < n; ++i) {
    if (table[i].id == id) return &table[i].v;
  }
  return nullptr;
}

constexpr const char* kHeader6 = "X [mm] | Y [mm] | Z [mm] | α [°] | β [°] | γ [°] |";
constexpr const char* kRule6 = "---|---|---|---|---|---|";

json MapJson(const MapRun& run) {
  json j = {{"kind", mapping::ToString(run.kind)},
            {"status", run.status},
            {"message", run.message},
            {"verdict", run.verdict},
            {"joint_report", run.joint_report},
            {"views", run.views},
            {"views_accepted", run.views_accepted},
            {"build_seconds", run.build_seconds}};
  const bool m2o = run.kind == mapping::MapKind::kMarkerToObject;
  for (const RelationRow& r : run.relations) {
    json row = {{"marker", r.id},
                {"views", r.views},
                {"eq52_xyz_mm_abg_deg", Array6(r.eq52)},
                {"eq52_error_mm", r.eq52_error_mm},
                {"eq52_error_deg", r.eq52_error_deg},
                {"truth_xyz_mm_abg_deg", Array6(r.truth)}};
    if (r.has_joint) {
      row["joint_xyz_mm_abg_deg"] = Array6(r.joint);
      row["joint_error_mm"] = r.joint_error_mm;
      row["joint_error_deg"] = r.joint_error_deg;
      row["joint_sigma_mm"] = r.joint_sigma_mm;
    }
    if (m2o) {
      if (const auto* t = ThesisOf(kFigure117, 4, r.id)) row["thesis_figure117"] = *t;
    }
    j["relations"].push_back(row);
  }
  for (const StaticRow& r : run.rows) {
    json row = {{"map", Method(r.method)},
                {"grabs", r.grabs},
                {"located", r.located},
                {"mean_xyz_mm_abg_deg", Array6(r.mean)},
                {"range_rep", r.repeatability.range},
                {"tol_rep", r.repeatability.tol},
                {"true_error", TruthJson(r.truth)},
                {"mean_pose_true_error", TruthJson(r.mean_truth)},
                {"grabs_with_drops", r.grabs_with_drops}};
    for (std::size_t i = 0; i < r.per_marker.size(); ++i) {
      json m = {{"marker", r.per_marker[i].first},
                {"seen", r.per_marker_seen[i].second},
                {"mean_xyz_mm_abg_deg", Array6(r.per_marker[i].second)}};
      const auto* t = m2o ? ThesisOf(kTable25, 4, r.per_marker[i].first)
                          : ThesisOf(kTable28, 4, r.per_marker[i].first);
      if (t) m[m2o ? "thesis_table25" : "thesis_table28"] = *t;
      row["through_marker"].push_back(m);
    }
    j["static"].push_back(row);
  }
  j["thesis"] = m2o ? json{{"table26_map", kTable26Map},
                           {"table26_sbm_ect", kTable26Ect},
                           {"table27_range_rep", kTable27Range},
                           {"table27_tol_rep", kTable27Tol}}
                    : json{{"table29_map", kTable29Map},
                           {"table29_marker13", kTable29M13},
                           {"table30_range_rep", kTable30Range},
                           {"table30_tol_rep", kTable30Tol}};
  if (run.direct) {
    j["direct"] = {{"name", run.direct->name},
                   {"attempts", run.direct->attempts},
                   {"found", run.direct->found},
                   {"flagged", run.direct->flagged},
                   {"mean_xyz_mm_abg_deg", Array6(run.direct->mean)},
                   {"true_error", TruthJson(run.direct->truth)},
                   {"mean_seconds", run.direct->mean_seconds}};
  }
  for (const ViewCase& c : run.cases) {
    json cj = {{"case", c.name},
               {"status", c.status},
               {"off_views", c.off_views},
               {"off_rejected", c.off_rejected},
               {"good_views", c.good_views},
               {"good_rejected", c.good_rejected},
               {"through_map_true_error", TruthJson(c.through_map)}};
    for (const ViewCheck& v : c.views) {
      cj["views"].push_back({{"view", v.view},
                             {"altered", v.altered},
                             {"accepted", v.accepted},
                             {"reasons", v.reasons},
                             {"has_truth", v.has_truth},
                             {"true_error_mm", v.true_error_mm},
                             {"true_error_deg", v.true_error_deg}});
    }
    j["view_cases"].push_back(cj);
  }
  for (const MovedMarkerRow& m : run.moved) {
    j["moved_markers"].push_back({{"marker", m.id},
                                  {"shift_mm", {m.shift_mm.x(), m.shift_mm.y(), m.shift_mm.z()}},
                                  {"grabs", m.grabs},
                                  {"dropped", m.dropped},
                                  {"others_dropped", m.others_dropped},
                                  {"located", m.located},
                                  {"mean_moved_mm", m.mean_moved_mm},
                                  {"true_error", TruthJson(m.truth)},
                                  {"check_status", m.check_status},
                                  {"check_message", m.check_message},
                                  {"check_named_it", m.check_named}});
  }
  return j;
}

void MapMarkdown(const MapRun& run, std::ostringstream& md) {
  const bool m2o = run.kind == mapping::MapKind::kMarkerToObject;
  md << "\n## "
     << (m2o ? "M2O map (FPM 5–8 around the demo part)" : "M2M map (FPM 10–14, 13 is the object)")
     << "\n\nMapBuildSession: " << run.status << ", " << run.views_accepted << " of " << run.views
     << " views accepted, verdict " << run.verdict << ", " << Fixed(run.build_seconds, 1) << " s. "
     << run.message << "\n";
  if (!run.relations.empty()) {
    md << "\n### " << (m2o ? "Figure 117" : "Relations") << ": marker_i_from_object\n\n"
       << "| marker | relation | " << kHeader6 << " true error [mm / °] |"
       << (m2o ? " thesis (Figure 117) X / Y / Z [mm], α / β / γ [°] |" : "") << "\n|---|---|"
       << kRule6 << "---|" << (m2o ? "---|" : "") << "\n";
    for (const RelationRow& r : run.relations) {
      const auto* t = m2o ? ThesisOf(kFigure117, 4, r.id) : nullptr;
      std::string thesis;
      if (m2o) {
        thesis = t ? " " + Fixed((*t)[0], 2) + " / " + Fixed((*t)[1], 2) + " / " +
                         Fixed((*t)[2], 2) + ", " + Fixed((*t)[3], 2) + " / " + Fixed((*t)[4], 2) +
                         " / " + Fixed((*t)[5], 2) + " |"
                   : " — |";
      }
      md << "| " << r.id << " | Eq. 52 (" << r.views << " views) |" << Cells(r.eq52) << " "
         << Fixed(r.eq52_error_mm, 4) << " / " << Fixed(r.eq52_error_deg, 4) << " |" << thesis
         << "\n";
      if (r.has_joint) {
        md << "| " << r.id << " | joint (σ " << Fixed(r.joint_sigma_mm, 4) << " mm) |"
           << Cells(r.joint) << " " << Fixed(r.joint_error_mm, 4) << " / "
           << Fixed(r.joint_error_deg, 4) << " |" << (m2o ? " |" : "") << "\n";
      }
      md << "| " << r.id << " | truth (reference) |" << Cells(r.truth) << " — |"
         << (m2o ? " |" : "") << "\n";
    }
  }
  for (const StaticRow& r : run.rows) {
    md << "\n### " << (m2o ? "Table 25" : "Table 28")
       << ": camera_from_object through each marker (" << Method(r.method) << " map, " << r.located
       << " of " << r.grabs << " static grabs located"
       << (r.grabs_with_drops > 0
               ? ", " + std::to_string(r.grabs_with_drops) + " with a marker dropped"
               : "")
       << ")\n\n| marker | seen | " << kHeader6 << " thesis " << kHeader6 << "\n|---|---|" << kRule6
       << kRule6 << "\n";
    for (std::size_t i = 0; i < r.per_marker.size(); ++i) {
      const int id = r.per_marker[i].first;
      const auto* t = m2o ? ThesisOf(kTable25, 4, id) : ThesisOf(kTable28, 4, id);
      md << "| " << id << " | " << r.per_marker_seen[i].second << " |"
         << Cells(r.per_marker[i].second)
         << (t ? Cells(*t) : std::string(" — | — | — | — | — | — |")) << "\n";
    }
  }
  if (!run.rows.empty()) {
    md << "\n### " << (m2o ? "Table 26" : "Table 29") << ": the mean camera_from_object\n\n| row | "
       << kHeader6 << " true error mean / max [mm] | [°] |\n|---|" << kRule6 << "---|---|\n";
    for (const StaticRow& r : run.rows) {
      md << "| ours, " << Method(r.method) << " map (Eq. 53) |" << Cells(r.mean)
         << TruthCells(r.mean_truth) << "\n";
    }
    if (run.direct) {
      md << "| ours, " << run.direct->name << ", " << run.direct->found << " of "
         << run.direct->attempts << " |" << Cells(run.direct->mean) << TruthCells(run.direct->truth)
         << "\n";
    }
    md << "| thesis c_T_o |" << Cells(m2o ? kTable26Map : kTable29Map) << " — | — |\n"
       << "| thesis " << (m2o ? "SBM-ECT" : "c_T_m13") << " |"
       << Cells(m2o ? kTable26Ect : kTable29M13) << " — | — |\n";
    md << "\n### " << (m2o ? "Table 27" : "Table 30")
       << ": repeatability of the static detections\n\n| row | " << kHeader6 << "\n|---|" << kRule6
       << "\n";
    for (const StaticRow& r : run.rows) {
      md << "| range_rep, " << Method(r.method) << " |" << Cells(r.repeatability.range, 3) << "\n"
         << "| tol_rep, " << Method(r.method) << " |" << Pm(r.repeatability.tol) << "\n";
    }
    md << "| thesis range_rep |" << Cells(m2o ? kTable27Range : kTable30Range) << "\n"
       << "| thesis tol_rep |" << Pm(m2o ? kTable27Tol : kTable30Tol, 2) << "\n";
    md << "\n### True error of camera_from_object through the map (per static grab)\n\n"
       << "| map | located | mean / max [mm] | mean / max [°] |\n|---|---|---|---|\n";
    for (const StaticRow& r : run.rows) {
      md << "| " << Method(r.method) << " | " << r.located << " / " << r.grabs << " |"
         << TruthCells(r.truth) << "\n";
    }
  }
  if (!run.cases.empty()) {
    md << "\n### Views against the truth and the automatic proposal\n\n"
       << "| case | views > 0.5 mm off: rejected | good views rejected | map through the case "
          "[mm / °] | per view: true error mm (° ) proposal |\n|---|---|---|---|---|\n";
    for (const ViewCase& c : run.cases) {
      std::vector<std::string> per_view;
      for (const ViewCheck& v : c.views) {
        std::string s = std::to_string(v.view) + (v.altered ? "*" : "") + ": ";
        s += v.has_truth ? Fixed(v.true_error_mm, 3) + " (" + Fixed(v.true_error_deg, 3) + ")"
                         : "n/a";
        s += v.accepted ? " ok" : " REJ " + v.reasons;
        per_view.push_back(s);
      }
      md << "| " << c.name << " (" << c.status << ") | " << c.off_rejected << " of " << c.off_views
         << " | " << c.good_rejected << " of " << c.good_views << " |"
         << (c.through_map.count > 0 ? " " + Fixed(c.through_map.mean_mm, 4) + " / " +
                                           Fixed(c.through_map.mean_deg, 4) + " |"
                                     : " — |")
         << " " << Join(per_view, ", ") << " |\n";
    }
    md << "\n(* the case's altered views.)\n";
  }
  if (!run.moved.empty()) {
    md << "\n### A marker moved after the map was built\n\n"
       << "| marker | moved [mm] (world) | dropped / grabs | others dropped | said moved [mm] | "
          "object from the rest: located | true error mean / max [mm] | [°] | map check |\n"
          "|---|---|---|---|---|---|---|---|---|\n";
    for (const MovedMarkerRow& m : run.moved) {
      md << "| " << m.id << " | " << Fixed(m.shift_mm.x(), 2) << ", " << Fixed(m.shift_mm.y(), 2)
         << ", " << Fixed(m.shift_mm.z(), 2) << " | " << m.dropped << " / " << m.grabs << " | "
         << m.others_dropped << " | " << Fixed(m.mean_moved_mm, 3) << " | " << m.located << " |"
         << TruthCells(m.truth) << " " << m.check_status
         << (m.check_named ? " (names it)" : " (does not name it alone)") << " |\n";
    }
  }
}

// The targets, measured.
struct Target {
  std::string name, ours, thesis;
  bool met = false;
};

std::vector<Target> Targets(const MapAccuracyResult& r) {
  std::vector<Target> t;
  const auto joint_row = [](const MapRun& run) -> const StaticRow* {
    for (const StaticRow& s : run.rows)
      if (s.method == mapping::RelationMethod::kJoint) return &s;
    return run.rows.empty() ? nullptr : &run.rows.back();
  };
  if (r.m2o) {
    if (const StaticRow* s = joint_row(*r.m2o)) {
      t.push_back({"M2O tol_rep Z ≤ ±0.05 mm (" + std::string(Method(s->method)) + " map)",
                   "±" + Fixed(s->repeatability.tol[2], 3), "±0.11",
                   s->repeatability.tol[2] <= 0.05});
    }
    for (const StaticRow& s : r.m2o->rows) {
      t.push_back({"M2O true error ≤ 0.10 mm / 0.05° mean (" + std::string(Method(s.method)) + ")",
                   Fixed(s.truth.mean_mm, 4) + " mm / " + Fixed(s.truth.mean_deg, 4) + "°", "—",
                   s.truth.count > 0 && s.truth.mean_mm <= 0.10 && s.truth.mean_deg <= 0.05});
    }
    for (const ViewCase& c : r.m2o->cases) {
      t.push_back({"views > 0.5 mm off rejected, ≤ 1 good of 10 rejected (" + c.name + ")",
                   std::to_string(c.off_rejected) + " of " + std::to_string(c.off_views) + ", " +
                       std::to_string(c.good_rejected) + " of " + std::to_string(c.good_views),
                   "—",
                   // A bad-view case that made no view wrong has checked nothing.
                   c.good_views + c.off_views > 0 && (c.name == "as built" || c.off_views > 0) &&
                       c.off_rejected == c.off_views &&
                       c.good_rejected * 10 <= std::max(10, c.good_views + c.off_views)});
    }
    int dropped = 0, grabs = 0;
    TruthError worst;
    for (const MovedMarkerRow& m : r.m2o->moved) {
      dropped += m.dropped;
      grabs += m.grabs;
      worst.mean_mm = std::max(worst.mean_mm, m.truth.mean_mm);
      worst.mean_deg = std::max(worst.mean_deg, m.truth.mean_deg);
    }
    if (grabs > 0) {
      t.push_back({"moved marker dropped every time, the rest within 0.10 mm / 0.05°",
                   std::to_string(dropped) + " of " + std::to_string(grabs) + ", worst mean " +
                       Fixed(worst.mean_mm, 4) + " mm / " + Fixed(worst.mean_deg, 4) + "°",
                   "—", dropped == grabs && worst.mean_mm <= 0.10 && worst.mean_deg <= 0.05});
    }
  }
  if (r.m2m) {
    if (const StaticRow* s = joint_row(*r.m2m)) {
      t.push_back({"M2M tol_rep Z ≤ ±0.03 mm (" + std::string(Method(s->method)) + " map)",
                   "±" + Fixed(s->repeatability.tol[2], 3), "±0.05",
                   s->repeatability.tol[2] <= 0.03});
    }
    for (const StaticRow& s : r.m2m->rows) {
      t.push_back({"M2M true error ≤ 0.10 mm / 0.05° mean (" + std::string(Method(s.method)) + ")",
                   Fixed(s.truth.mean_mm, 4) + " mm / " + Fixed(s.truth.mean_deg, 4) + "°", "—",
                   s.truth.count > 0 && s.truth.mean_mm <= 0.10 && s.truth.mean_deg <= 0.05});
    }
  }
  return t;
}

}  // namespace

std::vector<std::string> MapAccuracyOptions::Validate() const {
  std::vector<std::string> p;
  const auto range = [&p](const char* field, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi)) {
      p.push_back(std::string(field) + ": must be within [" + Fixed(lo, 3) + ", " + Fixed(hi, 3) +
                  "], got " + Fixed(v, 3));
    }
  };
  if (!run_m2o && !run_m2m) p.push_back("run_m2o / run_m2m: at least one map must be run");
  range("width_px", width_px, 320, 8192);
  range("height_px", height_px, 256, 8192);
  range("views", views, 2, 100);
  range("grabs_per_view", grabs_per_view, 1, 1000);
  range("static_grabs", static_grabs, 2, 100000);
  range("direct_grabs", direct_grabs, 0, 100000);
  range("bad_views", bad_views, 0, views);
  range("injected_error_mm", injected_error_mm, 0.0, 100.0);
  range("injected_error_deg", injected_error_deg, 0.0, 90.0);
  range("bad_light_elevation_deg", bad_light_elevation_deg, 1.0, 89.0);
  range("moved_marker_mm", moved_marker_mm, 0.0, 100.0);
  range("moved_grabs", moved_grabs, 0, 100000);
  range("handeye_poses", handeye_poses, 3, 200);
  range("max_tilt_deg", max_tilt_deg, 0.0, 60.0);
  range("marker_sigma_px", marker_sigma_px, 0.0, 10.0);
  for (const auto& q : calibration.Validate()) p.push_back("calibration." + q);
  for (const auto& q : model.Validate()) p.push_back("model." + q);
  // The scenarios: FPM markers (and the part, M2O; marker 13 in the middle, M2M).
  const auto fpm_ids = [](const sim::Scenario& s) {
    std::vector<int> ids;
    for (const sim::PatternPlacement& q : s.workstation.patterns) {
      if (q.kind == sim::PatternKind::kFpm) ids.push_back(q.marker_id);
    }
    return ids;
  };
  if (run_m2o) {
    const auto ids = fpm_ids(m2o_scenario);
    if (ids.size() < 2) {
      p.push_back("m2o_scenario: needs at least 2 FPM markers (kind fpm), got " +
                  std::to_string(ids.size()));
    }
    if (m2o_scenario.workstation.parts.empty()) p.push_back("m2o_scenario: needs a part, got none");
  }
  bool plate = false;
  for (const sim::PatternPlacement& q : m2o_scenario.workstation.patterns) {
    plate = plate || q.kind == sim::PatternKind::kCalibrationPlate;
  }
  if (!plate) {
    p.push_back(
        "m2o_scenario: needs a calibration plate (the rig and the hand-eye are calibrated from "
        "it)");
  }
  if (run_m2m) {
    const auto ids = fpm_ids(m2m_scenario);
    if (std::count(ids.begin(), ids.end(), kM2mReference) != 1 || ids.size() < 3) {
      p.push_back(
          "m2m_scenario: needs FPM marker 13 (the object, thesis Figure 119) and at least "
          "2 more FPM markers, got " +
          std::to_string(ids.size()) + " FPM markers");
    }
  }
  if (given_calibration && (given_calibration->rig.left().width() != width_px ||
                            given_calibration->rig.left().height() != height_px)) {
    p.push_back("given_calibration: made at " +
                std::to_string(given_calibration->rig.left().width()) + "x" +
                std::to_string(given_calibration->rig.left().height()) + ", the run is at " +
                std::to_string(width_px) + "x" + std::to_string(height_px));
  }
  return p;
}

MapAccuracyResult RunMapAccuracy(const MapAccuracyOptions& o, ProgressSink& progress) {
  ThrowIfProblems("map-accuracy options", o.Validate());
  const auto start = Clock::now();
  MapAccuracyResult result;
  result.width_px = o.width_px;
  result.height_px = o.height_px;
  result.seed = o.seed;
  const sim::Scenario m2o = Prepared(o.m2o_scenario, o);
  const sim::Scenario m2m = Prepared(o.m2m_scenario, o);
  result.marker_sigma_px =
      o.marker_sigma_px > 0.0 ? o.marker_sigma_px : (o.width_px >= 2000 ? 0.026 : 0.035);

  // 0. The stereo calibration from rendered plate views, the hand-eye by its session.
  SubProgress calibration_progress(progress, 0.0, 0.1);
  result.calibration = o.given_calibration
                           ? *o.given_calibration
                           : CalibrateRigFromRenders(m2o, o.calibration, calibration_progress);
  const StereoRig& rig = result.calibration->rig;
  progress.Report(0.1, "hand-eye");
  SimCellOptions plate_cell_options;
  plate_cell_options.width_px = o.width_px;
  plate_cell_options.height_px = o.height_px;
  plate_cell_options.seed = o.seed;
  plate_cell_options.scenario = m2o;
  Pose flange_from_camera;
  {
    SimCell plate_cell = MakePlateCell(plate_cell_options);
    const workflows::HandEyeSessionResult he =
        CalibrateCellHandEye(plate_cell, rig, o.handeye_images, o.handeye_poses, o.seed);
    result.handeye_status = workflows::ToString(he.status);
    if (he.status != workflows::HandEyeSessionStatus::kOk) {
      result.handeye_status += ": " + he.message;
      result.seconds = SecondsSince(start);
      return result;
    }
    flange_from_camera = Plain(he.calibration.flange_from_camera);
    result.handeye_poses_used = he.poses_with_plate;
    const PoseDifference d = Difference(flange_from_camera, Plain(m2o.rig.flange_from_camera));
    result.handeye_error_mm = MmFromM(d.translation_m);
    result.handeye_error_deg = DegFromRad(d.rotation_rad);
  }

  // The FPM detector at this size (its smallest disc scales with the image).
  markers::FpmDetectorOptions fpm_options;
  fpm_options.min_submarker_diameter_px =
      std::max(12.0, fpm_options.min_submarker_diameter_px * o.width_px / 2560.0);
  MapSetup setup;
  setup.o = &o;
  setup.rig = &rig;
  setup.flange_from_camera = flange_from_camera;
  setup.fpm = std::make_shared<const markers::FpmDetector>(fpm_options);
  setup.sigma_px = result.marker_sigma_px;

  if (o.run_m2o) {
    progress.Report(0.15, "M2O map");
    MapCell cell = MakeMapCell(m2o, std::nullopt);
    // The demo part's shape models for the estimated rig.
    const auto models_start = Clock::now();
    const std::shared_ptr<const cad::Mesh> mesh = cell.cell.cameras->scene().parts.front().cad_mesh;
    Require(mesh != nullptr, "the M2O scenario's part has no CAD mesh");
    const cad::CadModel cad_model = cad::ModelFromMesh(*mesh, "demo_part");
    detection::ShapeModelOptions m = o.model;
    m.range = detection::DemoPartPoseRange();
    const auto model_for = [&](const CameraModel& camera) {
      if (o.model_cache.empty())
        return detection::CreateShapeModel(cad_model.mesh, cad_model.fingerprint, camera, m);
      return detection::LoadOrCreateShapeModel(o.model_cache, cad_model.mesh, cad_model.fingerprint,
                                               camera, m);
    };
    detection::ShapeModel left = model_for(rig.left()), right = model_for(rig.right());
    result.shape_model_seconds = SecondsSince(models_start);
    setup.object = std::make_shared<const detection::ObjectDetector>(cad_model, std::move(left),
                                                                     std::move(right), rig);
    SubProgress map_progress(progress, 0.2, o.run_m2m ? 0.7 : 1.0);
    result.m2o =
        RunOneMap(cell, setup, mapping::MapKind::kMarkerToObject, std::nullopt, map_progress);
  }
  if (o.run_m2m) {
    progress.Report(o.run_m2o ? 0.7 : 0.15, "M2M map");
    const int reference = kM2mReference;
    MapCell cell = MakeMapCell(m2m, reference);
    SubProgress map_progress(progress, o.run_m2o ? 0.7 : 0.2, 1.0);
    result.m2m = RunOneMap(cell, setup, mapping::MapKind::kMarkerToMarker, reference, map_progress);
  }
  result.seconds = SecondsSince(start);
  return result;
}

ExperimentReport FormatMapAccuracy(const MapAccuracyResult& r, const MapAccuracyOptions& o) {
  json j = {{"experiment", "map-accuracy"},
            {"thesis_section", "5.6"},
            {"width_px", r.width_px},
            {"height_px", r.height_px},
            {"seed", r.seed},
            {"views", o.views},
            {"grabs_per_view", o.grabs_per_view},
            {"static_grabs", o.static_grabs},
            {"max_tilt_deg", o.max_tilt_deg},
            {"marker_sigma_px", r.marker_sigma_px},
            {"handeye",
             {{"status", r.handeye_status},
              {"images", o.handeye_images == ObservationMode::kRendered ? "rendered" : "projected"},
              {"poses", o.handeye_poses},
              {"poses_used", r.handeye_poses_used},
              {"error_mm", r.handeye_error_mm},
              {"error_deg", r.handeye_error_deg}}},
            {"shape_model_seconds", r.shape_model_seconds},
            {"seconds", r.seconds}};
  if (r.calibration) j["calibration"] = json::parse(RenderedCalibrationJson(*r.calibration));
  if (r.m2o) j["m2o"] = MapJson(*r.m2o);
  if (r.m2m) j["m2m"] = MapJson(*r.m2m);
  std::ostringstream md;
  md << "# Map accuracy (thesis 5.6) on the simulator\n\n"
     << r.width_px << " x " << r.height_px << ", seed " << r.seed << ", " << o.views << " views of "
     << o.grabs_per_view << " grabs, " << o.static_grabs << " static grabs, FPM pixel noise "
     << Fixed(r.marker_sigma_px, 3) << " px assumed. ";
  if (r.calibration) {
    md << "Stereo calibration from " << r.calibration->views_used << " rendered plate views (RMS "
       << Fixed(r.calibration->rms_px, 4) << " px; right_from_left off by "
       << Fixed(r.calibration->right_from_left_translation_error_mm, 4) << " mm / "
       << Fixed(r.calibration->right_from_left_rotation_error_deg, 4) << "°). ";
  }
  md << "Hand-eye by HandEyeSession ("
     << (o.handeye_images == ObservationMode::kRendered ? "rendered" : "projected") << ", "
     << o.handeye_poses << " poses): " << r.handeye_status;
  if (r.handeye_poses_used > 0) {
    md << ", X off by " << Fixed(r.handeye_error_mm, 3) << " mm / " << Fixed(r.handeye_error_deg, 3)
       << "° (truth, reference)";
  }
  md << ". View tilt up to "
     << (o.max_tilt_deg > 0.0 ? Fixed(o.max_tilt_deg, 1) + "°"
                              : std::string("the session's default"))
     << ". Run time " << Fixed(r.seconds, 0) << " s.\n";
  if (r.m2o) MapMarkdown(*r.m2o, md);
  if (r.m2m) MapMarkdown(*r.m2m, md);
  const std::vector<Target> targets = Targets(r);
  if (!targets.empty()) {
    md << "\n## Targets (issue 14)\n\n| target | ours | thesis | met |\n|---|---|---|---|\n";
    for (const Target& t : targets) {
      md << "| " << t.name << " | " << t.ours << " | " << t.thesis << " | "
         << (t.met ? "yes" : "**no**") << " |\n";
      j["targets"].push_back(
          {{"target", t.name}, {"ours", t.ours}, {"thesis", t.thesis}, {"met", t.met}});
    }
  }
  return {j.dump(2), md.str()};
}

}  // namespace waymark::experiments
