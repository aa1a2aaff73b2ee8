// SPDX-License-Identifier: GPL-3.0-or-later
// MapBuildSession: the view planner's constraints, the solve on synthetic observations
// (mapping_test_util.h) with its verdict and the technician's overrides, bad options, and the
// live session on the simulator: the demo workstation (the demo part, FPM markers 5-8) rendered
// at a small resolution, the simulated UR10 driven through the planned views, M2O and M2M maps
// against the scene's truth, cancellation and a lost camera leaving the robot stopped, and a
// rendered map capture read back.

#include "engine/workflows/map_build_session.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "engine/cad/cad_model.h"
#include "engine/cad/mesh.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/detection/shape_model.h"
#include "engine/mapping/mapping_test_util.h"
#include "engine/markers/fpm_detector.h"
#include "engine/sim/ground_truth.h"
#include "engine/sim/scenario.h"
#include "engine/sim/sim_robot.h"
#include "engine/sim/simulated_camera_pair.h"
#include "engine/workflows/sim_capture.h"

namespace waymark::workflows {
namespace {

using mapping::MarkerKey;
using mapping::testing::Fpm;

const VerdictReason* FindReason(const Verdict& verdict, const std::string& rule) {
  for (const VerdictReason& r : verdict.reasons()) {
    if (r.rule == rule) return &r;
  }
  return nullptr;
}

cad::CadModel DemoCad() {
  return cad::ModelFromMesh(cad::MakeDemoPart(cad::DemoCadPartOptions()), "demo_part");
}

// An object detector that is never asked to detect (Solve on handed-in observations): its CAD
// model draws the evidence's contours.
std::shared_ptr<const detection::ObjectDetector> ContourOnlyDetector(const StereoRig& rig) {
  return std::make_shared<detection::ObjectDetector>(DemoCad(), detection::ShapeModel{},
                                                     detection::ShapeModel{}, rig);
}

// ---------------------------------------------------------------------------------------------
// Solve on synthetic observations.

TEST(MapBuildSessionSolve, SyntheticM2oRelationsMatchTheTruthWithEvidenceAndVerdict) {
  mapping::testing::SyntheticScene scene;
  const mapping::testing::ObjectNoise noise;
  mapping::MapBuildInput in = scene.M2oInput(8, 4, noise);
  MapBuildSessionOptions options;
  options.grabs_per_view = 4;
  MapBuildSession session(scene.rig(), std::make_shared<markers::FpmDetector>(),
                          ContourOnlyDetector(scene.rig()), MapTarget{}, options);
  const MapBuildSessionResult r = session.Solve(in.views);
  ASSERT_EQ(r.status, MapBuildSessionStatus::kOk) << r.message;
  ASSERT_EQ(r.build.views.size(), 8u);
  ASSERT_EQ(r.evidence.size(), 8u);
  ASSERT_EQ(r.build.map.relations.size(), 4u);
  // Eq. 52 over 8 views whose object detections carry 0.10 mm depth / 0.04° per view (1 sigma):
  // each relation to about 0.10 / sqrt(8) = 0.035 mm in depth plus the 0.04° tilt's swing over
  // the ~100 mm lever (0.07 mm / sqrt(8) = 0.025 mm): 4 sigma of both is 0.17 mm.
  for (const mapping::MarkerRelation& rel : r.build.map.relations) {
    const PoseDifference d =
        Difference(scene.TrueMarkerFromObject(rel.marker.id), rel.marker_from_object);
    EXPECT_LT(MmFromM(d.translation_m), 0.17) << rel.marker.ToString();
  }
  for (std::size_t j = 0; j < r.evidence.size(); ++j) {
    const ViewEvidence& e = r.evidence[j];
    EXPECT_EQ(e.markers_seen, 4) << j;
    EXPECT_FALSE(e.left.contours_px.empty()) << j;
    EXPECT_FALSE(e.right.contours_px.empty()) << j;
    ASSERT_EQ(e.left.marker_centres_px.size(), 4u) << j;
    // The projected centre of a marker is where its pose puts it: inside the image.
    for (const auto& [key, px] : e.left.marker_centres_px) {
      EXPECT_TRUE(scene.rig().left().Contains(px)) << key.ToString();
    }
    // The contours lie inside the image around the object's projection.
    const auto centre = scene.rig().left().Project(
        r.input.views[j].grabs[0].object->camera_from_object.translation());
    ASSERT_TRUE(centre.has_value());
    double nearest = 1e9;
    for (const auto& line : e.left.contours_px) {
      for (const Eigen::Vector2d& p : line) nearest = std::min(nearest, (p - *centre).norm());
    }
    EXPECT_LT(nearest, 300.0) << j;  // the part is 100 x 60 mm: ~550 x 330 px at 465 mm
  }
  EXPECT_TRUE(r.verdict.IsUsable()) << r.verdict.Report();
  for (const char* rule : {"map.accepted_views", "map.relation_spread_mm", "map.joint_vs_mean"}) {
    const VerdictReason* reason = FindReason(r.verdict, rule);
    ASSERT_NE(reason, nullptr) << rule << "\n" << r.verdict.Report();
    EXPECT_FALSE(reason->source.empty()) << rule;
  }
  const VerdictReason* views = FindReason(r.verdict, "map.accepted_views");
  EXPECT_EQ(views->value, 8.0);
  EXPECT_EQ(views->unit, "views");
  ASSERT_FALSE(r.build.joint.empty()) << r.build.joint_report;
  const VerdictReason* joint = FindReason(r.verdict, "map.joint_vs_mean");
  EXPECT_EQ(joint->unit, "mm");
  EXPECT_LE(joint->value, joint->limit) << r.verdict.Report();
  const std::string report = r.Report();
  EXPECT_NE(report.find("Eq. 52"), std::string::npos) << report;
  EXPECT_NE(report.find("joint estimate"), std::string::npos) << report;
  EXPECT_NE(report.find("fpm 7"), std::string::npos) << report;
}

TEST(MapBuildSessionSolve, TechnicianOverridesTheProposalThroughRebuild) {
  mapping::testing::SyntheticScene scene({5, 6, 7, 8}, 4);
  const mapping::testing::ObjectNoise noise;
  mapping::MapBuildInput in = scene.M2oInput(7, 3, noise);
  // View 3's object detection is 2 mm off in depth (bad illumination): the proposal rejects it.
  Vector6d offset = Vector6d::Zero();
  offset[5] = MFromMm(2.0);
  in.views[3] =
      scene.View(mapping::testing::SyntheticScene::ViewPose(3, 7), 3, noise, true, offset);
  MapBuildSessionOptions options;
  options.grabs_per_view = 3;
  MapBuildSession session(scene.rig(), std::make_shared<markers::FpmDetector>(),
                          ContourOnlyDetector(scene.rig()), MapTarget{}, options);
  const MapBuildSessionResult r = session.Solve(in.views);
  ASSERT_EQ(r.status, MapBuildSessionStatus::kOk) << r.message;
  EXPECT_FALSE(r.build.views[3].accepted);
  EXPECT_FALSE(r.build.views[3].proposal.accept);
  const VerdictReason* rejected = FindReason(r.verdict, "map.rejected_views");
  ASSERT_NE(rejected, nullptr) << r.verdict.Report();
  EXPECT_EQ(rejected->value, 1.0);

  // The technician rejects view 0 as well (a note kept with it) and follows the rest.
  std::vector<mapping::ViewVerdict> verdicts(7);
  verdicts[0] = {mapping::ViewDecision::kReject, "marker 6 half covered by a cable"};
  const MapBuildSessionResult again = session.Rebuild(r, verdicts);
  ASSERT_EQ(again.status, MapBuildSessionStatus::kOk) << again.message;
  EXPECT_FALSE(again.build.views[0].accepted);
  EXPECT_EQ(again.build.views[0].verdict.note, "marker 6 half covered by a cable");
  EXPECT_FALSE(again.build.views[3].accepted);
  EXPECT_EQ(again.build.views.size(), 7u);  // rejected views stay with their reasons
  const VerdictReason* two = FindReason(again.verdict, "map.rejected_views");
  ASSERT_NE(two, nullptr);
  EXPECT_EQ(two->value, 2.0);
  EXPECT_NE(again.Report().find("marker 6 half covered by a cable"), std::string::npos);

  // Accepting the bad view moves the relations (the technician's word is final).
  verdicts.assign(7, {});
  verdicts[3] = {mapping::ViewDecision::kAccept, "looks fine to me"};
  const MapBuildSessionResult forced = session.Rebuild(r, verdicts);
  ASSERT_EQ(forced.status, MapBuildSessionStatus::kOk);
  EXPECT_TRUE(forced.build.views[3].accepted);
  const auto worst = [&](const MapBuildSessionResult& result) {
    double w = 0.0;
    for (const mapping::MarkerRelation& rel : result.build.view_mean) {
      w = std::max(
          w, MmFromM(Difference(scene.TrueMarkerFromObject(rel.marker.id), rel.marker_from_object)
                         .translation_m));
    }
    return w;
  };
  // 2 mm in one of 7 views moves the Eq. 52 mean by about 2 / 7 = 0.29 mm.
  EXPECT_GT(worst(forced), worst(r) + 0.15);

  // One decision per view.
  EXPECT_THROW(session.Rebuild(r, std::vector<mapping::ViewVerdict>(3)), BadInput);
}

TEST(MapBuildSessionSolve, SyntheticM2mWithAReferenceMarker) {
  mapping::testing::SyntheticScene scene({5, 6, 7, 8, 9}, 6);
  const mapping::testing::ObjectNoise noise;
  std::vector<mapping::ViewObservation> views;
  for (int j = 0; j < 5; ++j) {
    views.push_back(scene.View(mapping::testing::SyntheticScene::ViewPose(j, 5), 3, noise, false));
  }
  MapTarget target;
  target.kind = mapping::MapKind::kMarkerToMarker;
  target.reference_marker = Fpm(9);
  MapBuildSessionOptions options;
  options.grabs_per_view = 3;
  MapBuildSession session(scene.rig(), std::make_shared<markers::FpmDetector>(), nullptr, target,
                          options);
  const MapBuildSessionResult r = session.Solve(views);
  ASSERT_EQ(r.status, MapBuildSessionStatus::kOk) << r.message;
  ASSERT_EQ(r.build.map.relations.size(), 4u);
  for (const mapping::MarkerRelation& rel : r.build.map.relations) {
    const Pose truth = scene.TrueMarkerFromObject(rel.marker.id).WithFrames({}, {}) *
                       scene.TrueMarkerFromObject(9).WithFrames({}, {}).inverse();
    // Markers only (0.026 px): each relation to a few hundredths of a millimetre.
    EXPECT_LT(MmFromM(Difference(truth, rel.marker_from_object).translation_m), 0.05)
        << rel.marker.ToString();
  }
  for (const ViewEvidence& e : r.evidence) {
    EXPECT_TRUE(e.left.contours_px.empty());
    EXPECT_FALSE(e.score_left.has_value());
    EXPECT_EQ(e.markers_seen, 5);
  }
  EXPECT_TRUE(r.verdict.IsUsable()) << r.verdict.Report();
}

TEST(MapBuildSessionSolve, TooFewViewsIsABuildFailureNotAGuess) {
  mapping::testing::SyntheticScene scene;
  mapping::MapBuildInput in = scene.M2oInput(1, 3, {});
  MapBuildSessionOptions options;
  options.grabs_per_view = 3;
  MapBuildSession session(scene.rig(), std::make_shared<markers::FpmDetector>(),
                          ContourOnlyDetector(scene.rig()), MapTarget{}, options);
  const MapBuildSessionResult r = session.Solve(in.views);
  EXPECT_EQ(r.status, MapBuildSessionStatus::kBuildFailed);
  EXPECT_FALSE(r.IsUsable());
  EXPECT_EQ(r.verdict.level(), VerdictLevel::kNotGoodEnough);
  EXPECT_NE(FindReason(r.verdict, "map.build"), nullptr);
}

// ---------------------------------------------------------------------------------------------
// Bad input.

TEST(MapBuildSessionOptions, EveryBadOptionIsNamed) {
  MapBuildSessionOptions o;
  o.grabs_per_view = 0;
  o.settle_s = -1.0;
  o.plan.views = 1;
  o.plan.distance_mm = 300.0;  // outside the depth of field
  o.build.min_views_per_marker = 1;
  o.prior_grab_range_mm = 0.0;
  const std::vector<std::string> problems = o.Validate();
  const std::string all = [&] {
    std::string s;
    for (const std::string& p : problems) s += p + "\n";
    return s;
  }();
  for (const char* field : {"grabs_per_view", "settle_s", "plan.views", "plan.distance_mm",
                            "build.min_views_per_marker", "prior_grab_range_mm"}) {
    EXPECT_NE(all.find(field), std::string::npos) << field << "\n" << all;
  }
  const StereoRig rig = mapping::testing::ThesisRig();
  try {
    MapBuildSession session(rig, std::make_shared<markers::FpmDetector>(), ContourOnlyDetector(rig),
                            MapTarget{}, o);
    FAIL() << "expected BadInput";
  } catch (const BadInput& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("settle_s"), std::string::npos) << m;
    EXPECT_NE(m.find("plan.views"), std::string::npos) << m;
  }
  EXPECT_TRUE(MapBuildSessionOptions{}.Validate().empty());
}

TEST(MapBuildSessionOptions, TargetsThatCannotBeBuiltAreBadInput) {
  const StereoRig rig = mapping::testing::ThesisRig();
  const auto fpm = std::make_shared<markers::FpmDetector>();
  // M2O without an object detector.
  EXPECT_THROW(MapBuildSession(rig, fpm, nullptr, MapTarget{}), BadInput);
  // M2M without a reference marker or virtual frame, and with both.
  MapTarget m2m;
  m2m.kind = mapping::MapKind::kMarkerToMarker;
  EXPECT_THROW(MapBuildSession(rig, fpm, nullptr, m2m), BadInput);
  m2m.reference_marker = Fpm(5);
  m2m.virtual_frame_markers = {Fpm(6), Fpm(7)};
  EXPECT_THROW(MapBuildSession(rig, fpm, nullptr, m2m), BadInput);
  // A map marker of another type than the detector reads.
  MapTarget other;
  other.markers = {MarkerKey{markers::MarkerType::kAprilTag, 3}};
  EXPECT_THROW(MapBuildSession(rig, fpm, ContourOnlyDetector(rig), other), BadInput);
  // No marker detector.
  EXPECT_THROW(MapBuildSession(rig, nullptr, ContourOnlyDetector(rig), MapTarget{}), BadInput);
}

TEST(MapViewPlan, InvalidOptionsAreAPlanFailureNamingTheField) {
  MapPlanInput input;
  input.rig = mapping::testing::ThesisRig();
  MapViewPlanOptions o;
  o.max_tilt_deg = 95.0;
  const MapViewPlan plan = PlanMapViews(input, o);
  EXPECT_FALSE(plan.ok);
  EXPECT_NE(plan.message.find("max_tilt_deg"), std::string::npos) << plan.message;
}

// ---------------------------------------------------------------------------------------------
// The simulated demo workstation.

constexpr int kWidth = 640;  // a quarter of the sensor's side, field of view kept
constexpr int kHeight = 512;

sim::Scenario DemoMapScenario() {
  sim::Scenario s = sim::DefaultScenario();
  sim::SetResolution(s, kWidth, kHeight);
  s.seed = 5;
  // resources/demo/scenario.json: FPM markers 5-8 (60 mm) around the part; printed exactly so
  // that the marker frame is the plane's (the truth below).
  const double mx[4] = {-120.0, 120.0, 120.0, -120.0};
  const double my[4] = {-90.0, -90.0, 90.0, 90.0};
  s.workstation.patterns.clear();
  for (int i = 0; i < 4; ++i) {
    sim::PatternPlacement m;
    m.kind = sim::PatternKind::kFpm;
    m.marker_id = 5 + i;
    m.name = "marker_" + std::to_string(m.marker_id);
    m.marker_size_mm = 60.0;
    m.marker_tolerance_mm = 0.0;
    Vector6d v;
    v << mx[i], my[i], 1.0, 0.0, 0.0, 15.0 * i;
    m.world_from_plane = Pose::FromXyzMmEulerDeg(v);
    s.workstation.patterns.push_back(m);
  }
  return s;
}

markers::FpmDetectorOptions SmallFpm() {
  markers::FpmDetectorOptions o;
  o.min_submarker_diameter_px = 40.0 * kWidth / 2560.0;  // the discs shrink with the image
  return o;
}

// The robot with the camera pair, started where the left camera looks down at the part from the
// scenario's view pose; the true rig and hand-eye stand for finished calibrations.
struct Cell {
  sim::Scenario scenario = DemoMapScenario();
  std::unique_ptr<sim::SimulatedRobot> robot;
  std::unique_ptr<sim::SimulatedCameraPair> cameras;
  StereoRig rig;
  Pose flange_from_camera;
  robot::Ur10Kinematics kinematics;
  std::map<int, Pose> world_from_marker;
  Pose world_from_object;
  Pose world_from_base;

  explicit Cell(bool perfect_robot = false) {
    flange_from_camera = scenario.rig.flange_from_camera.WithFrames({}, {});
    world_from_base = scenario.world_from_base.WithFrames({}, {});
    const Pose base_from_flange = world_from_base.inverse() *
                                  scenario.world_from_camera_view.WithFrames({}, {}) *
                                  flange_from_camera.inverse();
    const auto ik = kinematics.Solve(base_from_flange.WithFrames(Frame::Base(), Frame::Flange()));
    EXPECT_FALSE(ik.solutions.empty());
    robot::JointVector start = ik.solutions.front().joints;
    for (const auto& s : ik.solutions) {
      if (s.shoulder == robot::ShoulderBranch::kPlus && s.elbow == robot::ElbowBranch::kPlus &&
          s.wrist == robot::WristBranch::kPlus) {
        start = s.joints;
      }
    }
    sim::RobotErrorOptions errors = scenario.robot;
    errors.perfect = perfect_robot;
    robot = std::make_unique<sim::SimulatedRobot>(errors, scenario.seed, start);
    sim::SimulatedRobot* r = robot.get();
    const Pose wb = world_from_base, x = flange_from_camera;
    cameras = std::make_unique<sim::SimulatedCameraPair>(
        scenario, [=] { return wb * r->TrueBaseFromFlange().WithFrames({}, {}) * x; });
    cameras->Open();
    const sim::GroundTruth truth = cameras->Truth();
    rig = StereoRig(truth.left, truth.right, truth.right_from_left);
    for (const sim::PlaneTruth& p : truth.planes) {
      if (p.name.rfind("marker_", 0) == 0) {
        world_from_marker[std::stoi(p.name.substr(7))] = p.world_from_plane.WithFrames({}, {});
      }
    }
    world_from_object = truth.parts.at(0).world_from_object.WithFrames({}, {});
  }

  MapRobotSetup Setup() {
    MapRobotSetup setup;
    setup.flange_from_camera = flange_from_camera;
    setup.kinematics = kinematics;
    sim::SimulatedRobot* r = robot.get();
    setup.wait = [r](double s) { r->AdvanceClock(s); };
    return setup;
  }

  Pose TrueMarkerFromObject(int id) const {
    return world_from_marker.at(id).inverse() * world_from_object;
  }
  Pose TrueCameraFromWorld() const {
    return (world_from_base * robot->TrueBaseFromFlange().WithFrames({}, {}) * flange_from_camera)
        .inverse();
  }
};

// Live options for the small renders: few views and grabs, tilts the small shape model covers.
MapBuildSessionOptions SmallLiveOptions() {
  MapBuildSessionOptions o;
  o.plan.views = 3;
  o.plan.max_tilt_deg = 12.0;
  o.plan.min_separation_deg = 4.0;
  o.plan.candidates = 120;
  o.grabs_per_view = 2;
  o.build.min_grabs = 2;
  o.build.marker_sigma_px = 0.1;  // FPM sub-pixel noise at a quarter of the sensor's side
  o.settle_s = 1.0;
  return o;
}

// The demo part's shape models for the small images: the camera within 25° of the part's +z.
struct DemoDetector {
  std::shared_ptr<const detection::ObjectDetector> detector;
};
const DemoDetector& SharedDemoDetector(const StereoRig& rig) {
  static const DemoDetector shared = [&] {
    cad::CadModel cad = DemoCad();
    detection::ShapeModelOptions options;
    options.range = detection::DemoPartPoseRange();
    options.range.latitude_min_deg = 65.0;
    options.pyramid_levels = 3;
    const detection::ShapeModel left =
        detection::CreateShapeModel(cad.mesh, cad.fingerprint, rig.left(), options);
    const detection::ShapeModel right =
        detection::CreateShapeModel(cad.mesh, cad.fingerprint, rig.right(), options);
    std::printf("[ info ] demo part shape models at %d x %d: %zu views, %.1f s + %.1f s\n", kWidth,
                kHeight, left.views.size(), left.build_seconds, right.build_seconds);
    return DemoDetector{
        std::make_shared<detection::ObjectDetector>(std::move(cad), left, right, rig)};
  }();
  return shared;
}

// The planner's input from the truth at the start pose (what the start detections give).
MapPlanInput TruthPlanInput(const Cell& cell) {
  const markers::FpmDetector fpm(SmallFpm());
  MapPlanInput in;
  in.base_from_flange_start = cell.robot->BaseFromFlange();
  in.joints_start = cell.robot->Joints();
  in.flange_from_camera = cell.flange_from_camera;
  const Pose camera_from_world = cell.TrueCameraFromWorld();
  in.camera_from_object_start = camera_from_world * cell.world_from_object;
  for (const auto& [id, world_from_marker] : cell.world_from_marker) {
    markers::MarkerPose3d m;
    m.id = id;
    m.camera_from_marker = camera_from_world * world_from_marker;
    in.markers_start.push_back(m);
    in.layouts.push_back(fpm.Layout(id));
  }
  in.rig = cell.rig;
  in.kinematics = cell.kinematics;
  const cad::Mesh mesh = cad::MakeDemoPart(cad::DemoCadPartOptions());
  for (int c = 0; c < 8; ++c) {
    in.object_points_m.emplace_back(c & 1 ? mesh.BoundsMax().x() : mesh.BoundsMin().x(),
                                    c & 2 ? mesh.BoundsMax().y() : mesh.BoundsMin().y(),
                                    c & 4 ? mesh.BoundsMax().z() : mesh.BoundsMin().z());
  }
  return in;
}

bool InsideBoth(const StereoRig& rig, const Eigen::Vector3d& p_left, double margin) {
  const auto l = rig.left().Project(p_left);
  const auto r = rig.right().Project(rig.right_from_left().WithFrames({}, {}) * p_left);
  const auto in = [&](const CameraModel& c, const std::optional<Eigen::Vector2d>& px) {
    return px && px->x() >= margin && px->y() >= margin && px->x() <= c.width() - 1 - margin &&
           px->y() <= c.height() - 1 - margin;
  };
  return in(rig.left(), l) && in(rig.right(), r);
}

TEST(MapViewPlan, PlannedViewsAreReachableShowTheMarkersAndAreSpread) {
  Cell cell(true);
  const MapPlanInput in = TruthPlanInput(cell);
  MapViewPlanOptions options;  // the defaults: 10 views, tilts up to 25°
  const MapViewPlan plan = PlanMapViews(in, options);
  ASSERT_TRUE(plan.ok) << plan.message;
  ASSERT_EQ(plan.views.size(), 10u);
  std::printf("[ info ] %s\n", plan.message.c_str());
  const markers::FpmDetector fpm(SmallFpm());
  const Pose base_from_object = cell.world_from_base.inverse() * cell.world_from_object;
  std::vector<Eigen::Vector3d> directions;
  for (std::size_t j = 0; j < plan.views.size(); ++j) {
    const PlannedMapView& v = plan.views[j];
    // Reachable on the start's wrist branch.
    const robot::NearestIkResult ik =
        cell.kinematics.NearestSolution(v.base_from_flange, cell.robot->Joints());
    ASSERT_EQ(ik.status, robot::IkStatus::kSolved) << j;
    EXPECT_EQ(std::sin(ik.solution.joints[4]) >= 0.0, std::sin(cell.robot->Joints()[4]) >= 0.0);
    // The planned camera pose really puts the object (every bounding-box corner) and at least
    // three markers (centre and every sub-marker) inside both images, inside the depth of field.
    const Pose base_from_camera = v.base_from_flange.WithFrames({}, {}) * cell.flange_from_camera;
    const Pose camera_from_object = base_from_camera.inverse() * base_from_object;
    EXPECT_TRUE(camera_from_object.IsApprox(v.camera_from_object.WithFrames({}, {}), 1e-9, 1e-9));
    for (const Eigen::Vector3d& p : in.object_points_m) {
      const Eigen::Vector3d q = camera_from_object * p;
      EXPECT_TRUE(InsideBoth(cell.rig, q, options.image_margin_px)) << j;
      EXPECT_GE(MmFromM(q.z()), options.min_depth_mm);
      EXPECT_LE(MmFromM(q.z()), options.max_depth_mm);
    }
    int markers = 0;
    for (const auto& [id, world_from_marker] : cell.world_from_marker) {
      const Pose camera_from_marker =
          base_from_camera.inverse() * cell.world_from_base.inverse() * world_from_marker;
      bool inside = InsideBoth(cell.rig, camera_from_marker.translation(), options.image_margin_px);
      for (const markers::LayoutPoint& p : fpm.Layout(id).points) {
        inside = inside && InsideBoth(cell.rig,
                                      camera_from_marker *
                                          Eigen::Vector3d(p.position_m.x(), p.position_m.y(), 0.0),
                                      options.image_margin_px);
      }
      markers += inside ? 1 : 0;
    }
    EXPECT_GE(markers, options.min_markers_in_view) << j;
    EXPECT_EQ(markers, v.markers_expected) << j;
    EXPECT_LE(v.tilt_deg, options.max_tilt_deg + 1e-9);
    directions.push_back(
        (base_from_camera.translation() - base_from_object.translation()).normalized());
  }
  for (std::size_t a = 0; a < directions.size(); ++a) {
    for (std::size_t b = a + 1; b < directions.size(); ++b) {
      const double angle = std::acos(std::clamp(directions[a].dot(directions[b]), -1.0, 1.0));
      EXPECT_GE(DegFromRad(angle), options.min_separation_deg - 1e-6) << a << " " << b;
    }
  }
  // Deterministic for a seed; another seed places them elsewhere.
  const MapViewPlan again = PlanMapViews(in, options);
  ASSERT_TRUE(again.ok);
  for (std::size_t j = 0; j < plan.views.size(); ++j) {
    EXPECT_TRUE(again.views[j].base_from_flange.IsApprox(plan.views[j].base_from_flange));
  }
  options.seed = 2;
  const MapViewPlan other = PlanMapViews(in, options);
  ASSERT_TRUE(other.ok);
  EXPECT_FALSE(
      other.views.back().base_from_flange.IsApprox(plan.views.back().base_from_flange, 1e-6, 1e-6));

  // Five markers in view cannot be had with four: no plan, and why.
  options.min_markers_in_view = 5;
  const MapViewPlan none = PlanMapViews(in, options);
  EXPECT_FALSE(none.ok);
  EXPECT_TRUE(none.views.empty());
  EXPECT_NE(none.message.find("markers"), std::string::npos) << none.message;
  ASSERT_FALSE(none.rejected_candidates.empty());
  EXPECT_LE(none.rejected_candidates.size(), 20u);
  EXPECT_NE(none.rejected_candidates.front().find("markers inside both images (need 5)"),
            std::string::npos)
      << none.rejected_candidates.front();
}

// The relations' error against the scene's truth: largest over the markers, mm.
double WorstRelationErrorMm(const Cell& cell, const std::vector<mapping::MarkerRelation>& rels,
                            std::optional<int> reference = std::nullopt) {
  double worst = 0.0;
  for (const mapping::MarkerRelation& rel : rels) {
    const Pose truth = reference ? cell.world_from_marker.at(rel.marker.id).inverse() *
                                       cell.world_from_marker.at(*reference)
                                 : cell.TrueMarkerFromObject(rel.marker.id);
    worst = std::max(worst, MmFromM(Difference(truth, rel.marker_from_object).translation_m));
  }
  return worst;
}

TEST(MapBuildSessionLive, M2oMapOnTheSimulatorMatchesTheTruth) {
  Cell cell;
  const DemoDetector& demo = SharedDemoDetector(cell.rig);
  MapBuildSessionOptions options = SmallLiveOptions();
  options.keep_images = true;
  MapBuildSession session(cell.rig, std::make_shared<markers::FpmDetector>(SmallFpm()),
                          demo.detector, MapTarget{}, options);
  RecordingProgress progress;
  const MapBuildSessionResult r =
      session.RunLive(*cell.robot, *cell.cameras, cell.Setup(), {}, progress);
  ASSERT_EQ(r.status, MapBuildSessionStatus::kOk) << r.message << "\n" << r.Report();
  std::printf("[ info ] live M2O: %.1f s; %s\n", r.seconds, r.message.c_str());
  ASSERT_EQ(r.plan.views.size(), 3u);
  ASSERT_EQ(r.input.views.size(), 3u);
  ASSERT_EQ(r.evidence.size(), 3u);
  EXPECT_EQ(progress.last_fraction(), 1.0);
  EXPECT_GE(progress.report_count(), 3 * 2);
  for (std::size_t j = 0; j < r.evidence.size(); ++j) {
    const ViewEvidence& e = r.evidence[j];
    EXPECT_EQ(r.input.views[j].grabs.size(), 2u);
    EXPECT_GE(e.markers_seen, 3) << j;
    ASSERT_TRUE(e.score_left.has_value()) << j;
    EXPECT_GT(*e.score_left, 0.7);
    EXPECT_FALSE(e.left.contours_px.empty());
    EXPECT_EQ(e.images.left.width, kWidth);
    ASSERT_TRUE(e.base_from_flange.has_value());
  }
  const double eq52 = WorstRelationErrorMm(cell, r.build.view_mean);
  const double map = WorstRelationErrorMm(cell, r.build.map.relations);
  std::printf("[ info ] live M2O relations vs truth: Eq. 52 %.3f mm, map (%s) %.3f mm\n", eq52,
              mapping::ToString(r.build.map.method), map);
  std::printf("%s\n", r.Report().c_str());
  // At a quarter of the sensor's side the ECT object pose is good to about 0.3 mm (depth) per
  // view; three views: the relations within 1 mm of the truth.
  EXPECT_LT(eq52, 1.0);
  EXPECT_LT(map, 1.0);
  EXPECT_TRUE(r.verdict.IsUsable()) << r.verdict.Report();
}

TEST(MapBuildSessionLive, M2mMapOnTheSimulatorMatchesTheTruth) {
  Cell cell;
  MapTarget target;
  target.kind = mapping::MapKind::kMarkerToMarker;
  target.reference_marker = Fpm(5);
  MapBuildSession session(cell.rig, std::make_shared<markers::FpmDetector>(SmallFpm()), nullptr,
                          target, SmallLiveOptions());
  const MapBuildSessionResult r = session.RunLive(*cell.robot, *cell.cameras, cell.Setup());
  ASSERT_EQ(r.status, MapBuildSessionStatus::kOk) << r.message << "\n" << r.Report();
  ASSERT_EQ(r.build.map.relations.size(), 3u);
  const double error = WorstRelationErrorMm(cell, r.build.map.relations, 5);
  std::printf("[ info ] live M2M relations vs truth: %.3f mm (%.1f s)\n", error, r.seconds);
  // Markers only, 0.1 px at 640 x 512 over a 240 mm lever: well inside 0.3 mm.
  EXPECT_LT(error, 0.3);
  EXPECT_TRUE(r.verdict.IsUsable()) << r.verdict.Report();
}

// Cancels the token (or breaks the camera) when the session reports a given stage.
class TriggerProgress final : public ProgressSink {
 public:
  TriggerProgress(std::string stage, std::function<void()> action)
      : stage_(std::move(stage)), action_(std::move(action)) {}
  void Report(double, std::string_view stage) override {
    if (!fired_ && stage.find(stage_) != std::string_view::npos) {
      fired_ = true;
      action_();
    }
  }
  bool fired() const { return fired_; }

 private:
  std::string stage_;
  std::function<void()> action_;
  bool fired_ = false;
};

MapTarget M2mTarget() {
  MapTarget target;
  target.kind = mapping::MapKind::kMarkerToMarker;
  target.reference_marker = Fpm(5);
  return target;
}

TEST(MapBuildSessionLive, CancelledMidRunStopsTheRobotAndGivesNoMap) {
  Cell cell;
  MapBuildSession session(cell.rig, std::make_shared<markers::FpmDetector>(SmallFpm()), nullptr,
                          M2mTarget(), SmallLiveOptions());
  CancellationToken cancel;
  TriggerProgress progress("view 2: grab 1", [&] { cancel.Cancel(); });
  const MapBuildSessionResult r =
      session.RunLive(*cell.robot, *cell.cameras, cell.Setup(), cancel, progress);
  EXPECT_TRUE(progress.fired());
  EXPECT_EQ(r.status, MapBuildSessionStatus::kCancelled) << r.message;
  EXPECT_EQ(cell.robot->State(), robot::RobotState::kStopped);
  EXPECT_FALSE(r.IsUsable());
  EXPECT_TRUE(r.build.map.relations.empty());
  EXPECT_TRUE(r.input.views.empty());
  EXPECT_NE(r.message.find("stopped"), std::string::npos) << r.message;
  // Cancelled before it started: nothing grabbed, the robot stopped.
  Cell fresh;
  CancellationToken early;
  early.Cancel();
  const MapBuildSessionResult none =
      session.RunLive(*fresh.robot, *fresh.cameras, fresh.Setup(), early);
  EXPECT_EQ(none.status, MapBuildSessionStatus::kCancelled);
  EXPECT_EQ(fresh.robot->State(), robot::RobotState::kStopped);
}

TEST(MapBuildSessionLive, ALostCameraStopsTheRobotAndGivesNoMap) {
  Cell cell;
  MapBuildSession session(cell.rig, std::make_shared<markers::FpmDetector>(SmallFpm()), nullptr,
                          M2mTarget(), SmallLiveOptions());
  sim::SimulatedCameraPair* cameras = cell.cameras.get();
  TriggerProgress progress("view 2: grab 2", [&] { cameras->InjectFailure("cable unplugged"); });
  const MapBuildSessionResult r =
      session.RunLive(*cell.robot, *cell.cameras, cell.Setup(), {}, progress);
  EXPECT_TRUE(progress.fired());
  EXPECT_EQ(r.status, MapBuildSessionStatus::kCameraFailed) << r.message;
  EXPECT_NE(r.message.find("cable unplugged"), std::string::npos) << r.message;
  EXPECT_EQ(cell.robot->State(), robot::RobotState::kStopped);
  EXPECT_TRUE(r.build.map.relations.empty());
}

TEST(MapBuildSessionLive, NothingAtTheStartPoseIsAStatusWithAdvice) {
  Cell cell;
  MapTarget target = M2mTarget();
  target.reference_marker = Fpm(20);  // not on the table
  MapBuildSession session(cell.rig, std::make_shared<markers::FpmDetector>(SmallFpm()), nullptr,
                          target, SmallLiveOptions());
  const MapBuildSessionResult r = session.RunLive(*cell.robot, *cell.cameras, cell.Setup());
  EXPECT_EQ(r.status, MapBuildSessionStatus::kNothingAtStart);
  EXPECT_NE(r.message.find("Move the robot"), std::string::npos) << r.message;
  EXPECT_EQ(cell.robot->moves_executed(), 0);
}

TEST(MapBuildSessionLive, CamerasOfAnotherSizeAreBadInput) {
  Cell cell;
  const StereoRig big = mapping::testing::ThesisRig();  // 2560 x 2048
  MapBuildSession session(big, std::make_shared<markers::FpmDetector>(SmallFpm()), nullptr,
                          M2mTarget(), SmallLiveOptions());
  EXPECT_THROW(session.RunLive(*cell.robot, *cell.cameras, cell.Setup()), BadInput);
}

// ---------------------------------------------------------------------------------------------
// A rendered map capture.

class MapCaptureTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("waymark_map_capture_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(MapCaptureTest, RenderedMapCaptureBuildsTheM2mMap) {
  SimCaptureOptions capture;
  capture.kind = calibration::CaptureKind::kMap;
  capture.views = 3;
  capture.map_grabs = 2;
  capture.map_plan = SmallLiveOptions().plan;
  const SimCaptureResult rendered = RenderSimCapture(DemoMapScenario(), dir_, capture);
  ASSERT_EQ(rendered.manifest.views.size(), 3u);
  const calibration::CaptureManifest manifest = calibration::LoadCaptureManifest(dir_);
  ASSERT_EQ(manifest.kind, calibration::CaptureKind::kMap);
  ASSERT_EQ(manifest.views.size(), 3u);
  for (const calibration::CaptureView& v : manifest.views) {
    EXPECT_EQ(v.pairs.size(), 2u);
    EXPECT_TRUE(v.base_from_flange.has_value());
  }
  Cell cell;  // the rig and the truth of the same scenario
  MapBuildSession session(cell.rig, std::make_shared<markers::FpmDetector>(SmallFpm()), nullptr,
                          M2mTarget(), SmallLiveOptions());
  const MapBuildSessionResult r = session.RunCapture(dir_);
  ASSERT_EQ(r.status, MapBuildSessionStatus::kOk) << r.message;
  EXPECT_EQ(r.evidence[0].left_file.filename(), manifest.views[0].pairs[0].left);
  EXPECT_LT(WorstRelationErrorMm(cell, r.build.map.relations, 5), 0.3);

  // A stereo capture is not a map capture.
  calibration::CaptureManifest stereo = manifest;
  stereo.kind = calibration::CaptureKind::kStereo;
  calibration::SaveCaptureManifest(dir_, stereo);
  EXPECT_THROW(session.RunCapture(dir_), BadInput);
}

}  // namespace
}  // namespace waymark::workflows
