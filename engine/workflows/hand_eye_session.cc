// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/hand_eye_session.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/calibration/board_detection.h"
#include "engine/calibration/plate_detection.h"
#include "engine/calibration/stereo_perspective.h"
#include "engine/core/errors.h"
#include "engine/core/log.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/geometry/rotation.h"

namespace waymark::workflows {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
namespace {

void Prefixed(std::vector<std::string>& problems, const std::string& prefix,
              const std::vector<std::string>& more) {
  for (const std::string& p : more) problems.push_back(prefix + p);
}

std::vector<std::string> PlateProblems(const PlateDescription& plate) {
  switch (plate.kind) {
    case PlateKind::kChessboard:
      return plate.chessboard.Validate();
    case PlateKind::kCharuco:
      return plate.charuco.Validate();
    case PlateKind::kCircleMarks:
      break;
  }
  return plate.circle.Validate();
}

// Observes with the cameras: grab, detect the plate in both images, correct the circle marks.
class CameraObserver final : public HandEyeObserver {
 public:
  CameraObserver(CameraPair& cameras, const StereoRig& rig, const PlateDescription& plate,
                 const HandEyeSessionOptions& options)
      : cameras_(cameras),
        rig_(rig),
        plate_(plate),
        options_(options),
        left_boards_(plate, options.detection.board, options.detection.circle),
        right_boards_(plate, options.detection.board, options.detection.circle) {}

  bool Observe(HandEyeViewInput& view, std::string& why) override {
    FramePair pair = cameras_.Grab();
    if (plate_.kind == PlateKind::kCircleMarks) {
      PlateDetection l = DetectCirclePlate(pair.left, plate_.circle, options_.detection.circle);
      PlateDetection r = DetectCirclePlate(pair.right, plate_.circle, options_.detection.circle);
      if (!l.found || !r.found) {
        why = !l.found ? "left image: " + l.message : "right image: " + r.message;
        return false;
      }
      if (options_.correct_perspective) CorrectStereoMarkCentres(rig_, plate_.circle, l, r);
      view.left = l.ToObservation();
      view.right = r.ToObservation();
    } else {
      const BoardDetection l = left_boards_.Detect(pair.left);
      const BoardDetection r = right_boards_.Detect(pair.right);
      if (!l.found || !r.found) {
        why = !l.found ? "left image: " + l.message : "right image: " + r.message;
        return false;
      }
      view.left = l.observation;
      view.right = r.observation;
    }
    if (options_.keep_images) view.left_image = std::move(pair.left);
    return true;
  }

 private:
  CameraPair& cameras_;
  const StereoRig& rig_;
  const PlateDescription& plate_;
  const HandEyeSessionOptions& options_;
  // One board detector per camera: a same-parity chessboard keeps the previous pose's
  // orientation (board_detection.h PlateDetector).
  PlateDetector left_boards_;
  PlateDetector right_boards_;
};

std::string SizeText(int w, int h) { return std::to_string(w) + " x " + std::to_string(h); }

// The robot-pose refinement's loop residual at the flange (Eq. 85): E_i =
// base_from_flange_i^-1 * Z * camera_from_plate_i^-1 * X^-1 (wrist-axis tilt removed when
// estimated), RMS over the accepted views, mm and degrees.
std::pair<double, double> RobotLoopRms(const HandEyeSessionResult& r) {
  const HandEyeResult& c = r.calibration;
  const Pose x = c.flange_from_camera.WithFrames({}, {});
  const Pose z = c.base_from_plate.WithFrames({}, {});
  double sum_t2 = 0.0, sum_r2 = 0.0;
  int n = 0;
  for (const HandEyeSessionView& v : r.views) {
    if (!v.accepted || !v.camera_from_plate) continue;
    // With identified kinematics X and Z belong to FK(joints), not to the reported pose.
    const Pose flange = r.kinematics_identified && v.joints
                            ? robot::Ur10Kinematics(r.kinematics).BaseFromFlange(*v.joints)
                            : v.base_from_flange;
    Pose e = flange.WithFrames({}, {}).inverse() * z *
             v.camera_from_plate->WithFrames({}, {}).inverse() * x.inverse();
    if (c.wrist_axis_tilt_deg && !r.kinematics_identified) {
      const Eigen::Matrix3d rz6 =
          Eigen::AngleAxisd(v.joint6_rad.value_or(0.0), Eigen::Vector3d::UnitZ())
              .toRotationMatrix();
      const Eigen::Vector3d t(RadFromDeg(c.wrist_axis_tilt_deg->x()),
                              RadFromDeg(c.wrist_axis_tilt_deg->y()), 0.0);
      e = Pose(rz6.transpose() * RotationFromRotationVector(t) * rz6, Eigen::Vector3d::Zero())
              .inverse() *
          e;
    }
    sum_t2 += std::pow(MmFromM(e.translation().norm()), 2);
    sum_r2 += std::pow(DegFromRad(RotationAngle(e.rotation())), 2);
    ++n;
  }
  if (n == 0) return {0.0, 0.0};
  return {std::sqrt(sum_t2 / n), std::sqrt(sum_r2 / n)};
}

// Eq. 87 per accepted view with the identified kinematics: Z^-1 * FK(q) * X * camera_from_plate,
// outliers flagged by hand_eye.h's rule (factor x median and 1 mm / 0.2 deg).
void ChainErrorsWithKinematics(HandEyeSessionResult& r, const robot::Ur10Kinematics& kinematics,
                               double outlier_factor) {
  HandEyeResult& c = r.calibration;
  const Pose x = c.flange_from_camera.WithFrames({}, {});
  const Pose z_inv = c.base_from_plate.WithFrames({}, {}).inverse();
  c.chain_errors.clear();
  c.mean_chain_translation_mm = c.max_chain_translation_mm = 0.0;
  c.mean_chain_rotation_deg = c.max_chain_rotation_deg = 0.0;
  std::vector<double> t, rot;
  for (HandEyeSessionView& v : r.views) {
    v.chain.reset();
    if (!v.accepted || !v.camera_from_plate || !v.joints) continue;
    const Pose loop = z_inv * kinematics.BaseFromFlange(*v.joints).WithFrames({}, {}) * x *
                      v.camera_from_plate->WithFrames({}, {});
    ChainError e;
    e.pose = v.index;
    const Eigen::Vector3d d = loop.translation() * kMmPerM;
    e.translation_mm = d.norm();
    e.x_mm = d.x();
    e.y_mm = d.y();
    e.z_mm = d.z();
    e.rotation_deg = DegFromRad(RotationAngle(loop.rotation()));
    const Vector6d xyz_abg = loop.ToXyzMmEulerDeg();
    e.alpha_deg = xyz_abg[3];
    e.beta_deg = xyz_abg[4];
    e.gamma_deg = xyz_abg[5];
    c.chain_errors.push_back(e);
    t.push_back(e.translation_mm);
    rot.push_back(e.rotation_deg);
  }
  if (t.empty()) return;
  for (std::size_t k = 0; k < t.size(); ++k) {
    c.mean_chain_translation_mm += t[k] / t.size();
    c.mean_chain_rotation_deg += rot[k] / t.size();
    c.max_chain_translation_mm = std::max(c.max_chain_translation_mm, t[k]);
    c.max_chain_rotation_deg = std::max(c.max_chain_rotation_deg, rot[k]);
  }
  if (t.size() >= 4) {
    std::vector<double> ts = t, rs = rot;
    std::nth_element(ts.begin(), ts.begin() + ts.size() / 2, ts.end());
    std::nth_element(rs.begin(), rs.begin() + rs.size() / 2, rs.end());
    for (ChainError& e : c.chain_errors) {
      e.outlier =
          (e.translation_mm > outlier_factor * ts[ts.size() / 2] && e.translation_mm > 1.0) ||
          (e.rotation_deg > outlier_factor * rs[rs.size() / 2] && e.rotation_deg > 0.2);
    }
  }
  for (const ChainError& e : c.chain_errors) r.views[e.pose].chain = e;
}

// The kinematic identification from the accepted views (reported joints + measured plate pose),
// started at the hand-eye's X and Z. Applied to the result when it predicts the held-out views
// better than the nominal kinematics (or when nothing was held out).
void IdentifyInto(HandEyeSessionResult& r, const robot::DhParameters& nominal_dh,
                  const KinematicIdentificationOptions& options, double outlier_factor,
                  const CancellationToken& cancel) {
  std::vector<KinematicPose> poses;
  int without_joints = 0;
  for (const HandEyeSessionView& v : r.views) {
    if (!v.accepted || !v.camera_from_plate) continue;
    if (!v.joints) {
      ++without_joints;
      continue;
    }
    poses.push_back({*v.joints, v.camera_from_plate->WithFrames({}, {})});
  }
  KinematicIdentificationResult id;
  if (without_joints > 0) {
    id.status = KinematicIdentificationStatus::kInvalidInput;
    id.message = std::to_string(without_joints) +
                 " accepted views have no reported joints; the kinematic identification needs the "
                 "joints of every view (a live session records them)";
  } else {
    id = IdentifyKinematics(poses, nominal_dh, r.calibration.flange_from_camera,
                            r.calibration.base_from_plate, options, cancel);
  }
  const bool validated = id.IsUsable() && (id.held_out_poses.empty() ||
                                           id.held_out_after.rms_mm < id.held_out_before.rms_mm);
  if (validated) {
    r.kinematics_identified = true;
    r.kinematics = id.dh;
    r.nominal_kinematics_calibration = r.calibration;
    HandEyeResult& c = r.calibration;
    c.flange_from_camera = id.flange_from_camera;
    c.base_from_plate = id.base_from_plate;
    c.flange_from_camera_std = id.flange_from_camera_std;
    c.base_from_plate_std = id.base_from_plate_std;
    ChainErrorsWithKinematics(r, id.Kinematics(), outlier_factor);
  }
  r.identification = std::move(id);
}

// Verdict on the kinematic identification: applied (with its evidence), not applied (why).
void JudgeKinematics(const HandEyeSessionResult& r, Verdict& verdict) {
  const KinematicIdentificationResult& id = *r.identification;
  const std::string source =
      "issue 15 kinematic identification (kinematic_identification.h): held-out views' loop "
      "error (Eq. 85) with the identified vs the nominal kinematics";
  if (!id.IsUsable()) {
    verdict.Add({VerdictLevel::kUsable, "handeye.kinematics", source, 0.0, 0.0, "",
                 "The robot kinematics were not identified (" + ToString(id.status) +
                     "): " + id.message + ". X and Z are those of the nominal kinematics."});
    return;
  }
  int estimated = 0;
  for (const IdentifiedDhParameter& p : id.parameters) estimated += p.estimated ? 1 : 0;
  const std::string evidence =
      std::to_string(estimated) + " DH parameters identified with X and Z from " +
      std::to_string(id.fit_poses.size() + id.held_out_poses.size()) + " views (condition number " +
      Fixed(id.condition_number, 0) +
      (id.numerically_fixed.empty() ? std::string()
                                    : ", " + std::to_string(id.numerically_fixed.size()) +
                                          " more held at nominal for lack of excitation") +
      ")";
  if (id.held_out_poses.empty()) {
    verdict.Add({VerdictLevel::kGood, "handeye.kinematics", source, id.final_fit.rms_mm, 0.0, "mm",
                 evidence + "; no views were held out for validation. Loop error " +
                     Fixed(id.final_fit.rms_mm, 3) +
                     " mm RMS. X and Z belong to the identified "
                     "kinematics: use them together."});
    return;
  }
  const std::string held_out = "held-out views' loop error " + Fixed(id.held_out_before.rms_mm, 3) +
                               " mm / " + Fixed(id.held_out_before.rms_deg, 4) +
                               " deg RMS with the nominal "
                               "kinematics, " +
                               Fixed(id.held_out_after.rms_mm, 3) + " mm / " +
                               Fixed(id.held_out_after.rms_deg, 4) + " deg identified";
  if (r.kinematics_identified) {
    verdict.Add({VerdictLevel::kGood, "handeye.kinematics", source, id.held_out_after.rms_mm,
                 id.held_out_before.rms_mm, "mm",
                 evidence + "; " + held_out +
                     ". X and Z belong to the identified kinematics: use them together."});
  } else {
    verdict.Add({VerdictLevel::kUsable, "handeye.kinematics", source, id.held_out_after.rms_mm,
                 id.held_out_before.rms_mm, "mm",
                 evidence + ", but the " + held_out +
                     ": no better, so the nominal kinematics are kept. Add views that move every "
                     "joint more."});
  }
}

}  // namespace

std::string ToString(HandEyeSessionStatus status) {
  switch (status) {
    case HandEyeSessionStatus::kOk:
      return "ok";
    case HandEyeSessionStatus::kPlateNotFoundAtStart:
      return "plate not found at the start pose";
    case HandEyeSessionStatus::kPlanFailed:
      return "no calibration poses";
    case HandEyeSessionStatus::kSolveFailed:
      return "calibration failed";
    case HandEyeSessionStatus::kCancelled:
      return "cancelled";
    case HandEyeSessionStatus::kRobotFailed:
      return "robot failure";
  }
  return "unknown";
}

std::vector<std::string> HandEyeVerdictRules::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(good_poses >= 3, "good_poses", good_poses, "must be >= 3");
  check(min_axis_spread_deg >= 0.0 && min_axis_spread_deg <= 90.0, "min_axis_spread_deg",
        min_axis_spread_deg, "must be within [0, 90]");
  check(max_chain_outliers >= 0, "max_chain_outliers", max_chain_outliers, "must be >= 0");
  check(robot_loop_factor > 0.0, "robot_loop_factor", robot_loop_factor, "must be > 0");
  return problems;
}

std::vector<std::string> HandEyeSessionOptions::Validate() const {
  std::vector<std::string> problems;
  Prefixed(problems, "plan.", plan.Validate());
  Prefixed(problems, "solve.", solve.Validate());
  Prefixed(problems, "detection.board.", detection.board.Validate());
  Prefixed(problems, "detection.circle.", detection.circle.Validate());
  Prefixed(problems, "rules.", rules.Validate());
  Prefixed(problems, "identification.", identification.Validate());
  for (const std::string& p : nominal_dh.Validate()) problems.push_back("nominal_dh." + p);
  const ProblemCollector check{problems};
  check(settle_s >= 0.0 && settle_s <= 60.0, "settle_s", settle_s, "must be within [0, 60] s");
  return problems;
}

HandEyeSession::HandEyeSession(StereoRig rig, PlateDescription plate, HandEyeSessionOptions options)
    : rig_(std::move(rig)), plate_(std::move(plate)), options_(std::move(options)) {
  ThrowIfProblems("hand-eye session options", options_.Validate());
  ThrowIfProblems("hand-eye session plate " + plate_.name(), PlateProblems(plate_));
}

HandEyeSessionResult HandEyeSession::RunLive(robot::Robot& robot, CameraPair& cameras,
                                             const HandEyeRobotSetup& setup,
                                             const CancellationToken& cancel,
                                             ProgressSink& progress) {
  if (cameras.Width() != rig_.left().width() || cameras.Height() != rig_.left().height()) {
    ThrowBadInput("the cameras deliver " + SizeText(cameras.Width(), cameras.Height()) +
                  " images, but the stereo calibration is for " +
                  SizeText(rig_.left().width(), rig_.left().height()) +
                  "; calibrate the stereo pair at this resolution first");
  }
  CameraObserver observer(cameras, rig_, plate_, options_);
  return RunLive(robot, observer, setup, cancel, progress);
}

HandEyeSessionResult HandEyeSession::RunLive(robot::Robot& robot, HandEyeObserver& observer,
                                             const HandEyeRobotSetup& setup,
                                             const CancellationToken& cancel,
                                             ProgressSink& progress) {
  Require(static_cast<bool>(setup.wait), "hand-eye session needs a wait function");
  HandEyeSessionResult result;
  result.plate_name = plate_.name();
  const auto cancelled = [&]() {
    robot.Stop();
    result.status = HandEyeSessionStatus::kCancelled;
    result.message =
        "cancelled after " + std::to_string(result.poses_visited) + " poses; the robot was stopped";
    return result;
  };
  try {
    if (cancel.IsCancelled()) return cancelled();
    // 1. Where is the plate? One observation from the start pose.
    progress.Report(0.0, "looking for the plate");
    HandEyeViewInput start;
    std::string why;
    if (!observer.Observe(start, why)) {
      result.status = HandEyeSessionStatus::kPlateNotFoundAtStart;
      result.message = "the plate is not visible from the start pose (" + why +
                       "). Move the robot so that both cameras see the whole plate, then start "
                       "again.";
      return result;
    }
    const auto camera_from_plate =
        PlatePoseFromStereo(rig_, plate_.Points(), start.left, start.right);
    if (!camera_from_plate) {
      result.status = HandEyeSessionStatus::kPlateNotFoundAtStart;
      result.message =
          "the plate's pose could not be measured from the start pose (fewer than 4 "
          "plate points in both images)";
      return result;
    }
    const Pose base_from_plate = robot.BaseFromFlange().WithFrames({}, {}) *
                                 setup.nominal_flange_from_camera.WithFrames({}, {}) *
                                 *camera_from_plate;
    // 2. Plan.
    result.plan = PlanHandEyePoses(setup.kinematics, robot.Joints(), base_from_plate,
                                   setup.nominal_flange_from_camera, options_.plan);
    if (!result.plan.ok) {
      result.status = HandEyeSessionStatus::kPlanFailed;
      result.message = result.plan.message;
      return result;
    }
    // 3. Drive, settle, grab, detect.
    std::vector<HandEyeViewInput> views;
    const int n = static_cast<int>(result.plan.poses.size());
    for (int k = 0; k < n; ++k) {
      if (cancel.IsCancelled()) return cancelled();
      progress.Report(0.05 + 0.8 * k / n,
                      "pose " + std::to_string(k + 1) + " of " + std::to_string(n));
      const robot::MoveResult move = robot.MoveJ(result.plan.poses[k].joints);
      ++result.poses_visited;
      const std::string pose_name = "pose " + std::to_string(k + 1);
      if (move.status == robot::MoveStatus::kRefusedUnsafe ||
          move.status == robot::MoveStatus::kRefusedNotReady) {
        robot.Stop();
        result.status = HandEyeSessionStatus::kRobotFailed;
        result.message = "the robot refused " + pose_name + ": " + move.message;
        return result;
      }
      HandEyeViewInput view;
      if (!move.Moved() && move.status != robot::MoveStatus::kIgnoredTooSmall) {
        result.skipped.push_back(pose_name + ": " + move.message);
        view.base_from_flange = robot.BaseFromFlange();
        view.rejection = "the robot did not reach the pose: " + move.message;
        views.push_back(std::move(view));
        continue;
      }
      setup.wait(options_.settle_s);
      if (cancel.IsCancelled()) return cancelled();
      view.base_from_flange = robot.BaseFromFlange();
      view.joint6_rad = robot.Joints()[5];
      view.joints = robot.Joints();
      if (!observer.Observe(view, why)) {
        result.skipped.push_back(pose_name + ": " + why);
        view.left = {};
        view.right = {};
        view.rejection = why;
      } else {
        ++result.poses_with_plate;
      }
      views.push_back(std::move(view));
    }
    // 4. Solve.
    if (cancel.IsCancelled()) return cancelled();
    SubProgress solve_progress(progress, 0.85, 1.0);
    SolveInto(std::move(views), result, cancel, solve_progress, setup.kinematics.dh());
    std::ostringstream m;
    m << result.poses_with_plate << " of " << n << " poses used; " << result.calibration.message;
    result.message = m.str();
    LogInfo("workflows", "hand-eye session: " + result.message);
    return result;
  } catch (const Cancelled&) {
    return cancelled();
  } catch (const EnvironmentError&) {
    robot.Stop();  // camera or robot lost: never leave the robot moving
    throw;
  }
}

HandEyeSessionResult HandEyeSession::RunCapture(const std::filesystem::path& directory,
                                                const CancellationToken& cancel,
                                                ProgressSink& progress) {
  const CaptureManifest manifest = LoadCaptureManifest(directory);
  const std::string manifest_file = (directory / kCaptureManifestName).string();
  if (manifest.kind != CaptureKind::kHandEye) {
    ThrowBadInput(manifest_file + ": kind: expected \"handeye\" (views with robot poses), got \"" +
                  ToString(manifest.kind) + "\"; a stereo capture has no robot poses");
  }
  for (std::size_t i = 0; i < manifest.views.size(); ++i) {
    if (!manifest.views[i].base_from_flange) {
      ThrowBadInput(manifest_file + ": views[" + std::to_string(i) +
                    "].base_from_flange: missing (a hand-eye capture needs the robot pose of "
                    "every view)");
    }
  }
  // The stereo calibration must be of this image size: checked on the first image before the
  // whole capture is detected (the capture's own check keeps every image at one size).
  {
    CaptureManifest first = manifest;
    first.views.resize(1);
    const CaptureDetections d =
        DetectCapture(directory, first, plate_, CaptureCameras::kLeft, options_.detection, cancel);
    if (d.width != rig_.left().width() || d.height != rig_.left().height()) {
      ThrowBadInput((directory / manifest.views[0].left).string() + ": image is " +
                    SizeText(d.width, d.height) + ", but the stereo calibration is for " +
                    SizeText(rig_.left().width(), rig_.left().height()) +
                    " images; use the stereo calibration of the cameras that took this capture");
    }
  }
  SubProgress detect_progress(progress, 0.0, 0.6);
  const CaptureDetections d = DetectCapture(directory, manifest, plate_, CaptureCameras::kBoth,
                                            options_.detection, cancel, detect_progress);
  std::vector<HandEyeViewInput> views;
  for (std::size_t i = 0; i < manifest.views.size(); ++i) {
    HandEyeViewInput view;
    view.base_from_flange = *manifest.views[i].base_from_flange;
    view.left_file = directory / manifest.views[i].left;
    if (!d.left[i].found || !d.right[i].found) {
      view.rejection = !d.left[i].found ? "left image: " + d.left[i].message
                                        : "right image: " + d.right[i].message;
    } else if (plate_.kind == PlateKind::kCircleMarks && options_.correct_perspective) {
      PlateDetection l = d.left_circle[i];
      PlateDetection r = d.right_circle[i];
      CorrectStereoMarkCentres(rig_, plate_.circle, l, r);
      view.left = l.ToObservation();
      view.right = r.ToObservation();
    } else {
      view.left = d.left[i].observation;
      view.right = d.right[i].observation;
    }
    views.push_back(std::move(view));
  }
  HandEyeSessionResult result;
  result.plate_name = plate_.name();
  result.poses_visited = static_cast<int>(views.size());
  for (const HandEyeViewInput& v : views) {
    if (v.rejection.empty()) ++result.poses_with_plate;
  }
  SubProgress solve_progress(progress, 0.6, 1.0);
  SolveInto(std::move(views), result, cancel, solve_progress, options_.nominal_dh);
  result.message = std::to_string(result.poses_with_plate) + " of " +
                   std::to_string(manifest.views.size()) +
                   " views with the plate in both images; " + result.calibration.message;
  return result;
}

HandEyeSessionResult HandEyeSession::Solve(std::vector<HandEyeViewInput> views,
                                           const CancellationToken& cancel,
                                           ProgressSink& progress) {
  HandEyeSessionResult result;
  result.plate_name = plate_.name();
  result.poses_visited = static_cast<int>(views.size());
  for (HandEyeViewInput& v : views) {
    if (v.rejection.empty() && (v.left.point_ids.empty() || v.right.point_ids.empty())) {
      v.rejection = "plate not seen in both images";
    }
    if (v.rejection.empty()) ++result.poses_with_plate;
  }
  SolveInto(std::move(views), result, cancel, progress, options_.nominal_dh);
  result.message = std::to_string(result.poses_with_plate) + " of " +
                   std::to_string(result.poses_visited) + " views used; " +
                   result.calibration.message;
  return result;
}

void HandEyeSession::SolveInto(std::vector<HandEyeViewInput> views, HandEyeSessionResult& result,
                               const CancellationToken& cancel, ProgressSink& progress,
                               const robot::DhParameters& nominal_dh) {
  const std::vector<Eigen::Vector3d> points = plate_.Points();
  std::vector<HandEyePose> samples;
  std::vector<int> view_of_sample;
  result.views.clear();
  for (std::size_t i = 0; i < views.size(); ++i) {
    HandEyeViewInput& in = views[i];
    HandEyeSessionView v;
    v.index = static_cast<int>(i);
    v.base_from_flange = in.base_from_flange;
    v.joint6_rad = in.joint6_rad;
    v.joints = in.joints;
    v.left = std::move(in.left);
    v.right = std::move(in.right);
    v.rejection = std::move(in.rejection);
    v.left_image = std::move(in.left_image);
    v.left_file = std::move(in.left_file);
    if (v.rejection.empty()) {
      v.camera_from_plate = PlatePoseFromStereo(rig_, points, v.left, v.right);
      HandEyePose sample;
      sample.base_from_flange = v.base_from_flange;
      sample.joint6_rad = v.joint6_rad;
      sample.left = v.left;
      sample.right = v.right;
      samples.push_back(std::move(sample));
      view_of_sample.push_back(v.index);
    }
    result.views.push_back(std::move(v));
  }
  result.calibration = CalibrateHandEye(rig_, points, samples, options_.solve, cancel, progress);
  // Pose indices of the solve are sample indices: make them view indices.
  for (ChainError& e : result.calibration.chain_errors) e.pose = view_of_sample.at(e.pose);
  for (int& p : result.calibration.unusable_poses) p = view_of_sample.at(p);
  std::vector<Pose> used_flanges;
  for (int k = 0; k < static_cast<int>(view_of_sample.size()); ++k) {
    HandEyeSessionView& v = result.views[view_of_sample[k]];
    const bool unusable = std::find(result.calibration.unusable_poses.begin(),
                                    result.calibration.unusable_poses.end(),
                                    v.index) != result.calibration.unusable_poses.end();
    if (unusable || !v.camera_from_plate) {
      v.rejection = "plate not seen well enough (fewer than 4 plate points in both images)";
      continue;
    }
    if (!result.calibration.IsUsable()) {
      v.rejection = "the calibration failed: " + result.calibration.message;
      continue;
    }
    v.accepted = true;
    used_flanges.push_back(v.base_from_flange);
  }
  for (const ChainError& e : result.calibration.chain_errors) result.views[e.pose].chain = e;
  result.axis_spread_deg = MotionAxisSpreadDeg(used_flanges);
  result.kinematics = nominal_dh;
  if (options_.identify_kinematics && result.calibration.IsUsable()) {
    IdentifyInto(result, nominal_dh, options_.identification, options_.solve.outlier_factor,
                 cancel);
  }
  result.status = result.calibration.IsUsable() ? HandEyeSessionStatus::kOk
                                                : HandEyeSessionStatus::kSolveFailed;
  result.verdict = JudgeHandEye(result, options_.solve, options_.rules);
}

Verdict JudgeHandEye(const HandEyeSessionResult& r, const HandEyeOptions& solve,
                     const HandEyeVerdictRules& rules) {
  Verdict verdict;
  const HandEyeResult& c = r.calibration;
  if (!c.IsUsable()) {
    verdict.Add({VerdictLevel::kNotGoodEnough, "handeye.solve", "engine/calibration/hand_eye.h",
                 0.0, 0.0, "",
                 "The hand-eye calibration failed (" + ToString(c.status) + "): " + c.message});
    return verdict;
  }
  int used = 0;
  for (const HandEyeSessionView& v : r.views) used += v.accepted ? 1 : 0;
  if (used < rules.good_poses) {
    verdict.Add({VerdictLevel::kUsable, "handeye.good_poses",
                 "HandEyeVerdictRules::good_poses (thesis 5.7.2: 60 poses)", double(used),
                 double(rules.good_poses), "poses",
                 std::to_string(used) + " usable poses; " + std::to_string(rules.good_poses) +
                     " or more give a reliable result. Add poses."});
  } else {
    verdict.Add({VerdictLevel::kGood, "handeye.good_poses",
                 "HandEyeVerdictRules::good_poses (thesis 5.7.2: 60 poses)", double(used),
                 double(rules.good_poses), "poses",
                 std::to_string(used) + " usable poses: enough."});
  }
  if (r.axis_spread_deg < rules.min_axis_spread_deg) {
    verdict.Add({VerdictLevel::kUsable, "handeye.min_axis_spread_deg",
                 "thesis 4.5.1 (rotation axes of the motions must not be parallel)",
                 r.axis_spread_deg, rules.min_axis_spread_deg, "deg",
                 "The rotation axes of the motions spread only " + Fixed(r.axis_spread_deg, 1) +
                     " degrees (expected " + Fixed(rules.min_axis_spread_deg, 0) +
                     " or more): add poses that tilt the camera about a different axis."});
  } else {
    verdict.Add({VerdictLevel::kGood, "handeye.min_axis_spread_deg",
                 "thesis 4.5.1 (rotation axes of the motions must not be parallel)",
                 r.axis_spread_deg, rules.min_axis_spread_deg, "deg",
                 "The rotation axes of the motions spread " + Fixed(r.axis_spread_deg, 1) +
                     " degrees: good."});
  }
  verdict.Add({VerdictLevel::kGood, "handeye.chain_error_mm",
               "thesis Eq. 87 chain error (Table 35, real UR10: mean 0.91 / 0.51 / 1.71 mm)",
               c.mean_chain_translation_mm, c.max_chain_translation_mm, "mm",
               "Chain error (Eq. 87): mean " + Fixed(c.mean_chain_translation_mm, 3) + " mm / " +
                   Fixed(c.mean_chain_rotation_deg, 4) + " deg, max " +
                   Fixed(c.max_chain_translation_mm, 3) + " mm / " +
                   Fixed(c.max_chain_rotation_deg, 4) + " deg."});
  std::vector<std::string> outliers;
  for (const ChainError& e : c.chain_errors) {
    if (e.outlier) outliers.push_back(std::to_string(e.pose));
  }
  if (static_cast<int>(outliers.size()) > rules.max_chain_outliers) {
    verdict.Add({VerdictLevel::kUsable, "handeye.max_chain_outliers",
                 "thesis Eq. 87 chain error (outlier: above " + Fixed(solve.outlier_factor, 1) +
                     " x the median, 1 mm / 0.2 deg)",
                 double(outliers.size()), double(rules.max_chain_outliers), "poses",
                 std::to_string(outliers.size()) + " poses (views " + Join(outliers, ", ") +
                     ") do not fit the others: their robot pose may not belong to the image, or "
                     "the robot moved while grabbing. Repeat or remove them."});
  }
  if (solve.refine && c.refinement_used == HandEyeRefinement::kRobotPose) {
    const auto [rms_mm, rms_deg] = RobotLoopRms(r);
    const double limit_mm = rules.robot_loop_factor * std::sqrt(3.0) * solve.robot_sigma_mm;
    const double limit_deg = rules.robot_loop_factor * std::sqrt(3.0) * solve.robot_sigma_deg;
    const std::string source =
        "thesis Eq. 85 closed loop; HandEyeOptions::robot_sigma_mm / "
        "robot_sigma_deg (" +
        Fixed(solve.robot_sigma_mm, 2) + " mm / " + Fixed(solve.robot_sigma_deg, 2) +
        " deg per axis)";
    const std::string found = "The robot poses miss the closed loop by " + Fixed(rms_mm, 3) +
                              " mm / " + Fixed(rms_deg, 3) + " deg RMS at the flange";
    if (rms_mm > limit_mm) {
      verdict.Add(
          {VerdictLevel::kNotGoodEnough, "handeye.robot_loop_mm", source, rms_mm, limit_mm, "mm",
           found + ": far more than the robot's expected accuracy (at most " + Fixed(limit_mm, 2) +
               " mm). Check that each robot pose belongs to its image and that the "
               "stereo calibration is valid."});
    } else if (rms_deg > limit_deg) {
      verdict.Add({VerdictLevel::kNotGoodEnough, "handeye.robot_loop_deg", source, rms_deg,
                   limit_deg, "deg",
                   found + ": far more than the robot's expected accuracy (at most " +
                       Fixed(limit_deg, 2) +
                       " deg). Check that each robot pose belongs to its image and that the "
                       "stereo calibration is valid."});
    } else {
      verdict.Add({VerdictLevel::kGood, "handeye.robot_loop_mm", source, rms_mm, limit_mm, "mm",
                   found + ": consistent with the robot's absolute accuracy; that error, not the "
                           "cameras, limits the hand-eye result."});
    }
  }
  if (solve.refine && c.refinement_used == HandEyeRefinement::kImageSpace &&
      c.rms_px > solve.max_image_rms_px) {
    verdict.Add({VerdictLevel::kUsable, "handeye.max_image_rms_px",
                 "HandEyeOptions::max_image_rms_px (stereo noise about 0.1 px)", c.rms_px,
                 solve.max_image_rms_px, "px",
                 "Image residuals " + Fixed(c.rms_px, 3) +
                     " px are larger than the stereo noise "
                     "explains (" +
                     Fixed(solve.max_image_rms_px, 2) +
                     " px): check the stereo calibration and that the robot had settled before "
                     "each grab."});
  }
  if (solve.estimate_wrist_axis_tilt && !c.wrist_axis_tilt_deg) {
    verdict.Add({VerdictLevel::kGood, "handeye.wrist_axis_tilt", "HandEyeOptions", 0.0, 0.0, "",
                 "The wrist-axis tilt was not estimated: not every pose has its joint-6 angle."});
  }
  if (r.identification) JudgeKinematics(r, verdict);
  const int not_seen = static_cast<int>(r.views.size()) - used;
  if (not_seen > 0) {
    verdict.Add({VerdictLevel::kGood, "handeye.views_left_out", "session", double(not_seen), 0.0,
                 "views",
                 std::to_string(not_seen) + " of " + std::to_string(r.views.size()) +
                     " views were left out (the plate was not seen well enough in both images; "
                     "see the per-view list)."});
  }
  return verdict;
}

std::string HandEyeSessionResult::Report() const {
  std::ostringstream out;
  out << "Hand-eye calibration: " << views.size() << " robot poses, plate " << plate_name << "\n";
  for (const HandEyeSessionView& v : views) {
    if (!v.accepted) {
      out << "view " << v.index;
      if (!v.left_file.empty()) out << " (" << v.left_file.filename().string() << ")";
      out << ": not used: " << v.rejection << "\n";
    }
  }
  if (!IsUsable()) {
    out << "\nHand-eye calibration failed (" << ToString(status) << "): " << message << "\n";
    return out.str();
  }
  const HandEyeResult& r = calibration;
  const Vector6d x = r.flange_from_camera.ToXyzMmEulerDeg();
  const Vector6d x_thesis = r.flange_from_camera.inverse().ToXyzMmEulerDeg();
  out << "\nflange_from_camera: x/y/z " << Fixed(x[0], 3) << " / " << Fixed(x[1], 3) << " / "
      << Fixed(x[2], 3) << " mm, a/b/g " << Fixed(x[3], 4) << " / " << Fixed(x[4], 4) << " / "
      << Fixed(x[5], 4) << " deg (initial: " << r.initial_method
      << ", refinement: " << ToString(r.refinement_used) << ")\n"
      << "camera_from_flange (as Table 34): " << Fixed(x_thesis[0], 2) << ", "
      << Fixed(x_thesis[1], 2) << ", " << Fixed(x_thesis[2], 2) << " mm, " << Fixed(x_thesis[3], 2)
      << ", " << Fixed(x_thesis[4], 2) << ", " << Fixed(x_thesis[5], 2) << " deg\n"
      << "Chain error (Eq. 87): mean " << Fixed(r.mean_chain_translation_mm, 3) << " mm / "
      << Fixed(r.mean_chain_rotation_deg, 4) << " deg, max " << Fixed(r.max_chain_translation_mm, 3)
      << " mm / " << Fixed(r.max_chain_rotation_deg, 4) << " deg; reprojection RMS "
      << Fixed(r.rms_px, 3) << " px\n";
  out << "| view | chain [mm] | chain [deg] | status |\n|---|---|---|---|\n";
  for (const ChainError& e : r.chain_errors) {
    out << "| " << e.pose << " | " << Fixed(e.translation_mm, 3) << " | "
        << Fixed(e.rotation_deg, 4) << " | " << (e.outlier ? "OUTLIER" : "ok") << " |\n";
  }
  return out.str();
}

}  // namespace waymark::workflows
