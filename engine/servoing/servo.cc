// SPDX-License-Identifier: GPL-3.0-or-later
// Position-based visual servoing (thesis 4.5.2, Eq. 88–92) and the approach over support points
// with the target extrapolation (4.5.3, Figure 67).
#include "engine/servoing/servo.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/geometry/rotation.h"

namespace waymark::servoing {
namespace {

Pose Bare(const Pose& p) { return p.WithFrames({}, {}); }

Pose Tz(double z_m) { return Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, z_m)); }

Pose Translation(const Eigen::Vector3d& t) { return Pose(Eigen::Matrix3d::Identity(), t); }

bool SameDh(const robot::DhParameters& a, const robot::DhParameters& b) {
  return a.a == b.a && a.d == b.d && a.alpha == b.alpha && a.theta_offset == b.theta_offset;
}

bool IsNominal(const robot::Ur10Kinematics& k) {
  return SameDh(k.dh(), robot::DhParameters::NominalUr10());
}

// The flange pose Eq. 88 uses: the reported one, or the identified model's FK of the joints.
Pose EstimatedBaseFromFlange(const robot::Robot& robot, const robot::Ur10Kinematics& k) {
  if (IsNominal(k)) return Bare(robot.BaseFromFlange());
  return Bare(k.BaseFromFlange(robot.Joints()));
}

void SafeStop(robot::Robot& robot) {
  try {
    robot.Stop();
  } catch (...) {  // NOLINT(bugprone-empty-catch): the link may be gone; nothing more to do
  }
}

// Eq. 91 generalised to a grasp frame: t2_from_grasp = t2_from_tool * tool_from_flange *
// flange_from_camera * camera_from_object * object_from_grasp, with t2_from_tool = Tz(-h).
Pose Remaining(const ServoSetup& setup, double offset_m, const Pose& camera_from_object) {
  return Tz(-offset_m) * Bare(setup.flange_from_tool).inverse() * Bare(setup.flange_from_camera) *
         Bare(camera_from_object) * Bare(setup.object_from_grasp);
}

// Eq. 90: the flange pose that puts the tool at offset h before the grasp, through the chain.
Pose InitialTarget(const ServoSetup& setup, double offset_m, const Pose& base_from_object) {
  return Bare(base_from_object) * Bare(setup.object_from_grasp) * Tz(-offset_m) *
         Bare(setup.flange_from_tool).inverse();
}

// Eq. 92: the remaining offset mapped to the flange, T(t2_from_o)_f. Full: the tool moves by
// tool_from_t2 * remaining * t2_from_tool; position only: by the remaining translation alone.
Pose FlangeCorrection(const ServoSetup& setup, double offset_m, const Pose& remaining,
                      bool position_only) {
  const Pose flange_from_tool = Bare(setup.flange_from_tool);
  const Pose tool_motion = position_only ? Translation(remaining.translation())
                                         : Tz(offset_m) * remaining * Tz(-offset_m);
  return flange_from_tool * tool_motion * flange_from_tool.inverse();
}

// Straight segments from `from` to `to`, none larger than the limits (the last one is `to`).
std::vector<Pose> Segments(const Pose& from, const Pose& to, double max_mm, double max_deg) {
  const PoseDifference d = Difference(from, to);
  const int n =
      std::max({1, static_cast<int>(std::ceil(MmFromM(d.translation_m) / max_mm - 1e-9)),
                static_cast<int>(std::ceil(DegFromRad(d.rotation_rad) / max_deg - 1e-9))});
  std::vector<Pose> out;
  const Eigen::Quaterniond q0(from.rotation()), q1(to.rotation());
  for (int k = 1; k <= n; ++k) {
    const double s = static_cast<double>(k) / n;
    if (k == n) {
      out.push_back(to);
      break;
    }
    out.push_back(Pose(Eigen::Matrix3d(q0.slerp(s, q1)),
                       (1.0 - s) * from.translation() + s * to.translation(), to.target(),
                       to.source()));
  }
  return out;
}

Pose Tagged(const Pose& p, Frame target, Frame source) { return p.WithFrames(target, source); }

bool RobotFailed(robot::MoveStatus s) {
  return s != robot::MoveStatus::kDone && s != robot::MoveStatus::kIgnoredTooSmall;
}

std::string Mm(double m) { return Fixed(MmFromM(m), 2) + " mm"; }
std::string Deg(double rad) { return Fixed(DegFromRad(rad), 2) + "°"; }

struct MoveOutcome {
  robot::MoveStatus status = robot::MoveStatus::kDone;
  std::string message;
  double duration_s = 0.0;
};

// Sends `targets` one after another (MoveL), stopping at the first failure. An
// EnvironmentError of the robot is rethrown after a best-effort Stop().
MoveOutcome SendMoves(robot::Robot& robot, const std::vector<Pose>& targets) {
  MoveOutcome out;
  for (const Pose& t : targets) {
    robot::MoveResult m;
    try {
      m = robot.MoveL(Tagged(t, Frame::Base(), Frame::Flange()));
    } catch (...) {
      SafeStop(robot);
      throw;
    }
    out.duration_s += m.duration_s;
    out.status = m.status;
    out.message = m.message;
    if (RobotFailed(m.status)) return out;
  }
  return out;
}

}  // namespace

std::string ToString(ServoStatus status) {
  switch (status) {
    case ServoStatus::kReached:
      return "reached";
    case ServoStatus::kMaxIterations:
      return "max-iterations";
    case ServoStatus::kNotLocated:
      return "not-located";
    case ServoStatus::kWildDetection:
      return "wild-detection";
    case ServoStatus::kRobotRefused:
      return "robot-refused";
    case ServoStatus::kCancelled:
      return "cancelled";
    case ServoStatus::kCameraLost:
      return "camera-lost";
  }
  return "unknown";
}

std::string ToString(ApproachStatus status) {
  switch (status) {
    case ApproachStatus::kDone:
      return "done";
    case ApproachStatus::kServoFailed:
      return "servo-failed";
    case ApproachStatus::kExtrapolationFailed:
      return "extrapolation-failed";
    case ApproachStatus::kRobotRefused:
      return "robot-refused";
    case ApproachStatus::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

std::vector<std::string> PbvsOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(std::isfinite(pot_mm) && pot_mm > 0.0, "pot_mm", pot_mm, "must be > 0");
  check(std::isfinite(pot_deg) && pot_deg > 0.0, "pot_deg", pot_deg, "must be > 0");
  check(max_iterations >= 1 && max_iterations <= 1000, "max_iterations", max_iterations,
        "must be in 1..1000");
  check(std::isfinite(settle_s) && settle_s >= 0.0, "settle_s", settle_s, "must be >= 0");
  check(min_markers >= 1, "min_markers", min_markers, "must be >= 1");
  check(std::isfinite(max_jump_mm) && max_jump_mm > pot_mm, "max_jump_mm", max_jump_mm,
        "must be > pot_mm");
  check(std::isfinite(max_jump_deg) && max_jump_deg > pot_deg, "max_jump_deg", max_jump_deg,
        "must be > pot_deg");
  check(std::isfinite(max_segment_mm) && max_segment_mm > 0.0, "max_segment_mm", max_segment_mm,
        "must be > 0");
  check(std::isfinite(max_segment_deg) && max_segment_deg > 0.0, "max_segment_deg", max_segment_deg,
        "must be > 0");
  return problems;
}

std::vector<std::string> ApproachOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(support_points >= 1 && support_points <= 1000, "support_points", support_points,
        "must be in 1..1000");
  check(std::isfinite(start_offset_mm) && start_offset_mm > 0.0, "start_offset_mm", start_offset_mm,
        "must be > 0");
  check(std::isfinite(end_offset_mm) && end_offset_mm > 0.0, "end_offset_mm", end_offset_mm,
        "must be > 0");
  check(support_points == 1 || start_offset_mm > end_offset_mm, "start_offset_mm", start_offset_mm,
        "must be > end_offset_mm with more than one support point");
  check(std::isfinite(final_offset_mm) && final_offset_mm >= 0.0 && final_offset_mm < end_offset_mm,
        "final_offset_mm", final_offset_mm, "must be in [0, end_offset_mm)");
  for (const std::string& p : pbvs.Validate()) problems.push_back("pbvs." + p);
  for (const std::string& p : extrapolation.Validate()) problems.push_back("extrapolation." + p);
  return problems;
}

Pose CommandFor(const robot::Robot& robot, const robot::Ur10Kinematics& identified,
                const Pose& base_from_flange) {
  const Pose target = Tagged(base_from_flange, Frame::Base(), Frame::Flange());
  if (IsNominal(identified)) return target;
  const robot::NearestIkResult ik = identified.NearestSolution(Bare(target), robot.Joints());
  if (ik.status != robot::IkStatus::kSolved) {
    throw std::runtime_error("the target flange pose " + target.ToString() +
                             " is not reachable with the identified kinematics: " + ik.message);
  }
  static const robot::Ur10Kinematics nominal;
  return Tagged(nominal.BaseFromFlange(ik.solution.joints), Frame::Base(), Frame::Flange());
}

ServoResult ServoToOffset(robot::Robot& robot, ObjectObserver& observer, const ServoSetup& setup,
                          double offset_m, bool initial_move, const PbvsOptions& options,
                          const CancellationToken& cancel, ProgressSink& progress) {
  return ServoToOffset(robot, observer, setup, offset_m, initial_move, options, std::nullopt,
                       cancel, progress);
}

ServoResult ServoToOffset(robot::Robot& robot, ObjectObserver& observer, const ServoSetup& setup,
                          double offset_m, bool initial_move, const PbvsOptions& options,
                          const std::optional<Pose>& expected_base_from_object,
                          const CancellationToken& cancel, ProgressSink& progress) {
  ThrowIfProblems("PBVS options", options.Validate());
  Require(std::isfinite(offset_m) && offset_m >= 0.0, "offset_m must be finite and >= 0");
  ServoResult result;
  auto stop = [&](ServoStatus status, std::string message) {
    SafeStop(robot);
    result.status = status;
    result.message = std::move(message);
    return result;
  };
  auto look = [&](ObjectSighting& out) -> bool {
    try {
      out = observer.Observe();
    } catch (const EnvironmentError& e) {
      stop(ServoStatus::kCameraLost,
           std::string("the cameras failed: ") + e.what() +
               "; the robot was stopped. Check the camera link and restart the job.");
      return false;
    } catch (...) {
      SafeStop(robot);
      throw;
    }
    if (!out.located || out.markers_used < options.min_markers) {
      stop(ServoStatus::kNotLocated,
           "the object was not located (" + std::to_string(out.markers_used) +
               " consistent markers, need " + std::to_string(options.min_markers) + ")" +
               (out.why.empty() ? std::string() : ": " + out.why) +
               "; the robot was stopped. Check that the markers are in view and unobstructed.");
      return false;
    }
    return true;
  };
  auto jumped = [&](const Pose& predicted, const Pose& seen, const std::string& what) {
    const PoseDifference d = Difference(predicted, seen);
    if (MmFromM(d.translation_m) <= options.max_jump_mm &&
        DegFromRad(d.rotation_rad) <= options.max_jump_deg) {
      return std::string();
    }
    return "the object pose jumped by " + Mm(d.translation_m) + " / " + Deg(d.rotation_rad) +
           " from " + what + " (allowed " + Fixed(options.max_jump_mm, 2) + " mm / " +
           Fixed(options.max_jump_deg, 2) +
           "°): not commanded, the robot was stopped. Check the markers and the map.";
  };

  std::optional<Pose> expected;
  if (expected_base_from_object) expected = Bare(*expected_base_from_object);
  bool initial_pending = initial_move;
  int corrections = 0;
  const Pose flange_from_camera = Bare(setup.flange_from_camera);
  for (int index = 0;; ++index) {
    progress.Report(std::min(1.0, static_cast<double>(index) / (options.max_iterations + 1)),
                    index == 0 ? "looking at the object" : "correction " + std::to_string(index));
    if (cancel.IsCancelled()) return stop(ServoStatus::kCancelled, "cancelled; robot stopped");
    ServoIteration it;
    it.index = index;
    if (!look(it.sighting)) {
      result.iterations.push_back(std::move(it));
      return result;
    }
    const Pose base_from_flange = EstimatedBaseFromFlange(robot, setup.kinematics);
    it.base_from_object = Tagged(
        base_from_flange * flange_from_camera * Bare(it.sighting.camera_from_object),  // Eq. 88
        Frame::Base(), Frame::Object());
    it.remaining = Remaining(setup, offset_m, it.sighting.camera_from_object);  // Eq. 91
    it.remaining_mm = MmFromM(it.remaining.translation().norm());
    it.remaining_deg = DegFromRad(RotationAngle(it.remaining.rotation()));
    // Wild-detection guard: against the prediction, or a second look from this standstill.
    if (!expected && initial_pending) {
      ObjectSighting second;
      if (!look(second)) {
        result.iterations.push_back(std::move(it));
        return result;
      }
      const Pose again = base_from_flange * flange_from_camera * Bare(second.camera_from_object);
      const std::string why =
          jumped(Bare(it.base_from_object), again, "a second sighting from the same standstill");
      it.sighting.seconds += second.seconds;
      if (!why.empty()) {
        result.iterations.push_back(std::move(it));
        return stop(ServoStatus::kWildDetection, why);
      }
    }
    if (expected) {
      const std::string why = jumped(*expected, Bare(it.base_from_object),
                                     index == 0 ? "the prediction" : "the previous sighting");
      if (!why.empty()) {
        result.iterations.push_back(std::move(it));
        return stop(ServoStatus::kWildDetection, why);
      }
    }
    expected = Bare(it.base_from_object);
    result.base_from_object = it.base_from_object;

    std::vector<Pose> targets;
    if (initial_pending) {
      const Pose target = InitialTarget(setup, offset_m, it.base_from_object);  // Eq. 90
      Pose command;
      try {
        command = CommandFor(robot, setup.kinematics, target);
      } catch (const std::runtime_error& e) {
        result.iterations.push_back(std::move(it));
        return stop(ServoStatus::kRobotRefused, e.what());
      }
      targets = Segments(Bare(robot.BaseFromFlange()), Bare(command), options.max_segment_mm,
                         options.max_segment_deg);
      it.commanded = Tagged(command, Frame::Base(), Frame::Flange());
      initial_pending = false;
    } else {
      const bool reached = it.remaining_mm <= options.pot_mm &&
                           (options.position_only || it.remaining_deg <= options.pot_deg);
      if (reached) {
        result.iterations.push_back(std::move(it));
        result.status = ServoStatus::kReached;
        result.message = "reached: " + Fixed(result.iterations.back().remaining_mm, 3) + " mm" +
                         (options.position_only
                              ? std::string(" (position only)")
                              : " / " + Fixed(result.iterations.back().remaining_deg, 3) + "°") +
                         " remaining after " + std::to_string(corrections) + " correction(s)";
        return result;
      }
      if (corrections >= options.max_iterations) {
        const double mm = it.remaining_mm, deg = it.remaining_deg;
        result.iterations.push_back(std::move(it));
        return stop(ServoStatus::kMaxIterations,
                    "not below the pose offset threshold after " +
                        std::to_string(options.max_iterations) + " corrections (" + Fixed(mm, 3) +
                        " mm / " + Fixed(deg, 3) +
                        "° remaining); the robot was stopped. Check the hand-eye calibration.");
      }
      ++corrections;
      const Pose target =
          base_from_flange * FlangeCorrection(setup, offset_m, it.remaining, options.position_only);
      Pose command;
      try {
        command = CommandFor(robot, setup.kinematics, target);  // Eq. 92
      } catch (const std::runtime_error& e) {
        result.iterations.push_back(std::move(it));
        return stop(ServoStatus::kRobotRefused, e.what());
      }
      targets = {Bare(command)};
      it.commanded = Tagged(command, Frame::Base(), Frame::Flange());
    }
    if (cancel.IsCancelled()) {
      it.commanded.reset();
      result.iterations.push_back(std::move(it));
      return stop(ServoStatus::kCancelled, "cancelled; robot stopped");
    }
    const MoveOutcome moved = SendMoves(robot, targets);
    it.move = moved.status;
    it.motion_s = moved.duration_s;
    result.iterations.push_back(std::move(it));
    if (RobotFailed(moved.status)) {
      return stop(
          ServoStatus::kRobotRefused,
          "the robot refused the move (" + robot::ToString(moved.status) + "): " + moved.message);
    }
    if (moved.status == robot::MoveStatus::kIgnoredTooSmall) {
      // Below the controller's minimum increment (Table 37): no closer is possible.
      result.status = ServoStatus::kReached;
      result.message = "reached: the remaining correction is below the robot's minimum increment";
      return result;
    }
    if (setup.wait && options.settle_s > 0.0) setup.wait(options.settle_s);
  }
}

ApproachResult Approach(robot::Robot& robot, ObjectObserver& observer, const ServoSetup& setup,
                        const ApproachOptions& options, const LearnedCorrection* correction,
                        const CancellationToken& cancel, ProgressSink& progress) {
  ThrowIfProblems("approach options", options.Validate());
  ApproachResult result;
  PbvsOptions pbvs = options.pbvs;
  pbvs.position_only = true;  // Figure 67 d: the orientation is corrected once, at the end
  const int n = options.support_points;
  const double total_steps = n + 1.0;
  auto fail = [&](ApproachStatus status, std::string message) {
    SafeStop(robot);
    result.status = status;
    result.message = std::move(message);
    return result;
  };
  std::optional<Pose> previous;
  for (int i = 0; i < n; ++i) {
    if (cancel.IsCancelled()) return fail(ApproachStatus::kCancelled, "cancelled; robot stopped");
    const double offset_mm =
        n == 1 ? options.start_offset_mm
               : options.start_offset_mm +
                     (options.end_offset_mm - options.start_offset_mm) * i / (n - 1.0);
    SubProgress sub(progress, i / total_steps, (i + 1) / total_steps);
    sub.Report(0.0, "support point " + std::to_string(i + 1) + " of " + std::to_string(n));
    SupportPoint sp;
    sp.index = i;
    sp.offset_m = MFromMm(offset_mm);
    sp.servo =
        ServoToOffset(robot, observer, setup, sp.offset_m, i == 0, pbvs, previous, cancel, sub);
    for (const ServoIteration& it : sp.servo.iterations) {
      sp.detection_s += it.sighting.seconds;
      sp.motion_s += it.motion_s;
    }
    result.motion_s += sp.motion_s;
    result.compute_s += sp.detection_s;
    const ServoStatus status = sp.servo.status;
    const std::string servo_message = sp.servo.message;
    if (!sp.servo.reached()) {
      result.support_points.push_back(std::move(sp));
      result.servo_status = status;
      const std::string where = "support point " + std::to_string(i + 1) + " of " +
                                std::to_string(n) + " (offset " + Fixed(offset_mm, 1) +
                                " mm): " + servo_message;
      if (status == ServoStatus::kCancelled) return fail(ApproachStatus::kCancelled, where);
      if (status == ServoStatus::kRobotRefused) return fail(ApproachStatus::kRobotRefused, where);
      return fail(ApproachStatus::kServoFailed, where);
    }
    const ServoIteration& last = sp.servo.iterations.back();
    sp.base_from_object = last.base_from_object;
    sp.covariance = last.sighting.covariance;
    sp.markers_used = last.sighting.markers_used;
    sp.base_from_flange = Tagged(robot.BaseFromFlange(), Frame::Base(), Frame::Flange());
    previous = sp.base_from_object;
    result.support_points.push_back(std::move(sp));
  }
  // Extrapolation of base_from_object to offset 0 (Eq. 93–95 and beyond).
  const auto started = std::chrono::steady_clock::now();
  std::vector<ExtrapolationSample> samples;
  for (const SupportPoint& sp : result.support_points) {
    samples.push_back({sp.offset_m, sp.base_from_object, sp.covariance, sp.markers_used});
  }
  result.extrapolation = Extrapolate(samples, options.extrapolation, correction);
  result.compute_s +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (!result.extrapolation.ok) {
    return fail(ApproachStatus::kExtrapolationFailed,
                "the extrapolation failed: " + result.extrapolation.message);
  }
  progress.Report(n / total_steps, "final move");
  // Figure 67 e: position and orientation from the extrapolated pose, with respect to the TCS.
  const Pose target =
      InitialTarget(setup, MFromMm(options.final_offset_mm), result.extrapolation.base_from_object);
  Pose command;
  try {
    command = CommandFor(robot, setup.kinematics, target);
  } catch (const std::runtime_error& e) {
    return fail(ApproachStatus::kRobotRefused, e.what());
  }
  result.final_command = Tagged(command, Frame::Base(), Frame::Flange());
  if (!options.final_move) {
    result.status = ApproachStatus::kDone;
    result.message = "extrapolated (" + result.extrapolation.message + "); no final move";
    progress.Report(1.0, "done");
    return result;
  }
  if (cancel.IsCancelled()) return fail(ApproachStatus::kCancelled, "cancelled; robot stopped");
  const MoveOutcome moved = SendMoves(robot, Segments(Bare(robot.BaseFromFlange()), Bare(command),
                                                      pbvs.max_segment_mm, pbvs.max_segment_deg));
  result.motion_s += moved.duration_s;
  if (RobotFailed(moved.status)) {
    return fail(ApproachStatus::kRobotRefused, "the robot refused the final move (" +
                                                   robot::ToString(moved.status) +
                                                   "): " + moved.message);
  }
  result.status = ApproachStatus::kDone;
  result.message =
      "approached over " + std::to_string(n) + " support points; " + result.extrapolation.message;
  progress.Report(1.0, "done");
  return result;
}

}  // namespace waymark::servoing
