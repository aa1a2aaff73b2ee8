// SPDX-License-Identifier: GPL-3.0-or-later
// PickJob, PlaceJob and PickPlaceJob on the simulated two-station cell with the projected-marker
// observer (no rendering): the true TCP error at the grip from the simulated gripper, the job log
// in the store, every fault ending with the robot stopped and the record failed with its reason,
// cancellation, and bad options. The chain the jobs command through is the cell's true rig, hand-
// eye and maps (labelled truth): the calibration's and the map's own errors are not under test
// here, the job is.

#include "engine/workflows/job_session.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/store/sqlite_store.h"
#include "engine/workflows/sim_job_cell.h"

namespace waymark::workflows {
namespace {

// FPM point noise at full size (docs/results/marker_experiments.md: 0.026 px at 450 mm).
constexpr double kSigmaPx = 0.03;

// Support points whose PBVS reached its offset (a failed one is in the list too).
int Reached(const servoing::ApproachResult& a) {
  int n = 0;
  for (const servoing::SupportPoint& sp : a.support_points) n += sp.servo.reached() ? 1 : 0;
  return n;
}

class JobTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("waymark_job_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    store_ = store::OpenSqliteStore(dir_ / "waymark.db");
  }
  void TearDown() override {
    store_.reset();
    std::filesystem::remove_all(dir_);
  }

  void MakeCell(bool perfect_robot, std::uint64_t seed = 1) {
    SimJobCellOptions o;
    o.perfect_robot = perfect_robot;
    o.seed = seed;
    cell_ = std::make_unique<SimJobCell>(sim::DefaultScenario(), o);
  }

  JobDevices Devices() {
    JobDevices d;
    d.robot = &cell_->robot();
    d.gripper = &cell_->gripper();
    d.flange_from_camera = cell_->TrueFlangeFromCamera();
    d.flange_from_tool = cell_->flange_from_tool();
    d.wait = cell_->Wait();
    d.store = store_.get();
    return d;
  }

  static JobOptions Options() {
    JobOptions o;
    // The thesis's extrapolation: its noise amplification is known in closed form (below).
    o.approach.extrapolation.method = servoing::ExtrapolationMethod::kThesisLinear;
    return o;
  }

  std::unique_ptr<ProjectedMarkerObserver> Observer(JobStation station, std::uint64_t seed = 1) {
    ProjectedObserverOptions o;
    o.sigma_px = kSigmaPx;
    o.seed = seed;
    return cell_->ProjectedObserver(station, cell_->TrueMap(station), cell_->TrueRig(), o);
  }

  JobStationSetup Station(JobStation station, servoing::ObjectObserver& observer) {
    JobStationSetup s;
    s.workstation = cell_->Station(station).name;
    s.observer = &observer;
    s.object_from_grasp = cell_->Station(station).map_frame_from_grasp;
    return s;
  }

  // The store's log of `job` agrees with the phase: status, reason, consecutive steps.
  void ExpectLogged(const JobPhase& phase, store::JobStatus status, const std::string& reason) {
    ASSERT_TRUE(phase.job.IsValid());
    const auto job = store_->Job(phase.job);
    ASSERT_TRUE(job.has_value());
    EXPECT_EQ(job->status, status) << job->message;
    EXPECT_TRUE(job->finished.has_value());
    EXPECT_NE(job->message.find(reason), std::string::npos) << job->message;
    const std::vector<store::JobStepRecord> steps = store_->JobSteps(phase.job);
    EXPECT_EQ(static_cast<int>(steps.size()), phase.steps_logged);
    for (std::size_t i = 0; i < steps.size(); ++i) {
      EXPECT_EQ(steps[i].step_index, static_cast<int>(i));
    }
    // One step per support point reached, plus the final move when it was made.
    const int expected = Reached(phase.approach) + (phase.approach.final_command ? 1 : 0);
    EXPECT_EQ(phase.steps_logged, expected);
  }

  void ExpectRobotStopped() {
    const robot::RobotState s = cell_->true_robot().State();
    EXPECT_TRUE(s == robot::RobotState::kStopped || s == robot::RobotState::kError)
        << robot::ToString(s);
  }

  std::filesystem::path dir_;
  std::unique_ptr<store::Store> store_;
  std::unique_ptr<SimJobCell> cell_;
};

// The largest 1-sigma translation of the support points' object poses (the sightings' own
// covariance, from the pixel noise), m.
double LargestSigmaM(const servoing::ApproachResult& a) {
  double worst = 0.0;
  for (const servoing::SupportPoint& sp : a.support_points) {
    const Eigen::Vector3d var = sp.covariance.diagonal().tail<3>();
    worst = std::max(worst, std::sqrt(var.maxCoeff()));
  }
  return worst;
}

// Eq. 93–95's intercept at x = 0 has the standard error sigma * sqrt(1/n + mean^2 / Sxx).
double InterceptAmplification(const servoing::ApproachOptions& o) {
  const int n = o.support_points;
  std::vector<double> x(n);
  double mean = 0.0;
  for (int i = 0; i < n; ++i) {
    x[i] = o.start_offset_mm + (o.end_offset_mm - o.start_offset_mm) * i / std::max(1, n - 1);
    mean += x[i] / n;
  }
  double sxx = 0.0;
  for (const double xi : x) sxx += (xi - mean) * (xi - mean);
  return std::sqrt(1.0 / n + mean * mean / sxx);
}

TEST_F(JobTest, PickReachesTheObjectWithinTheNoiseOnAPerfectRobot) {
  MakeCell(/*perfect_robot=*/true);
  auto observer = Observer(JobStation::kPick);
  PickJob job(Devices(), Options());
  const JobResult result = job.Run(Station(JobStation::kPick, *observer));
  ASSERT_TRUE(result.succeeded()) << result.Report();
  ASSERT_EQ(result.phases.size(), 1u);
  const JobPhase& pick = result.phases.front();
  EXPECT_EQ(static_cast<int>(pick.approach.support_points.size()),
            Options().approach.support_points);
  EXPECT_TRUE(pick.gripper_holding);
  EXPECT_TRUE(pick.retreated);
  EXPECT_EQ(cell_->gripper().State(), robot::GripperState::kHolding);

  const auto& events = cell_->sim_gripper().events();
  ASSERT_EQ(events.size(), 1u);
  ASSERT_TRUE(events[0].grasp_from_tool.has_value());
  // The object's position noise at a support point, carried to offset 0 by the line fit, 3
  // sigma per axis and over the three axes; the perfect robot adds nothing.
  const double sigma_m = LargestSigmaM(pick.approach);
  const double tol_mm =
      3.0 * std::sqrt(3.0) * MmFromM(sigma_m) * InterceptAmplification(Options().approach);
  std::printf(
      "perfect robot: TCP error at pick %.4f mm %.4f deg (tolerance %.4f mm from "
      "sigma %.4f mm)\n",
      events[0].error_mm, events[0].error_deg, tol_mm, MmFromM(sigma_m));
  EXPECT_GT(sigma_m, 0.0);
  EXPECT_LT(events[0].error_mm, tol_mm);
  ExpectLogged(pick, store::JobStatus::kSucceeded, "done");
  EXPECT_EQ(cell_->true_robot().State(), robot::RobotState::kIdle);
}

TEST_F(JobTest, PickPlaceThroughARedockingPlacesWithinTheThesisTolerance) {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    MakeCell(/*perfect_robot=*/false, seed);
    auto pick_observer = Observer(JobStation::kPick, seed);
    std::unique_ptr<ProjectedMarkerObserver> place_observer;
    const Pose base_at_pick = cell_->TrueWorldFromBase();
    PickPlaceJob job(Devices(), Options());
    const JobResult result = job.Run(
        Station(JobStation::kPick, *pick_observer), [&] { cell_->DockAt(JobStation::kPlace); },
        [&] {
          place_observer = Observer(JobStation::kPlace, seed + 100);
          return Station(JobStation::kPlace, *place_observer);
        });
    ASSERT_TRUE(result.succeeded()) << result.Report();
    ASSERT_EQ(result.phases.size(), 2u);
    const auto& events = cell_->sim_gripper().events();
    ASSERT_EQ(events.size(), 2u);
    EXPECT_EQ(events[0].kind, sim::GripperEvent::Kind::kClose);
    EXPECT_TRUE(events[0].holding_after);
    EXPECT_EQ(events[1].kind, sim::GripperEvent::Kind::kOpen);
    EXPECT_EQ(events[1].target, "place station");
    const Eigen::Vector3d pick_xyz = events[0].grasp_from_tool->translation() * kMmPerM;
    const Eigen::Vector3d place_xyz = events[1].grasp_from_tool->translation() * kMmPerM;
    std::printf(
        "seed %d default robot: true TCP error at pick %.3f mm %.3f deg (x %.3f y %.3f "
        "z %.3f), at place %.3f mm %.3f deg (x %.3f y %.3f z %.3f); redocked %.1f mm\n",
        static_cast<int>(seed), events[0].error_mm, events[0].error_deg, pick_xyz.x(), pick_xyz.y(),
        pick_xyz.z(), events[1].error_mm, events[1].error_deg, place_xyz.x(), place_xyz.y(),
        place_xyz.z(),
        MmFromM((base_at_pick.inverse() * cell_->TrueWorldFromBase()).translation().norm()));
    // Thesis 5.10: the gripper allows ±0.5 mm along the part's x axis at the pick, the dowel
    // pins ±0.3 mm in x and y at the place. The default robot's uncorrected kinematic error over
    // the last 200 mm (≈ ±1 mm over the workspace) is what the extrapolation has to remove.
    EXPECT_LT(std::abs(pick_xyz.x()), 0.5);
    EXPECT_LT(std::abs(place_xyz.x()), 0.3);
    EXPECT_LT(std::abs(place_xyz.y()), 0.3);
    ExpectLogged(result.phases[0], store::JobStatus::kSucceeded, "done");
    ExpectLogged(result.phases[1], store::JobStatus::kSucceeded, "done");
    EXPECT_EQ(store_->Job(result.phases[0].job)->kind, "pick");
    EXPECT_EQ(store_->Job(result.phases[1].job)->kind, "place");
  }
}

TEST_F(JobTest, CameraLostMidJobStopsTheRobotAndFailsTheRecord) {
  MakeCell(true);
  auto observer = Observer(JobStation::kPick);
  observer->InjectFailure("cable unplugged", 12);
  PickJob job(Devices(), Options());
  const JobResult result = job.Run(Station(JobStation::kPick, *observer));
  EXPECT_EQ(result.status, JobStatus::kCameraLost) << result.Report();
  EXPECT_TRUE(result.robot_stopped);
  ExpectRobotStopped();
  ASSERT_EQ(result.phases.size(), 1u);
  EXPECT_GT(Reached(result.phases[0].approach), 0);
  EXPECT_LT(Reached(result.phases[0].approach), Options().approach.support_points);
  ExpectLogged(result.phases[0], store::JobStatus::kFailed, "camera");
  EXPECT_TRUE(cell_->sim_gripper().events().empty());
  EXPECT_FALSE(result.verdict.IsUsable());
}

TEST_F(JobTest, RobotLinkLostMidJobFailsTheRecordWithTheReason) {
  MakeCell(true);
  auto observer = Observer(JobStation::kPick);
  cell_->faulty_robot().InjectFault(sim::RobotFault::kLinkLost, 5, "network cable");
  PickJob job(Devices(), Options());
  const JobResult result = job.Run(Station(JobStation::kPick, *observer));
  EXPECT_EQ(result.status, JobStatus::kRobotLinkLost) << result.Report();
  ExpectRobotStopped();
  ExpectLogged(result.phases[0], store::JobStatus::kFailed, "link");
  EXPECT_NE(result.message.find("network cable"), std::string::npos) << result.message;
}

TEST_F(JobTest, ProtectiveStopMidJobEndsTheJob) {
  MakeCell(true);
  auto observer = Observer(JobStation::kPick);
  cell_->faulty_robot().InjectFault(sim::RobotFault::kProtectiveStop, 8, "collision detected");
  PickJob job(Devices(), Options());
  const JobResult result = job.Run(Station(JobStation::kPick, *observer));
  EXPECT_EQ(result.status, JobStatus::kProtectiveStop) << result.Report();
  ExpectRobotStopped();
  EXPECT_EQ(cell_->robot().State(), robot::RobotState::kError);
  ExpectLogged(result.phases[0], store::JobStatus::kFailed, "protective stop");
}

TEST_F(JobTest, TooFewMarkersEndsTheJobBeforeAnyGuess) {
  MakeCell(true);
  auto observer = Observer(JobStation::kPick);
  observer->HideAllBut({{cell_->marker_type(), 99}});  // none of the map's markers in view
  PickJob job(Devices(), Options());
  const JobResult result = job.Run(Station(JobStation::kPick, *observer));
  EXPECT_EQ(result.status, JobStatus::kTooFewMarkers) << result.Report();
  ExpectRobotStopped();
  ExpectLogged(result.phases[0], store::JobStatus::kFailed, "marker");
  EXPECT_EQ(Reached(result.phases[0].approach), 0);
}

// Cancels once the job's progress passes a fraction.
class CancelAt final : public ProgressSink {
 public:
  CancelAt(CancellationToken token, double at) : token_(std::move(token)), at_(at) {}
  void Report(double fraction, std::string_view) override {
    if (fraction >= at_) token_.Cancel();
  }

 private:
  CancellationToken token_;
  double at_;
};

TEST_F(JobTest, CancellationStopsTheRobotAndMarksTheRecordCancelled) {
  MakeCell(true);
  auto observer = Observer(JobStation::kPick);
  CancellationToken cancel;
  CancelAt progress(cancel, 0.3);
  PickJob job(Devices(), Options());
  const JobResult result = job.Run(Station(JobStation::kPick, *observer), cancel, progress);
  EXPECT_EQ(result.status, JobStatus::kCancelled) << result.Report();
  ExpectRobotStopped();
  ExpectLogged(result.phases[0], store::JobStatus::kCancelled, "cancel");
  EXPECT_TRUE(cell_->sim_gripper().events().empty());
}

TEST_F(JobTest, GripperFaultFailsThePick) {
  MakeCell(true);
  auto observer = Observer(JobStation::kPick);
  cell_->sim_gripper().InjectFault("tool I/O lost");
  PickJob job(Devices(), Options());
  const JobResult result = job.Run(Station(JobStation::kPick, *observer));
  EXPECT_EQ(result.status, JobStatus::kGripFailed) << result.Report();
  ExpectRobotStopped();
  ExpectLogged(result.phases[0], store::JobStatus::kFailed, "tool I/O lost");
}

TEST_F(JobTest, PlaceWithoutAPartIsRefused) {
  MakeCell(true);
  cell_->DockAt(JobStation::kPlace);
  auto observer = Observer(JobStation::kPlace);
  PlaceJob job(Devices(), Options());
  const JobResult result = job.Run(Station(JobStation::kPlace, *observer));
  EXPECT_EQ(result.status, JobStatus::kNotHolding) << result.Report();
  EXPECT_EQ(observer->sightings(), 0);
  ExpectLogged(result.phases[0], store::JobStatus::kFailed, "holds no part");
}

TEST_F(JobTest, RedockFailureEndsThePickPlaceAfterThePick) {
  MakeCell(true);
  auto observer = Observer(JobStation::kPick);
  PickPlaceJob job(Devices(), Options());
  const JobResult result = job.Run(
      Station(JobStation::kPick, *observer),
      [] { throw EnvironmentError(EnvironmentKind::kOther, "platform blocked"); },
      [&]() -> JobStationSetup {
        ADD_FAILURE() << "no place after a failed redocking";
        return {};
      });
  EXPECT_EQ(result.status, JobStatus::kRedockFailed) << result.Report();
  EXPECT_NE(result.message.find("platform blocked"), std::string::npos);
  ASSERT_EQ(result.phases.size(), 2u);
  EXPECT_TRUE(result.phases[0].succeeded());
  EXPECT_EQ(store_->Jobs({}).size(), 1u);  // the pick only: no place record was started
}

TEST(JobOptionsTest, EveryBadFieldIsNamed) {
  JobOptions o;
  o.retreat_mm = -5.0;
  o.grip_settle_s = std::nan("");
  o.rules.min_markers = 0;
  o.approach.support_points = 0;
  const std::vector<std::string> problems = o.Validate();
  const auto has = [&](const std::string& field) {
    for (const std::string& p : problems) {
      if (p.find(field) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(has("retreat_mm"));
  EXPECT_TRUE(has("grip_settle_s"));
  EXPECT_TRUE(has("rules.min_markers"));
  EXPECT_TRUE(has("approach."));
  sim::SimulatedRobot robot(sim::RobotErrorOptions{}, 1);
  sim::SimulatedGripper gripper([] { return Pose::Identity(); });
  JobDevices d;
  d.robot = &robot;
  d.gripper = &gripper;
  EXPECT_THROW(PickJob job(d, o), BadInput);
  EXPECT_THROW(PickJob job(JobDevices{}, JobOptions{}), std::invalid_argument);
}

TEST(SimJobCellTest, BadOptionsAndScenariosAreNamed) {
  SimJobCellOptions o;
  o.width_px = 100;  // height left at 0
  o.look_offset_mm = 5.0;
  o.pick_station_x_mm = 100.0;
  const std::vector<std::string> problems = o.Validate();
  EXPECT_EQ(problems.size(), 3u);
  EXPECT_THROW(SimJobCell cell(sim::DefaultScenario(), o), BadInput);
  sim::Scenario no_part = sim::DefaultScenario();
  no_part.workstation.parts.clear();
  try {
    SimJobCell cell(no_part);
    ADD_FAILURE() << "a scenario without a part was accepted";
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("workstation.parts"), std::string::npos) << e.what();
  }
  sim::SimGripperOptions g;
  g.capture_mm = 0.0;
  EXPECT_EQ(g.Validate().size(), 1u);
}

}  // namespace
}  // namespace waymark::workflows
