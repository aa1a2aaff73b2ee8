// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/sim_job_cell.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/markers/detector_factory.h"
#include "engine/markers/stereo_pose.h"
#include "engine/robot/kinematics.h"
#include "engine/servoing/map_observer.h"
#include "engine/sim/robot_error_model.h"

namespace waymark::workflows {
namespace {

Pose Plain(const Pose& pose) { return pose.WithFrames(Frame::Unspecified(), Frame::Unspecified()); }

Pose ToolOffset(double offset_m) {
  return Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, -offset_m));
}

bool IsMarkerPattern(const sim::PatternPlacement& p) {
  return MarkerTypeOfPattern(p.kind).has_value();
}

}  // namespace

const char* ToString(JobStation station) { return station == JobStation::kPick ? "pick" : "place"; }

std::vector<std::string> SimJobCellOptions::Validate() const {
  std::vector<std::string> problems;
  if (width_px < 0 || height_px < 0 || (width_px == 0) != (height_px == 0)) {
    problems.push_back("width_px, height_px: both 0 (the scenario's) or both > 0, got " +
                       std::to_string(width_px) + " x " + std::to_string(height_px));
  } else if (width_px != 0 && (width_px < 64 || height_px < 64)) {
    problems.push_back("width_px, height_px: must be at least 64 x 64, got " +
                       std::to_string(width_px) + " x " + std::to_string(height_px));
  }
  if (flange_from_tool && !(flange_from_tool->translation().norm() < 1.0)) {
    problems.push_back("flange_from_tool: the TCP must lie within 1 m of the flange, got " +
                       Fixed(MmFromM(flange_from_tool->translation().norm()), 1) + " mm");
  }
  if (!(std::isfinite(pick_station_x_mm) && std::isfinite(pick_station_y_mm) &&
        std::hypot(pick_station_x_mm, pick_station_y_mm) >= 700.0)) {
    problems.push_back(
        "pick_station_x_mm, pick_station_y_mm: the pick station must be at least 700 mm from the "
        "place station (its markers would be seen from the other), got " +
        Fixed(std::hypot(pick_station_x_mm, pick_station_y_mm), 0) + " mm");
  }
  if (!(std::isfinite(pick_station_yaw_deg) && std::abs(pick_station_yaw_deg) <= 180.0)) {
    problems.push_back("pick_station_yaw_deg: must be within ±180, got " +
                       Fixed(pick_station_yaw_deg, 2));
  }
  if (pick_marker_id_shift < 1) {
    problems.push_back("pick_marker_id_shift: must be >= 1, got " +
                       std::to_string(pick_marker_id_shift));
  }
  if (!(std::isfinite(look_offset_mm) && look_offset_mm >= 50.0 && look_offset_mm <= 800.0)) {
    problems.push_back("look_offset_mm: must be in [50, 800], got " + Fixed(look_offset_mm, 1));
  }
  for (const std::string& p : gripper.Validate()) problems.push_back("gripper." + p);
  return problems;
}

std::vector<std::string> ProjectedObserverOptions::Validate() const {
  std::vector<std::string> problems;
  if (!(std::isfinite(sigma_px) && sigma_px >= 0.0 && sigma_px <= 5.0)) {
    problems.push_back("sigma_px: must be in [0, 5], got " + Fixed(sigma_px, 4));
  }
  if (!(std::isfinite(grab_s) && grab_s >= 0.0)) {
    problems.push_back("grab_s: must be >= 0, got " + Fixed(grab_s, 3));
  }
  if (!(std::isfinite(image_margin_px) && image_margin_px >= 0.0)) {
    problems.push_back("image_margin_px: must be >= 0, got " + Fixed(image_margin_px, 1));
  }
  for (const std::string& p : locate.Validate()) problems.push_back("locate." + p);
  return problems;
}

// --- ProjectedMarkerObserver -----------------------------------------------------------------

ProjectedMarkerObserver::ProjectedMarkerObserver(std::vector<Marker> markers, StereoRig true_rig,
                                                 StereoRig rig, mapping::MarkerMap map,
                                                 WorldFromLeft world_from_left, Clock clock,
                                                 ProjectedObserverOptions options)
    : markers_(std::move(markers)),
      true_rig_(std::move(true_rig)),
      rig_(std::move(rig)),
      map_(std::move(map)),
      world_from_left_(std::move(world_from_left)),
      clock_(std::move(clock)),
      options_(std::move(options)),
      random_(options_.seed) {
  Require(static_cast<bool>(world_from_left_), "ProjectedMarkerObserver needs a camera pose");
  ThrowIfProblems("projected observer options", options_.Validate());
}

void ProjectedMarkerObserver::InjectFailure(const std::string& message, int after_sightings) {
  Require(after_sightings >= 0, "InjectFailure: after_sightings must be >= 0");
  failure_ = message;
  failure_after_ = after_sightings;
}

markers::StereoDetections ProjectedMarkerObserver::SeeMarkers(const Pose& world_from_left) {
  markers::StereoDetections out;
  const Pose left_from_world = Plain(world_from_left).inverse();
  const auto inside = [&](const CameraModel& camera, const Eigen::Vector2d& px) {
    const double m = options_.image_margin_px;
    return px.x() >= m && px.y() >= m && px.x() <= camera.width() - 1 - m &&
           px.y() <= camera.height() - 1 - m;
  };
  for (const Marker& marker : markers_) {
    const mapping::MarkerKey key{marker.layout.type, marker.layout.id};
    if (visible_ && std::find(visible_->begin(), visible_->end(), key) == visible_->end()) {
      continue;
    }
    const std::size_t n = marker.layout.points.size();
    markers::Detection2d left, right;
    left.type = right.type = marker.layout.type;
    left.id = right.id = marker.layout.id;
    left.confidence = right.confidence = 1.0;
    left.points_px.assign(n, std::nullopt);
    right.points_px.assign(n, std::nullopt);
    markers::MarkerPose3d pose;
    pose.type = marker.layout.type;
    pose.id = marker.layout.id;
    pose.points_camera_m.assign(n, std::nullopt);
    pose.triangulation_rms_px.assign(n, std::nan(""));
    pose.fit_residual_m.assign(n, std::nullopt);
    int in_view = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d x = left_from_world * marker.true_points_world[i];
      if (x.z() <= 0.0) continue;
      auto l = true_rig_.left().Project(x);
      auto r = true_rig_.right().Project(true_rig_.right_from_left() * x);
      if (!l || !r || !inside(true_rig_.left(), *l) || !inside(true_rig_.right(), *r)) continue;
      *l += Eigen::Vector2d(random_.Normal(), random_.Normal()) * options_.sigma_px;
      *r += Eigen::Vector2d(random_.Normal(), random_.Normal()) * options_.sigma_px;
      left.points_px[i] = *l;
      right.points_px[i] = *r;
      ++in_view;
      const auto tri = rig_.Triangulate(*l, *r);
      if (!tri) continue;
      pose.points_camera_m[i] = tri->p_in_left;
      pose.triangulation_rms_px[i] = tri->rms_px;
    }
    // As the detectors: a marker is found with all its points or not at all.
    if (in_view < static_cast<int>(n)) continue;
    out.left.markers.push_back(left);
    out.right.markers.push_back(right);
    const markers::MarkerFrameEstimate frame = markers::EstimateMarkerFrame(
        marker.layout, pose.points_camera_m, markers::FrameMethod::kRigidFit);
    if (!frame.camera_from_marker) continue;
    pose.camera_from_marker =
        frame.camera_from_marker->WithFrames(Frame::Camera(), Frame::Marker(pose.id));
    double sum2 = 0.0;
    int count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!pose.points_camera_m[i]) continue;
      const Eigen::Vector2d q = marker.layout.points[i].position_m;
      const double d = (Plain(*frame.camera_from_marker) * Eigen::Vector3d(q.x(), q.y(), 0.0) -
                        *pose.points_camera_m[i])
                           .norm();
      pose.fit_residual_m[i] = d;
      sum2 += d * d;
      ++count;
    }
    pose.fit_rms_m = count > 0 ? std::sqrt(sum2 / count) : 0.0;
    out.markers.push_back(std::move(pose));
  }
  std::sort(out.markers.begin(), out.markers.end(),
            [](const auto& a, const auto& b) { return a.id < b.id; });
  return out;
}

servoing::ObjectSighting ProjectedMarkerObserver::Observe() {
  ++sightings_;
  if (failure_) {
    if (failure_after_ == 0) {
      const std::string message = *failure_;
      failure_.reset();
      throw EnvironmentError(EnvironmentKind::kCamera, "camera lost: " + message);
    }
    --failure_after_;
  }
  const auto start = std::chrono::steady_clock::now();
  if (clock_) clock_(options_.grab_s);
  const std::vector<markers::MarkerPose3d> seen = SeeMarkers(world_from_left_()).markers;
  const mapping::LocateResult located = mapping::LocateObject(map_, rig_, seen, options_.locate);
  return servoing::SightingFrom(
      located, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

// --- SimJobCell -------------------------------------------------------------------------------

SimJobCell::SimJobCell(const sim::Scenario& scenario, const SimJobCellOptions& options)
    : scenario_(scenario), options_(options) {
  ThrowIfProblems("job cell options", options_.Validate());
  sim::Scenario& s = scenario_;
  if (options_.seed) s.seed = *options_.seed;
  if (options_.width_px > 0) sim::SetResolution(s, options_.width_px, options_.height_px);

  // The place station: the scenario's workstation as it is.
  std::vector<std::string> problems;
  if (s.workstation.parts.empty()) {
    problems.push_back("workstation.parts: a job needs the part to pick and place, found none");
  }
  std::vector<sim::PatternPlacement> place_markers;
  for (const sim::PatternPlacement& p : s.workstation.patterns) {
    if (IsMarkerPattern(p)) place_markers.push_back(p);
  }
  if (place_markers.size() < 2) {
    problems.push_back(
        "workstation.patterns: a job needs at least 2 markers around the part, "
        "found " +
        std::to_string(place_markers.size()));
  }
  for (const sim::PatternPlacement& p : place_markers) {
    if (p.kind != place_markers.front().kind) {
      problems.push_back(
          "workstation.patterns: every marker of a job station must be of one "
          "kind, found " +
          sim::PatternKindName(p.kind) + " beside " +
          sim::PatternKindName(place_markers.front().kind));
      break;
    }
  }
  if (!problems.empty()) ThrowBadInput("job scenario: " + Join(problems, "; "));
  std::sort(place_markers.begin(), place_markers.end(),
            [](const auto& a, const auto& b) { return a.marker_id < b.marker_id; });
  marker_type_ = *MarkerTypeOfPattern(place_markers.front().kind);
  marker_size_mm_ = place_markers.front().marker_size_mm;
  const sim::PartPlacement part = s.workstation.parts.front();
  if (options_.flange_from_tool) {
    flange_from_tool_ = Plain(*options_.flange_from_tool);
  } else {
    const Eigen::Vector3d on_axis =
        Plain(s.rig.flange_from_camera) * Eigen::Vector3d(0.0, 0.0, 0.45);
    flange_from_tool_ = Pose(Eigen::Matrix3d::Identity(),
                             on_axis - Eigen::Vector3d(0.0, 0.0, MFromMm(options_.look_offset_mm)));
  }

  place_.name = "place station";
  place_.kind = mapping::MapKind::kMarkerToObject;
  place_.part = part.name;
  place_.world_from_station = Pose::Identity();
  place_.world_from_part = Plain(part.world_from_object);
  place_.world_from_map_frame = place_.world_from_part;
  place_.map_frame_from_grasp = Plain(options_.object_from_grasp);
  place_.world_from_nominal_base = Plain(s.world_from_base);
  for (const sim::PatternPlacement& p : place_markers) {
    place_.markers.push_back({marker_type_, p.marker_id});
    place_.marker_patterns.push_back(p.name);
  }

  // The pick station: the part and its markers copied along the table, marker ids shifted.
  const Pose world_from_pick(
      Eigen::Matrix3d(
          Eigen::AngleAxisd(RadFromDeg(options_.pick_station_yaw_deg), Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d(MFromMm(options_.pick_station_x_mm), MFromMm(options_.pick_station_y_mm),
                      0.0));
  pick_.name = "pick station";
  pick_.kind = mapping::MapKind::kMarkerToMarker;
  pick_.world_from_station = world_from_pick;
  sim::PartPlacement pick_part = part;
  pick_part.name = "pick_" + part.name;
  pick_part.world_from_object = world_from_pick * Plain(part.world_from_object);
  pick_.part = pick_part.name;
  pick_.world_from_part = pick_part.world_from_object;
  s.workstation.parts.push_back(pick_part);
  for (const sim::PatternPlacement& p : place_markers) {
    sim::PatternPlacement copy = p;
    copy.marker_id = p.marker_id + options_.pick_marker_id_shift;
    copy.name = "pick_" + p.name + "_as_" + std::to_string(copy.marker_id);
    copy.world_from_plane = world_from_pick * Plain(p.world_from_plane);
    pick_.markers.push_back({marker_type_, copy.marker_id});
    pick_.marker_patterns.push_back(copy.name);
    if (!pick_.reference_marker) {
      pick_.reference_marker = pick_.markers.back();
      pick_.world_from_map_frame = copy.world_from_plane;
    }
    s.workstation.patterns.push_back(copy);
  }
  pick_.map_frame_from_grasp =
      pick_.world_from_map_frame.inverse() * pick_.world_from_part * place_.map_frame_from_grasp;
  pick_.world_from_nominal_base = world_from_pick * place_.world_from_nominal_base;
  // One long table under both stations.
  const double reach_x_mm = std::abs(options_.pick_station_x_mm) + 700.0;
  const double reach_y_mm = std::abs(options_.pick_station_y_mm) + 500.0;
  s.workstation.table_size_x_mm = std::max(s.workstation.table_size_x_mm, 2.0 * reach_x_mm);
  s.workstation.table_size_y_mm = std::max(s.workstation.table_size_y_mm, 2.0 * reach_y_mm);
  const std::vector<std::string> scenario_problems = sim::ValidateScenario(s);
  if (!scenario_problems.empty()) {
    ThrowBadInput("job scenario with the pick station added: " + Join(scenario_problems, "; ") +
                  " (a marker id beyond its type's range? lower pick_marker_id_shift)");
  }

  const Pose station_from_base = s.world_from_base.WithFrames(Frame::Workstation(), Frame::Base());
  pick_platform_ = std::make_unique<sim::Platform>(s.docking, s.seed * 2 + 101, station_from_base);
  place_platform_ = std::make_unique<sim::Platform>(s.docking, s.seed * 2 + 202, station_from_base);
  sim::RobotErrorOptions errors = s.robot;
  errors.perfect = options_.perfect_robot;
  robot_ = std::make_unique<sim::SimulatedRobot>(errors, s.seed, sim::HomeJoints());
  faulty_ = std::make_unique<sim::FaultyRobot>(*robot_);
  world_from_base_ = pick_.world_from_nominal_base;
  cameras_ = std::make_unique<sim::SimulatedCameraPair>(s, [this] { return TrueWorldFromLeft(); });
  cameras_->Open();
  // The M2M object frame is the reference marker as measured (its as-built points), and the
  // part's place in it the layout's: where the part lies relative to that measured frame.
  pick_.world_from_map_frame = FittedWorldFromMarker(pick_, 0);
  pick_.map_frame_from_grasp =
      pick_.world_from_map_frame.inverse() * pick_.world_from_part * place_.map_frame_from_grasp;
  gripper_ = std::make_unique<sim::SimulatedGripper>([this] { return TrueWorldFromTool(); },
                                                     options_.gripper);
  DockAt(JobStation::kPick);
}

std::function<void(double)> SimJobCell::Wait() {
  sim::SimulatedRobot* robot = robot_.get();
  return [robot](double seconds) { robot->AdvanceClock(std::max(0.0, seconds)); };
}

const SimStationTruth& SimJobCell::Station(JobStation station) const {
  return station == JobStation::kPick ? pick_ : place_;
}

SimStationTruth& SimJobCell::StationRef(JobStation station) {
  return station == JobStation::kPick ? pick_ : place_;
}

int SimJobCell::DockAt(JobStation station) {
  sim::Platform& platform = station == JobStation::kPick ? *pick_platform_ : *place_platform_;
  const int dock = platform.Dock();
  const SimStationTruth& st = Station(station);
  world_from_base_ = st.world_from_station * Plain(platform.TrueWorkstationFromBase());
  docked_at_ = station;
  // The arm's look pose, taught relative to the platform: the tool above the station's nominal
  // grasp as seen from the nominal docking.
  const Pose base_from_flange =
      st.world_from_nominal_base.inverse() * st.world_from_map_frame * st.map_frame_from_grasp *
      ToolOffset(MFromMm(options_.look_offset_mm)) * flange_from_tool_.inverse();
  const robot::Ur10Kinematics nominal;
  const robot::NearestIkResult ik = nominal.NearestSolution(
      base_from_flange.WithFrames(Frame::Base(), Frame::Flange()), sim::HomeJoints());
  if (ik.status != robot::IkStatus::kSolved) {
    throw std::runtime_error(std::string("the look pose of the ") + st.name +
                             " is not reachable from the docking: " + ik.message);
  }
  robot_->Resume();
  const robot::MoveResult moved = robot_->MoveJ(ik.solution.joints);
  if (!moved.Moved() && moved.status != robot::MoveStatus::kIgnoredTooSmall) {
    throw std::runtime_error("moving to the look pose of the " + st.name +
                             " failed: " + moved.message);
  }
  robot_->AdvanceClock(1.0);  // the arm has settled before the job starts
  ArmGripperTruth(station);
  return dock;
}

MapTarget SimJobCell::Target(JobStation station) const {
  const SimStationTruth& st = Station(station);
  MapTarget target;
  target.kind = st.kind;
  target.reference_marker = st.reference_marker;
  target.markers = st.markers;
  return target;
}

std::vector<markers::MarkerLayout> SimJobCell::Layouts(JobStation station) const {
  markers::DetectorRequest request;
  request.type = marker_type_;
  request.size_mm = marker_size_mm_;
  for (const mapping::MarkerKey& k : Station(station).markers) request.ids.push_back(k.id);
  request.image_width_px = scenario_.rig.left.width_px;
  const markers::DetectorResult made = markers::MakeDetector(request);
  Require(made.detector != nullptr, "job cell: no detector for its markers: " + made.failure);
  std::vector<markers::MarkerLayout> layouts;
  for (const mapping::MarkerKey& k : Station(station).markers) {
    layouts.push_back(made.detector->Layout(k.id));
  }
  return layouts;
}

StereoRig SimJobCell::TrueRig() const {
  return StereoRig(scenario_.rig.left.Model(), scenario_.rig.right.Model(),
                   scenario_.right_from_left());
}

Pose SimJobCell::TrueWorldFromLeft() const {
  return world_from_base_ * Plain(robot_->TrueBaseFromFlange()) *
         Plain(scenario_.rig.flange_from_camera);
}

Pose SimJobCell::TrueWorldFromTool() const {
  return world_from_base_ * Plain(robot_->TrueBaseFromFlange()) * flange_from_tool_;
}

Pose SimJobCell::FittedWorldFromMarker(const SimStationTruth& st, std::size_t index) const {
  const sim::GroundTruth truth = cameras_->Truth();
  const auto plane = std::find_if(truth.planes.begin(), truth.planes.end(), [&](const auto& p) {
    return p.name == st.marker_patterns[index];
  });
  Require(plane != truth.planes.end(), "job cell: marker pattern missing from the scene");
  markers::DetectorRequest request;
  request.type = marker_type_;
  request.size_mm = marker_size_mm_;
  request.ids = {st.markers[index].id};
  request.image_width_px = scenario_.rig.left.width_px;
  const markers::DetectorResult made = markers::MakeDetector(request);
  Require(made.detector != nullptr, "job cell: no detector for its markers: " + made.failure);
  const markers::MarkerLayout layout = made.detector->Layout(st.markers[index].id);
  std::vector<std::optional<Eigen::Vector3d>> points;
  for (const markers::LayoutPoint& point : layout.points) {
    const auto f = std::find_if(plane->features.begin(), plane->features.end(),
                                [&](const sim::FeatureTruth& t) { return t.name == point.name; });
    points.push_back(f != plane->features.end()
                         ? f->true_in_world
                         : Plain(plane->world_from_plane) *
                               Eigen::Vector3d(point.position_m.x(), point.position_m.y(), 0.0));
  }
  const markers::MarkerFrameEstimate fitted =
      markers::EstimateMarkerFrame(layout, points, markers::FrameMethod::kRigidFit);
  return fitted.camera_from_marker ? Plain(*fitted.camera_from_marker)
                                   : Plain(plane->world_from_plane);
}

mapping::MarkerMap SimJobCell::TrueMap(JobStation station) const {
  const SimStationTruth& st = Station(station);
  const sim::GroundTruth truth = cameras_->Truth();
  mapping::MarkerMap map;
  map.kind = st.kind;
  map.reference_marker = st.reference_marker;
  for (std::size_t i = 0; i < st.markers.size(); ++i) {
    if (st.reference_marker && st.markers[i] == *st.reference_marker) continue;
    const auto plane = std::find_if(truth.planes.begin(), truth.planes.end(),
                                    [&](const auto& p) { return p.name == st.marker_patterns[i]; });
    Require(plane != truth.planes.end(), "job cell: marker pattern missing from the scene");
    mapping::MarkerRelation r;
    r.marker = st.markers[i];
    r.marker_from_object = (FittedWorldFromMarker(st, i).inverse() * st.world_from_map_frame)
                               .WithFrames(Frame::Marker(r.marker.id), Frame::Object());
    // A map as good as the thesis's best (5.6: a few hundredths of a mm): small, not zero, so
    // the information-weighted mean stays well posed.
    Eigen::Matrix<double, 6, 1> sd;
    sd << RadFromDeg(0.005), RadFromDeg(0.005), RadFromDeg(0.005), 1e-5, 1e-5, 1e-5;
    r.covariance = sd.cwiseProduct(sd).asDiagonal();
    r.views = 10;
    map.relations.push_back(r);
  }
  std::sort(map.relations.begin(), map.relations.end(),
            [](const auto& a, const auto& b) { return a.marker < b.marker; });
  return map;
}

void SimJobCell::ArmGripperTruth(JobStation station) {
  const SimStationTruth& st = Station(station);
  gripper_->SetGraspTarget(st.name, st.world_from_map_frame * st.map_frame_from_grasp);
}

std::unique_ptr<ProjectedMarkerObserver> SimJobCell::ProjectedObserver(
    JobStation station, const mapping::MarkerMap& map, const StereoRig& rig,
    const ProjectedObserverOptions& options) {
  const SimStationTruth& st = Station(station);
  const sim::GroundTruth truth = cameras_->Truth();
  const std::vector<markers::MarkerLayout> layouts = Layouts(station);
  std::vector<ProjectedMarkerObserver::Marker> observed;
  for (std::size_t i = 0; i < st.markers.size(); ++i) {
    const auto plane = std::find_if(truth.planes.begin(), truth.planes.end(),
                                    [&](const auto& p) { return p.name == st.marker_patterns[i]; });
    Require(plane != truth.planes.end(), "job cell: marker pattern missing from the scene");
    ProjectedMarkerObserver::Marker m;
    m.layout = layouts[i];
    for (const markers::LayoutPoint& point : m.layout.points) {
      const auto feature =
          std::find_if(plane->features.begin(), plane->features.end(),
                       [&](const sim::FeatureTruth& f) { return f.name == point.name; });
      m.true_points_world.push_back(
          feature != plane->features.end()
              ? feature->true_in_world
              : Plain(plane->world_from_plane) *
                    Eigen::Vector3d(point.position_m.x(), point.position_m.y(), 0.0));
    }
    observed.push_back(std::move(m));
  }
  return std::make_unique<ProjectedMarkerObserver>(
      std::move(observed), TrueRig(), rig, map, [this] { return TrueWorldFromLeft(); }, Wait(),
      options);
}

}  // namespace waymark::workflows
