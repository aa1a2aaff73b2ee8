// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/job_session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::workflows {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

Pose Plain(const Pose& pose) { return pose.WithFrames(Frame::Unspecified(), Frame::Unspecified()); }

Pose AlongToolZ(double offset_m) {
  return Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, -offset_m));
}

// The robot as the job drives it: a lost link (EnvironmentError from any call) becomes a refused
// command and a remembered reason, so the approach ends with its support points and the job can
// log them; the last good pose stands in for the reported one.
class GuardedRobot final : public robot::Robot {
 public:
  explicit GuardedRobot(robot::Robot& robot) : robot_(robot) {
    try {
      last_pose_ = robot_.BaseFromFlange();
      last_joints_ = robot_.Joints();
    } catch (const EnvironmentError& e) {
      Lose(e);
    }
  }

  Pose BaseFromFlange() const override {
    if (!lost_) {
      try {
        last_pose_ = robot_.BaseFromFlange();
      } catch (const EnvironmentError& e) {
        Lose(e);
      }
    }
    return last_pose_;
  }
  robot::JointVector Joints() const override {
    if (!lost_) {
      try {
        last_joints_ = robot_.Joints();
      } catch (const EnvironmentError& e) {
        Lose(e);
      }
    }
    return last_joints_;
  }
  robot::RobotState State() const override {
    if (!lost_) {
      try {
        return robot_.State();
      } catch (const EnvironmentError& e) {
        Lose(e);
      }
    }
    return robot::RobotState::kError;
  }
  robot::MoveResult MoveL(const Pose& base_from_flange) override {
    return Guard([&] { return robot_.MoveL(base_from_flange); });
  }
  robot::MoveResult MoveJ(const robot::JointVector& joints) override {
    return Guard([&] { return robot_.MoveJ(joints); });
  }
  void Stop() override {
    if (lost_) return;  // the controller stops on its own when its client is gone
    try {
      robot_.Stop();
    } catch (const EnvironmentError& e) {
      Lose(e);
    }
  }
  void Resume() override {
    if (lost_) return;
    try {
      robot_.Resume();
    } catch (const EnvironmentError& e) {
      Lose(e);
    }
  }

  const std::optional<std::string>& lost() const { return lost_; }

 private:
  void Lose(const EnvironmentError& e) const {
    if (!lost_) lost_ = e.what();
  }
  template <typename F>
  robot::MoveResult Guard(F&& move) {
    if (!lost_) {
      try {
        robot::MoveResult r = move();
        last_pose_ = r.base_from_flange;
        last_joints_ = r.joints;
        return r;
      } catch (const EnvironmentError& e) {
        Lose(e);
      }
    }
    robot::MoveResult r;
    r.status = robot::MoveStatus::kRefusedNotReady;
    r.message = "the robot link is lost (" + *lost_ + "); reconnect the controller";
    r.joints = last_joints_;
    r.base_from_flange = last_pose_;
    return r;
  }

  robot::Robot& robot_;
  mutable std::optional<std::string> lost_;
  mutable Pose last_pose_;
  mutable robot::JointVector last_joints_{};
};

// The job's record in the store while it runs (nothing when there is no store).
class JobLog {
 public:
  JobLog(store::Store* store, const JobStationSetup& station, JobKind kind, store::RobotId robot)
      : store_(store) {
    if (store_ == nullptr) return;
    store::WorkstationId workstation;
    if (const auto found = store_->WorkstationByName(station.workstation)) {
      workstation = found->id;
    } else {
      store::WorkstationRecord w;
      w.name = station.workstation;
      w.description = "created by a job";
      workstation = store_->AddWorkstation(w);
    }
    store::JobRecord record;
    record.workstation = workstation;
    record.map = station.map;
    record.robot = robot;
    record.kind = ToString(kind);
    id_ = store_->StartJob(record);
  }

  store::JobId id() const { return id_; }
  int steps() const { return steps_; }

  void Append(int support_point, const Pose& object_from_support, const Pose& base_from_object,
              const Pose& base_from_flange_commanded, double detection_s, double motion_s) {
    if (store_ == nullptr) return;
    store::JobStepRecord step;
    step.step_index = steps_;
    step.support_point = support_point;
    step.object_from_support = Plain(object_from_support);
    step.base_from_object_detected = base_from_object.WithFrames(Frame::Base(), Frame::Object());
    step.base_from_flange_commanded =
        base_from_flange_commanded.WithFrames(Frame::Base(), Frame::Flange());
    step.detection_ms = std::max(0.0, detection_s * 1000.0);
    step.motion_ms = std::max(0.0, motion_s * 1000.0);
    step.time = store::NowUtc();
    store_->AppendJobStep(id_, step);
    ++steps_;
  }

  void Finish(JobStatus status, const std::string& message) {
    if (store_ == nullptr || finished_) return;
    finished_ = true;
    const store::JobStatus s = status == JobStatus::kSucceeded   ? store::JobStatus::kSucceeded
                               : status == JobStatus::kCancelled ? store::JobStatus::kCancelled
                                                                 : store::JobStatus::kFailed;
    store_->FinishJob(id_, s, message);
  }

 private:
  store::Store* store_;
  store::JobId id_;
  int steps_ = 0;
  bool finished_ = false;
};

// Why a robot command failed: the link, a protective stop, or a refusal.
JobStatus RobotFailure(const GuardedRobot& robot) {
  if (robot.lost()) return JobStatus::kRobotLinkLost;
  if (robot.State() == robot::RobotState::kError) return JobStatus::kProtectiveStop;
  return JobStatus::kRobotRefused;
}

JobStatus FromApproach(const servoing::ApproachResult& a, const GuardedRobot& robot) {
  switch (a.status) {
    case servoing::ApproachStatus::kDone:
      return JobStatus::kSucceeded;
    case servoing::ApproachStatus::kCancelled:
      return JobStatus::kCancelled;
    case servoing::ApproachStatus::kRobotRefused:
      return RobotFailure(robot);
    case servoing::ApproachStatus::kExtrapolationFailed:
      return JobStatus::kApproachFailed;
    case servoing::ApproachStatus::kServoFailed:
      break;
  }
  if (robot.lost()) return JobStatus::kRobotLinkLost;
  switch (a.servo_status.value_or(servoing::ServoStatus::kNotLocated)) {
    case servoing::ServoStatus::kNotLocated:
      return JobStatus::kTooFewMarkers;
    case servoing::ServoStatus::kCameraLost:
      return JobStatus::kCameraLost;
    case servoing::ServoStatus::kRobotRefused:
      return RobotFailure(robot);
    case servoing::ServoStatus::kCancelled:
      return JobStatus::kCancelled;
    case servoing::ServoStatus::kReached:
    case servoing::ServoStatus::kMaxIterations:
    case servoing::ServoStatus::kWildDetection:
      break;
  }
  return robot.State() == robot::RobotState::kError ? JobStatus::kProtectiveStop
                                                    : JobStatus::kApproachFailed;
}

std::string WhatToDo(JobStatus status) {
  switch (status) {
    case JobStatus::kSucceeded:
      return "";
    case JobStatus::kTooFewMarkers:
      return "Check that the markers are clean, lit and in view, or rebuild the map if they moved.";
    case JobStatus::kCameraLost:
      return "Check the camera cables and power, then run the job again.";
    case JobStatus::kRobotLinkLost:
      return "Reconnect the robot controller, then run the job again.";
    case JobStatus::kProtectiveStop:
      return "Clear the protective stop on the teach pendant once the cause is gone, then run the "
             "job again.";
    case JobStatus::kRobotRefused:
      return "The command was outside the safe workspace or unreachable: check the map and the "
             "docking, then run the job again.";
    case JobStatus::kApproachFailed:
      return "Look at the support points in the log; check the calibration and the map.";
    case JobStatus::kGripFailed:
      return "Check the gripper and the part, then run the job again.";
    case JobStatus::kNotHolding:
      return "Pick the part first.";
    case JobStatus::kRedockFailed:
      return "Drive the platform to the place station, then run the place job.";
    case JobStatus::kCancelled:
      return "Run the job again when ready.";
  }
  return "";
}

struct PhaseContext {
  const JobDevices& devices;
  const JobOptions& options;
  GuardedRobot& robot;
  const CancellationToken& cancel;
  ProgressSink& progress;
};

void Fail(JobPhase& phase, JobStatus status, const std::string& what) {
  phase.status = status;
  phase.message = what;
  const std::string todo = WhatToDo(status);
  if (!todo.empty()) phase.message += " " + todo;
}

std::string Where(const JobPhase& phase) {
  return std::string(ToString(phase.kind)) + " at " + phase.workstation;
}

// One pick (kPick) or place (kPlace) at `station`.
JobPhase RunPhase(JobKind kind, const JobStationSetup& station, PhaseContext& c) {
  const Clock::time_point start = Clock::now();
  JobPhase phase;
  phase.kind = kind;
  phase.workstation = station.workstation;
  JobLog log(c.devices.store, station, kind, c.devices.robot_id);
  phase.job = log.id();
  const auto finish = [&] {
    phase.steps_logged = log.steps();
    phase.seconds = SecondsSince(start);
    if (!phase.succeeded()) c.robot.Stop();
    log.Finish(phase.status, phase.message);
    return phase;
  };
  try {
    if (kind == JobKind::kPlace && c.devices.gripper->State() != robot::GripperState::kHolding) {
      Fail(phase, JobStatus::kNotHolding,
           Where(phase) + " refused: the gripper is " +
               robot::ToString(c.devices.gripper->State()) + ", it holds no part.");
      return finish();
    }
    servoing::ServoSetup setup;
    setup.flange_from_camera = c.devices.flange_from_camera;
    setup.flange_from_tool = c.devices.flange_from_tool;
    setup.object_from_grasp = station.object_from_grasp;
    setup.kinematics = c.devices.kinematics;
    setup.wait = c.devices.wait;
    SubProgress approach_progress(c.progress, 0.0, 0.9);
    try {
      phase.approach = servoing::Approach(c.robot, *station.observer, setup, c.options.approach,
                                          station.correction, c.cancel, approach_progress);
    } catch (const Cancelled&) {
      phase.approach.status = servoing::ApproachStatus::kCancelled;
      phase.approach.message = "cancelled";
    } catch (const EnvironmentError& e) {
      phase.approach.status = servoing::ApproachStatus::kServoFailed;
      phase.approach.servo_status = e.kind() == EnvironmentKind::kCamera
                                        ? servoing::ServoStatus::kCameraLost
                                        : servoing::ServoStatus::kRobotRefused;
      phase.approach.message = e.what();
    }

    // The log: one step per support point reached, one for the final move.
    const servoing::ApproachResult& a = phase.approach;
    int reached = 0;
    for (const servoing::SupportPoint& sp : a.support_points) {
      if (!sp.servo.reached()) continue;  // the failed one: its reason is the job's message
      ++reached;
      Pose commanded = sp.base_from_flange;
      for (const servoing::ServoIteration& it : sp.servo.iterations) {
        if (it.commanded) commanded = *it.commanded;
      }
      log.Append(sp.index, Plain(station.object_from_grasp) * AlongToolZ(sp.offset_m),
                 sp.base_from_object, commanded, sp.detection_s, sp.motion_s);
    }
    if (a.final_command) {
      log.Append(reached,
                 Plain(station.object_from_grasp) *
                     AlongToolZ(MFromMm(c.options.approach.final_offset_mm)),
                 a.extrapolation.base_from_object, *a.final_command, 0.0, 0.0);
    }

    const JobStatus approach_status = FromApproach(a, c.robot);
    if (approach_status != JobStatus::kSucceeded) {
      const int n = reached;
      std::string what = Where(phase) + " stopped after " + std::to_string(n) + " of " +
                         std::to_string(c.options.approach.support_points) +
                         " support points: " + a.message;
      if (approach_status == JobStatus::kRobotLinkLost) {
        what = Where(phase) + ": the robot link was lost after " + std::to_string(n) +
               " support points (" + *c.robot.lost() + ").";
      } else if (approach_status == JobStatus::kProtectiveStop) {
        what = Where(phase) + ": protective stop after " + std::to_string(n) + " support points (" +
               a.message + ").";
      }
      Fail(phase, approach_status, what);
      return finish();
    }

    // The grip.
    c.cancel.ThrowIfCancelled();
    if (c.devices.wait) c.devices.wait(c.options.grip_settle_s);
    phase.base_from_flange_at_grip = c.robot.BaseFromFlange();
    c.progress.Report(0.92, kind == JobKind::kPick ? "closing the gripper" : "opening the gripper");
    try {
      if (kind == JobKind::kPick) {
        phase.gripper_holding = c.devices.gripper->Close();
        if (!phase.gripper_holding) {
          Fail(phase, JobStatus::kGripFailed,
               Where(phase) + ": the gripper closed empty at the extrapolated grasp.");
          return finish();
        }
      } else {
        c.devices.gripper->Open();
        phase.gripper_holding = false;
      }
    } catch (const EnvironmentError& e) {
      Fail(phase, JobStatus::kGripFailed, Where(phase) + ": the gripper failed: " + e.what() + ".");
      return finish();
    }

    // The retreat along the tool z axis.
    c.cancel.ThrowIfCancelled();
    if (c.options.retreat_mm > 0.0) {
      c.progress.Report(0.95, "retreating");
      const Pose tool = Plain(c.devices.flange_from_tool);
      const Pose target = Plain(c.robot.BaseFromFlange()) * tool *
                          AlongToolZ(MFromMm(c.options.retreat_mm)) * tool.inverse();
      const robot::MoveResult moved =
          c.robot.MoveL(target.WithFrames(Frame::Base(), Frame::Flange()));
      if (!moved.Moved() && moved.status != robot::MoveStatus::kIgnoredTooSmall) {
        Fail(phase, RobotFailure(c.robot),
             Where(phase) + ": the retreat failed (" + moved.message + ").");
        return finish();
      }
      phase.retreated = true;
    }
    phase.status = JobStatus::kSucceeded;
    std::ostringstream m;
    m << Where(phase) << " done: " << a.support_points.size() << " support points, "
      << (kind == JobKind::kPick ? "part gripped" : "part released")
      << (phase.retreated ? ", retreated " + Fixed(c.options.retreat_mm, 0) + " mm" : "") << ".";
    phase.message = m.str();
    c.progress.Report(1.0, "done");
    return finish();
  } catch (const Cancelled&) {
    Fail(phase, JobStatus::kCancelled, Where(phase) + " cancelled by the operator.");
    return finish();
  } catch (const EnvironmentError& e) {
    // The store or a device outside the approach: stop, record what we can, report.
    Fail(phase,
         e.kind() == EnvironmentKind::kCamera  ? JobStatus::kCameraLost
         : e.kind() == EnvironmentKind::kRobot ? JobStatus::kRobotLinkLost
                                               : JobStatus::kApproachFailed,
         Where(phase) + ": " + e.what() + ".");
    c.robot.Stop();
    if (e.kind() == EnvironmentKind::kDatabase || e.kind() == EnvironmentKind::kFileSystem) throw;
    return finish();
  } catch (...) {
    c.robot.Stop();
    throw;
  }
}

void Summarise(JobResult& result) {
  for (const JobPhase& p : result.phases) {
    result.motion_s += p.approach.motion_s;
    result.compute_s += p.approach.compute_s;
  }
}

void RequireDevices(const JobDevices& devices) {
  Require(devices.robot != nullptr, "a job needs a robot");
  Require(devices.gripper != nullptr, "a job needs a gripper");
}

void RequireStation(const JobStationSetup& station) {
  if (station.observer == nullptr) ThrowInvalidArgument("a job station needs an observer");
  if (station.workstation.empty()) ThrowBadInput("job station: workstation name is empty");
}

JobResult FromPhases(JobKind kind, std::vector<JobPhase> phases, const JobOptions& options,
                     Clock::time_point start) {
  JobResult result;
  result.kind = kind;
  result.phases = std::move(phases);
  result.status = JobStatus::kSucceeded;
  for (const JobPhase& p : result.phases) {
    if (!p.succeeded()) {
      result.status = p.status;
      result.message = p.message;
      result.robot_stopped = true;
      break;
    }
  }
  if (result.succeeded()) {
    std::vector<std::string> parts;
    for (const JobPhase& p : result.phases) parts.push_back(p.message);
    result.message = Join(parts, " ");
  }
  Summarise(result);
  result.seconds = SecondsSince(start);
  result.verdict = JudgeJob(result, options);
  return result;
}

}  // namespace

const char* ToString(JobKind kind) {
  switch (kind) {
    case JobKind::kPick:
      return "pick";
    case JobKind::kPlace:
      return "place";
    case JobKind::kPickPlace:
      return "pick-place";
  }
  return "unknown";
}

std::string ToString(JobStatus status) {
  switch (status) {
    case JobStatus::kSucceeded:
      return "succeeded";
    case JobStatus::kTooFewMarkers:
      return "too few markers";
    case JobStatus::kCameraLost:
      return "camera lost";
    case JobStatus::kRobotLinkLost:
      return "robot link lost";
    case JobStatus::kProtectiveStop:
      return "protective stop";
    case JobStatus::kRobotRefused:
      return "robot refused";
    case JobStatus::kApproachFailed:
      return "approach failed";
    case JobStatus::kGripFailed:
      return "grip failed";
    case JobStatus::kNotHolding:
      return "not holding";
    case JobStatus::kRedockFailed:
      return "redock failed";
    case JobStatus::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

std::vector<std::string> JobVerdictRules::Validate() const {
  std::vector<std::string> problems;
  if (!(std::isfinite(max_extrapolation_step_mm) && max_extrapolation_step_mm > 0.0)) {
    problems.push_back("max_extrapolation_step_mm: must be > 0, got " +
                       Fixed(max_extrapolation_step_mm, 3));
  }
  if (!(std::isfinite(max_extrapolation_rms_mm) && max_extrapolation_rms_mm > 0.0)) {
    problems.push_back("max_extrapolation_rms_mm: must be > 0, got " +
                       Fixed(max_extrapolation_rms_mm, 3));
  }
  if (min_markers < 1) {
    problems.push_back("min_markers: must be >= 1, got " + std::to_string(min_markers));
  }
  return problems;
}

std::vector<std::string> JobOptions::Validate() const {
  std::vector<std::string> problems;
  for (const std::string& p : approach.Validate()) problems.push_back("approach." + p);
  if (!(std::isfinite(grip_settle_s) && grip_settle_s >= 0.0 && grip_settle_s <= 10.0)) {
    problems.push_back("grip_settle_s: must be in [0, 10], got " + Fixed(grip_settle_s, 3));
  }
  if (!(std::isfinite(retreat_mm) && retreat_mm >= 0.0 && retreat_mm <= 500.0)) {
    problems.push_back("retreat_mm: must be in [0, 500], got " + Fixed(retreat_mm, 1));
  }
  for (const std::string& p : rules.Validate()) problems.push_back("rules." + p);
  return problems;
}

Verdict JudgeJob(const JobResult& result, const JobOptions& options) {
  Verdict v;
  if (!result.succeeded()) {
    v.Add({VerdictLevel::kNotGoodEnough, "job.status", "the job", 0.0, 0.0, "", result.message});
    return v;
  }
  const JobVerdictRules& rules = options.rules;
  for (const JobPhase& p : result.phases) {
    const servoing::ApproachResult& a = p.approach;
    const std::string where = Where(p);
    if (!a.support_points.empty()) {
      const Pose last = Plain(a.support_points.back().base_from_object);
      const double step_mm =
          MmFromM(Difference(last, Plain(a.extrapolation.base_from_object)).translation_m);
      v.Add(
          {step_mm > rules.max_extrapolation_step_mm ? VerdictLevel::kUsable : VerdictLevel::kGood,
           "job.max_extrapolation_step_mm", "job option (thesis 5.8: < 1 mm drift over 150 mm)",
           step_mm, rules.max_extrapolation_step_mm, "mm",
           where + ": the extrapolation moved the object " + Fixed(step_mm, 3) +
               " mm from the last support point (limit " +
               Fixed(rules.max_extrapolation_step_mm, 1) + " mm)."});
      int fewest = a.support_points.front().markers_used;
      for (const servoing::SupportPoint& sp : a.support_points) {
        fewest = std::min(fewest, sp.markers_used);
      }
      if (fewest < rules.min_markers) {
        v.Add({VerdictLevel::kUsable, "job.min_markers", "job option", double(fewest),
               double(rules.min_markers), "markers",
               where + ": a support point used only " + std::to_string(fewest) + " markers (want " +
                   std::to_string(rules.min_markers) + "); add markers or move them into view."});
      }
    }
    const double rms_mm = MmFromM(a.extrapolation.residual_rms.tail<3>().norm());
    if (rms_mm > rules.max_extrapolation_rms_mm) {
      v.Add({VerdictLevel::kUsable, "job.max_extrapolation_rms_mm", "job option", rms_mm,
             rules.max_extrapolation_rms_mm, "mm",
             where + ": the support points scatter " + Fixed(rms_mm, 3) +
                 " mm about the extrapolation (limit " + Fixed(rules.max_extrapolation_rms_mm, 2) +
                 " mm): detections are noisy."});
    }
  }
  return v;
}

std::string JobResult::Report() const {
  std::ostringstream out;
  out << "Job " << ToString(kind) << ": " << ToString(status) << "\n" << message << "\n";
  for (const JobPhase& p : phases) {
    out << "\n" << ToString(p.kind) << " at " << p.workstation << ": " << ToString(p.status);
    if (p.job.IsValid())
      out << " (job " << p.job.value() << ", " << p.steps_logged << " steps logged)";
    out << "\n";
    out << "  support point | offset mm | markers | base_from_object x y z mm\n";
    for (const servoing::SupportPoint& sp : p.approach.support_points) {
      const Eigen::Vector3d t = sp.base_from_object.translation() * kMmPerM;
      out << "  " << sp.index << " | " << Fixed(MmFromM(sp.offset_m), 1) << " | " << sp.markers_used
          << " | " << Fixed(t.x(), 3) << " " << Fixed(t.y(), 3) << " " << Fixed(t.z(), 3) << "\n";
    }
    const servoing::ExtrapolationResult& e = p.approach.extrapolation;
    if (e.ok) {
      const Eigen::Vector3d t = e.base_from_object.translation() * kMmPerM;
      out << "  extrapolated (" << servoing::ToString(e.method) << ", order " << e.order
          << "): " << Fixed(t.x(), 3) << " " << Fixed(t.y(), 3) << " " << Fixed(t.z(), 3)
          << " mm\n";
    }
    if (p.approach.final_command) out << "  final move made\n";
    if (p.kind == JobKind::kPick) {
      out << "  gripper: " << (p.gripper_holding ? "holding the part" : "not holding") << "\n";
    }
    out << "  motion " << Fixed(p.approach.motion_s, 1) << " s, compute "
        << Fixed(p.approach.compute_s, 2) << " s, wall " << Fixed(p.seconds, 2) << " s\n";
  }
  out << "\nVerdict: " << verdict.Report();
  return out.str();
}

PickJob::PickJob(JobDevices devices, JobOptions options)
    : devices_(std::move(devices)), options_(std::move(options)) {
  RequireDevices(devices_);
  ThrowIfProblems("job options", options_.Validate());
}

JobResult PickJob::Run(const JobStationSetup& station, const CancellationToken& cancel,
                       ProgressSink& progress) {
  RequireStation(station);
  const Clock::time_point start = Clock::now();
  GuardedRobot robot(*devices_.robot);
  PhaseContext c{devices_, options_, robot, cancel, progress};
  return FromPhases(JobKind::kPick, {RunPhase(JobKind::kPick, station, c)}, options_, start);
}

PlaceJob::PlaceJob(JobDevices devices, JobOptions options)
    : devices_(std::move(devices)), options_(std::move(options)) {
  RequireDevices(devices_);
  ThrowIfProblems("job options", options_.Validate());
}

JobResult PlaceJob::Run(const JobStationSetup& station, const CancellationToken& cancel,
                        ProgressSink& progress) {
  RequireStation(station);
  const Clock::time_point start = Clock::now();
  GuardedRobot robot(*devices_.robot);
  PhaseContext c{devices_, options_, robot, cancel, progress};
  return FromPhases(JobKind::kPlace, {RunPhase(JobKind::kPlace, station, c)}, options_, start);
}

PickPlaceJob::PickPlaceJob(JobDevices devices, JobOptions options)
    : devices_(std::move(devices)), options_(std::move(options)) {
  RequireDevices(devices_);
  ThrowIfProblems("job options", options_.Validate());
}

JobResult PickPlaceJob::Run(const JobStationSetup& pick, const Redock& redock,
                            const std::function<JobStationSetup()>& place,
                            const CancellationToken& cancel, ProgressSink& progress) {
  RequireStation(pick);
  Require(static_cast<bool>(redock) && static_cast<bool>(place),
          "a pick-place job needs a redock step and a place station");
  const Clock::time_point start = Clock::now();
  std::vector<JobPhase> phases;
  {
    GuardedRobot robot(*devices_.robot);
    SubProgress pick_progress(progress, 0.0, 0.45);
    PhaseContext c{devices_, options_, robot, cancel, pick_progress};
    phases.push_back(RunPhase(JobKind::kPick, pick, c));
  }
  if (!phases.back().succeeded()) return FromPhases(JobKind::kPickPlace, phases, options_, start);

  progress.Report(0.47, "driving to the place station");
  JobPhase drive;
  drive.kind = JobKind::kPlace;
  try {
    cancel.ThrowIfCancelled();
    redock();
  } catch (const Cancelled&) {
    drive.workstation = "the place station";
    Fail(drive, JobStatus::kCancelled, "pick-place cancelled before the place.");
    phases.push_back(drive);
    return FromPhases(JobKind::kPickPlace, phases, options_, start);
  } catch (const std::exception& e) {
    drive.workstation = "the place station";
    Fail(drive, JobStatus::kRedockFailed,
         std::string("the platform did not reach the place station: ") + e.what() + ".");
    try {
      devices_.robot->Stop();
    } catch (const EnvironmentError&) {
    }
    phases.push_back(drive);
    return FromPhases(JobKind::kPickPlace, phases, options_, start);
  }
  const JobStationSetup station = place();
  RequireStation(station);
  GuardedRobot robot(*devices_.robot);
  SubProgress place_progress(progress, 0.5, 1.0);
  PhaseContext c{devices_, options_, robot, cancel, place_progress};
  phases.push_back(RunPhase(JobKind::kPlace, station, c));
  return FromPhases(JobKind::kPickPlace, phases, options_, start);
}

}  // namespace waymark::workflows
