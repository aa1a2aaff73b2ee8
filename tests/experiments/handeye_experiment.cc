// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/handeye_experiment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>

#include "engine/calibration/plate_detection.h"
#include "engine/calibration/stereo_perspective.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/geometry/line_fit.h"
#include "engine/geometry/statistics.h"
#include "engine/markers/stereo_pose.h"
#include "engine/sim/simulated_camera_pair.h"
#include "engine/workflows/hand_eye_session.h"
#include "tests/experiments/marker_kits.h"
#include "tests/experiments/sim_cell.h"
#include "tests/experiments/stereo_accuracy_experiment.h"

namespace waymark::experiments {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
using namespace waymark::workflows;    // HandEyeSession
namespace {

using nlohmann::json;

// The mechanical drawing's hand-eye: a few mm / degrees off the truth (^cT_f, Table 34 style).
Pose NominalFlangeFromCamera() {
  Vector6d nominal;
  nominal << 70.0, 122.0, -55.0, 12.0, -8.5, 3.0;
  return Pose::FromXyzMmEulerDeg(nominal).inverse();
}

std::string Fmt(const char* format, double a) {
  char text[64];
  std::snprintf(text, sizeof(text), format, a);
  return text;
}

// Ground truth and observations of one simulated cell. `rig` is the stereo calibration the
// measurements use (estimated or the true rig); projections go through the true cameras.
class PlateObserver final : public HandEyeObserver {
 public:
  PlateObserver(SimCell& cell, const StereoRig& rig, ObservationMode mode, double noise_px,
                std::uint64_t seed)
      : cell_(cell), rig_(rig), mode_(mode), noise_px_(noise_px), rng_(seed * 7919 + 17) {}

  // The plate's true pose in the robot base frame.
  Pose TrueBaseFromPlate() const {
    return cell_.scenario.world_from_base.WithFrames({}, {}).inverse() *
           cell_.scenario.workstation.patterns.front().world_from_plane.WithFrames({}, {});
  }
  // Where the left camera really is, relative to the plate, now.
  Pose TrueCameraFromPlate() const {
    const Pose base_from_camera = cell_.robot->TrueBaseFromFlange().WithFrames({}, {}) *
                                  cell_.scenario.rig.flange_from_camera.WithFrames({}, {});
    return base_from_camera.inverse() * TrueBaseFromPlate();
  }

  // The session's observer (projected mode).
  bool Observe(HandEyeViewInput& view, std::string& why) override {
    return ObserveMarks(view.left, view.right, why);
  }

  // Plate marks in both images (perspective-corrected when rendered). False with `why` when the
  // plate is not seen in one of the images.
  bool ObserveMarks(PlateObservation& left, PlateObservation& right, std::string& why) {
    if (mode_ == ObservationMode::kProjected) {
      const Pose c = TrueCameraFromPlate();
      left = Project(cell_.rig.left(), c);
      right = Project(cell_.rig.right(), cell_.rig.right_from_left().WithFrames({}, {}) * c);
      const int all = plate_.MarkCount();
      if (static_cast<int>(left.point_ids.size()) < all ||
          static_cast<int>(right.point_ids.size()) < all) {
        why = "plate not fully inside both images";
        return false;
      }
      return true;
    }
    const FramePair pair = cell_.cameras->Grab();
    PlateDetection l = DetectCirclePlate(pair.left, plate_);
    PlateDetection r = DetectCirclePlate(pair.right, plate_);
    if (!l.found || !r.found) {
      why = !l.found ? "left image: " + l.message : "right image: " + r.message;
      return false;
    }
    CorrectStereoMarkCentres(rig_, plate_, l, r);  // as HandEyeSession does
    left = l.ToObservation();
    right = r.ToObservation();
    return true;
  }

  const CirclePlate& plate() const { return plate_; }
  const StereoRig& rig() const { return rig_; }

 private:
  PlateObservation Project(const CameraModel& camera, const Pose& camera_from_plate) {
    std::normal_distribution<double> noise(0.0, noise_px_);
    PlateObservation obs;
    const auto marks = plate_.MarkCentres();
    for (std::size_t i = 0; i < marks.size(); ++i) {
      const auto pixel = camera.Project(camera_from_plate * marks[i]);
      if (!pixel || !camera.Contains(*pixel)) continue;
      obs.point_ids.push_back(static_cast<int>(i));
      obs.pixels.push_back(*pixel + Eigen::Vector2d(noise(rng_), noise(rng_)));
    }
    return obs;
  }

  SimCell& cell_;
  const StereoRig& rig_;
  ObservationMode mode_;
  double noise_px_;
  std::mt19937_64 rng_;
  CirclePlate plate_;
};

HandEyeSessionOptions SessionOptions(const HandEyeExperimentOptions& o, int poses) {
  HandEyeSessionOptions s;
  s.plan.pose_count = poses;
  s.plan.candidates = std::max(800, 10 * poses);
  s.plan.max_roll_deg = o.max_roll_deg;
  s.plan.min_tilt_deg = o.min_tilt_deg;
  s.plan.max_tilt_deg = o.max_tilt_deg;
  s.solve.estimate_wrist_axis_tilt = o.estimate_wrist_axis_tilt;
  s.identify_kinematics = o.identify_kinematics;
  return s;
}

// The automatic hand-eye calibration through HandEyeSession: rendered images through the
// simulated cameras, or projected marks through the observer.
HandEyeSessionResult Calibrate(SimCell& cell, PlateObserver& observer,
                               const HandEyeExperimentOptions& o, int poses) {
  PlateDescription plate;
  plate.kind = PlateKind::kCircleMarks;
  plate.circle = observer.plate();
  HandEyeSession session(observer.rig(), plate, SessionOptions(o, poses));
  const HandEyeRobotSetup setup{NominalFlangeFromCamera(), robot::Ur10Kinematics{},
                                [&cell](double s) { cell.robot->AdvanceClock(s); }};
  if (o.images == ObservationMode::kProjected) return session.RunLive(*cell.robot, observer, setup);
  return session.RunLive(*cell.robot, *cell.cameras, setup);
}

}  // namespace

workflows::HandEyeSessionResult CalibrateCellHandEye(SimCell& cell, const StereoRig& rig,
                                                     ObservationMode mode, int poses,
                                                     std::uint64_t seed,
                                                     double projected_noise_px) {
  HandEyeExperimentOptions o;
  o.images = mode;
  o.projected_noise_px = projected_noise_px;
  PlateObserver observer(cell, rig, mode, projected_noise_px, seed);
  return Calibrate(cell, observer, o, poses);
}

namespace {

// The stereo calibration of a cell's cameras, estimated end to end: `views` placements of the
// calibration plate (those of the stereo-accuracy experiment, every one fully in view) rendered
// with the cell's scenario, detected, calibrated with two rounds of perspective correction.
struct EstimatedRig {
  StereoRig rig;
  json report;  // views, RMS, errors against the true rig
};

EstimatedRig EstimateRig(const SimCell& cell, int views, std::uint64_t seed) {
  StereoAccuracyOptions so;
  so.scenario = cell.scenario;
  so.views = views;
  so.seed = seed;
  const PlateScene scene = MakePlateScene(cell.scenario);
  const std::vector<Pose> placements = CalibrationPlacements(so);
  Pose world_from_left = Pose::Identity();
  sim::SimulatedCameraPair cameras(scene.scenario, [&world_from_left] { return world_from_left; });
  cameras.Open();
  std::vector<PlateDetection> left, right;
  for (const Pose& left_from_plate : placements) {
    world_from_left = WorldFromPlate() * left_from_plate.inverse();
    const FramePair pair = cameras.Grab();
    PlateDetection l = DetectCirclePlate(pair.left, scene.plate);
    PlateDetection r = DetectCirclePlate(pair.right, scene.plate);
    if (!l.found || !r.found) continue;
    left.push_back(std::move(l));
    right.push_back(std::move(r));
  }
  const StereoCalibrationResult calib = CalibrateWithPerspectiveCorrection(
      cameras.Width(), cameras.Height(), scene.plate, left, right, 2);
  Require(calib.IsUsable() && calib.rig.has_value(),
          "the stereo calibration of the simulated cameras failed: " + calib.message);
  EstimatedRig out;
  out.rig = *calib.rig;
  const PoseDifference d = Difference(out.rig.right_from_left().WithFrames({}, {}),
                                      cell.rig.right_from_left().WithFrames({}, {}));
  out.report = {
      {"views_rendered", placements.size()},
      {"views_detected", left.size()},
      {"rms_px", calib.rms_px},
      {"right_from_left_error_mm", MmFromM(d.translation_m)},
      {"right_from_left_error_deg", DegFromRad(d.rotation_rad)},
      {"left_fx_error_px", out.rig.left().Parameters()[0] - cell.rig.left().Parameters()[0]},
      {"right_fx_error_px", out.rig.right().Parameters()[0] - cell.rig.right().Parameters()[0]}};
  return out;
}

// The stereo calibration each row is given, estimated once per seed and resolution.
class RigChooser {
 public:
  explicit RigChooser(const HandEyeExperimentOptions& o) : o_(o) {}
  const StereoRig& Rig(const SimCell& cell, StereoSource source, std::uint64_t seed) {
    if (source == StereoSource::kTrueRig) return cell.rig;
    return Estimated(cell, seed).rig;
  }
  json Report(const SimCell& cell, StereoSource source, std::uint64_t seed) {
    if (source == StereoSource::kTrueRig) return {{"source", ToString(source)}};
    json j = Estimated(cell, seed).report;
    j["source"] = ToString(source);
    return j;
  }

 private:
  const EstimatedRig& Estimated(const SimCell& cell, std::uint64_t seed) {
    auto it = estimated_.find(seed);
    if (it == estimated_.end())
      it = estimated_.emplace(seed, EstimateRig(cell, o_.stereo_views, seed)).first;
    return it->second;
  }
  const HandEyeExperimentOptions& o_;
  std::map<std::uint64_t, EstimatedRig> estimated_;
};

SimCell MakeCell(const HandEyeExperimentOptions& o, bool perfect, std::uint64_t seed) {
  SimCellOptions cell_options;
  cell_options.width_px = o.width_px;
  cell_options.height_px = o.height_px;
  cell_options.perfect_robot = perfect;
  cell_options.seed = seed;
  return MakePlateCell(cell_options);
}

const char* RobotName(bool perfect) { return perfect ? "perfect" : "default"; }
const char* ShortName(StereoSource source) {
  return source == StereoSource::kEstimated ? "estimated" : "true rig (ref)";
}

// ---------------------------------------------------------------------------------------------
// Kinematic identification (issue 15): X before / after, against ground truth.

// Standard DH transform Rz(theta) Tz(d) Tx(a) Rx(alpha) (Eq. 43).
Pose DhTransform(double theta, double d, double a, double alpha) {
  const Eigen::Isometry3d t =
      Eigen::Isometry3d(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ())) *
      Eigen::Translation3d(0, 0, d) * Eigen::Translation3d(a, 0, 0) *
      Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX());
  return Pose(t);
}

// The X a camera on the flange can reach at best: the true X moved by the true robot's tool-side
// DH errors (theta_offset, d, a, alpha of joint 6), which no camera on the flange can see
// (kinematic_identification.h holds them at nominal).
Pose ReachableX(const robot::DhParameters& truth, const robot::DhParameters& nominal,
                const Pose& true_x) {
  return DhTransform(0.0, nominal.d[5], nominal.a[5], nominal.alpha[5]).inverse() *
         DhTransform(truth.theta_offset[5] - nominal.theta_offset[5], truth.d[5], truth.a[5],
                     truth.alpha[5]) *
         true_x.WithFrames({}, {});
}

struct PredictionStats {
  SampleStats flange_mm, flange_deg, camera_mm, camera_deg;
};

// Unseen joint configurations: the flange and the camera in the plate frame as a model predicts
// them (Z^-1 FK(q), Z^-1 FK(q) X) against the truth (settled, no repeatability error).
PredictionStats Predict(const SimCell& cell, const Pose& true_z,
                        const std::vector<robot::JointVector>& joints,
                        const robot::DhParameters& dh, const Pose& x, const Pose& z) {
  const robot::Ur10Kinematics kinematics(dh);
  const Pose x_true = cell.scenario.rig.flange_from_camera.WithFrames({}, {});
  std::vector<double> fm, fd, cm, cd;
  for (const robot::JointVector& q : joints) {
    const Pose flange =
        z.WithFrames({}, {}).inverse() * kinematics.BaseFromFlange(q).WithFrames({}, {});
    const Pose truth =
        true_z.inverse() * cell.robot->error_model().TrueBaseFromFlange(q).WithFrames({}, {});
    const PoseDifference df = Difference(flange, truth);
    const PoseDifference dc = Difference(flange * x.WithFrames({}, {}), truth * x_true);
    fm.push_back(MmFromM(df.translation_m));
    fd.push_back(DegFromRad(df.rotation_rad));
    cm.push_back(MmFromM(dc.translation_m));
    cd.push_back(DegFromRad(dc.rotation_rad));
  }
  return {Describe(fm), Describe(fd), Describe(cm), Describe(cd)};
}

json PredictionJson(const PredictionStats& p) {
  return {{"flange_in_plate_mm", {{"mean", p.flange_mm.mean}, {"max", p.flange_mm.max}}},
          {"flange_in_plate_deg", {{"mean", p.flange_deg.mean}, {"max", p.flange_deg.max}}},
          {"camera_in_plate_mm", {{"mean", p.camera_mm.mean}, {"max", p.camera_mm.max}}},
          {"camera_in_plate_deg", {{"mean", p.camera_deg.mean}, {"max", p.camera_deg.max}}}};
}

// Unseen poses: a second automatic pose plan (another seed) and the Table 36 grid (10 x 10,
// 20 mm, constant orientation) around the start pose, by nominal IK.
std::vector<robot::JointVector> UnseenJoints(const HandEyeSessionResult& r,
                                             const robot::JointVector& start, int count) {
  std::vector<robot::JointVector> joints;
  HandEyePosePlanOptions plan;
  plan.pose_count = count;
  plan.seed = 7777;
  const HandEyePosePlan p = PlanHandEyePoses(robot::Ur10Kinematics{}, start,
                                             r.calibration.base_from_plate.WithFrames({}, {}),
                                             NominalFlangeFromCamera(), plan);
  for (const PlannedPose& pp : p.poses) joints.push_back(pp.joints);
  const robot::Ur10Kinematics nominal;
  const Pose start_flange = nominal.BaseFromFlange(start);
  robot::JointVector previous = start;
  for (int row = 0; row < 10; ++row) {
    for (int col = 0; col < 10; ++col) {
      const Eigen::Vector3d offset((col - 4.5) * 0.02, (row - 4.5) * 0.02, 0.0);
      const Pose target(start_flange.rotation(), start_flange.translation() + offset, Frame::Base(),
                        Frame::Flange());
      const robot::NearestIkResult ik = nominal.NearestSolution(target, previous);
      if (ik.status != robot::IkStatus::kSolved) continue;
      previous = ik.solution.joints;
      joints.push_back(ik.solution.joints);
    }
  }
  return joints;
}

json KinematicsEvaluation(const SimCell& cell, const PlateObserver& observer,
                          const HandEyeSessionResult& r, const robot::JointVector& start,
                          StereoSource source, bool perfect, std::uint64_t seed, int poses,
                          std::ostringstream& md) {
  const KinematicIdentificationResult& id = *r.identification;
  json j = {{"status", ToString(id.status)},
            {"message", id.message},
            {"applied", r.kinematics_identified}};
  if (!id.IsUsable()) return j;
  const Pose x_true = cell.scenario.rig.flange_from_camera.WithFrames({}, {});
  const Pose z_true = observer.TrueBaseFromPlate();
  const HandEyeResult& before =
      r.nominal_kinematics_calibration ? *r.nominal_kinematics_calibration : r.calibration;
  const robot::DhParameters& truth = cell.robot->error_model().true_dh();
  const robot::DhParameters nominal = robot::DhParameters::NominalUr10();
  const Pose x_reach = ReachableX(truth, nominal, x_true);
  const PoseDifference d_before = Difference(before.flange_from_camera.WithFrames({}, {}), x_true);
  const PoseDifference d_after = Difference(id.flange_from_camera.WithFrames({}, {}), x_true);
  const PoseDifference d_reach = Difference(id.flange_from_camera.WithFrames({}, {}), x_reach);
  const PoseDifference floor = Difference(x_reach, x_true);
  const std::vector<robot::JointVector> unseen = UnseenJoints(r, start, 50);
  const PredictionStats p_before =
      Predict(cell, z_true, unseen, nominal, before.flange_from_camera, before.base_from_plate);
  const PredictionStats p_after =
      Predict(cell, z_true, unseen, id.dh, id.flange_from_camera, id.base_from_plate);
  int estimated = 0;
  for (const IdentifiedDhParameter& p : id.parameters) estimated += p.estimated ? 1 : 0;
  json params = json::array();
  const auto true_value = [&](const std::string& name) {
    const int joint = name[name.size() - 2] - '0';
    const std::string field = name.substr(0, name.find('['));
    if (field == "a") return truth.a[joint];
    if (field == "d") return truth.d[joint];
    if (field == "alpha") return truth.alpha[joint];
    return truth.theta_offset[joint];
  };
  for (const IdentifiedDhParameter& p : id.parameters) {
    params.push_back({{"name", p.name},
                      {"nominal", p.nominal},
                      {"identified", p.value},
                      {"std_dev", p.std_dev},
                      {"true", true_value(p.name)},
                      {"estimated", p.estimated},
                      {"held_because", p.held_because}});
  }
  j["x_error_nominal_kinematics_mm"] = MmFromM(d_before.translation_m);
  j["x_error_nominal_kinematics_deg"] = DegFromRad(d_before.rotation_rad);
  j["x_error_identified_mm"] = MmFromM(d_after.translation_m);
  j["x_error_identified_deg"] = DegFromRad(d_after.rotation_rad);
  j["x_error_vs_reachable_mm"] = MmFromM(d_reach.translation_m);
  j["x_error_vs_reachable_deg"] = DegFromRad(d_reach.rotation_rad);
  j["unobservable_tool_offset_mm"] = MmFromM(floor.translation_m);
  j["unobservable_tool_offset_deg"] = DegFromRad(floor.rotation_rad);
  j["x_std_mm"] = {
      MmFromM(id.flange_from_camera_std.size() == 6 ? id.flange_from_camera_std[3] : 0.0),
      MmFromM(id.flange_from_camera_std.size() == 6 ? id.flange_from_camera_std[4] : 0.0),
      MmFromM(id.flange_from_camera_std.size() == 6 ? id.flange_from_camera_std[5] : 0.0)};
  j["estimated_dh_parameters"] = estimated;
  j["rank"] = id.rank;
  j["estimated_count"] = id.estimated_count;
  j["condition_number"] = id.condition_number;
  j["numerically_fixed"] = id.numerically_fixed;
  j["held_out_loop_rms_mm"] = {{"nominal", id.held_out_before.rms_mm},
                               {"identified", id.held_out_after.rms_mm}};
  j["held_out_loop_rms_deg"] = {{"nominal", id.held_out_before.rms_deg},
                                {"identified", id.held_out_after.rms_deg}};
  j["unseen_poses"] = unseen.size();
  j["unseen_nominal"] = PredictionJson(p_before);
  j["unseen_identified"] = PredictionJson(p_after);
  j["dh"] = params;
  char line[800];
  std::snprintf(
      line, sizeof(line),
      "| %s | %s | %llu | %d | %.3f / %.4f | %.3f / %.4f | %.3f / %.4f | %.3f / %.4f | %d (%d) | "
      "%.0f | %.3f -> %.3f | %.3f -> %.3f (%.3f -> %.3f) | %.3f -> %.3f (%.3f -> %.3f) | %s |\n",
      ShortName(source), RobotName(perfect), static_cast<unsigned long long>(seed), poses,
      MmFromM(d_before.translation_m), DegFromRad(d_before.rotation_rad),
      MmFromM(d_after.translation_m), DegFromRad(d_after.rotation_rad),
      MmFromM(d_reach.translation_m), DegFromRad(d_reach.rotation_rad),
      MmFromM(floor.translation_m), DegFromRad(floor.rotation_rad), estimated,
      static_cast<int>(id.numerically_fixed.size()), id.condition_number, id.held_out_before.rms_mm,
      id.held_out_after.rms_mm, p_before.flange_mm.mean, p_after.flange_mm.mean,
      p_before.flange_mm.max, p_after.flange_mm.max, p_before.camera_mm.mean,
      p_after.camera_mm.mean, p_before.camera_mm.max, p_after.camera_mm.max,
      r.kinematics_identified ? "yes" : "no");
  md << line;
  return j;
}

// ---------------------------------------------------------------------------------------------
// Chain study (5.7.2, Tables 34/35).

json ChainRow(const HandEyeExperimentOptions& o, RigChooser& rigs, StereoSource source,
              bool perfect, std::uint64_t seed, int poses, std::ostringstream& md,
              std::ostringstream& kinematics_md) {
  SimCell cell = MakeCell(o, perfect, seed);
  const StereoRig& rig = rigs.Rig(cell, source, seed);
  PlateObserver observer(cell, rig, o.images, o.projected_noise_px, seed);
  const robot::JointVector start = cell.robot->Joints();
  const HandEyeSessionResult r = Calibrate(cell, observer, o, poses);
  json row = {{"stereo_calibration", rigs.Report(cell, source, seed)},
              {"robot", perfect ? "perfect" : "default errors"},
              {"seed", seed},
              {"poses", poses},
              {"status", ToString(r.status)},
              {"message", r.message}};
  if (r.status != HandEyeSessionStatus::kOk) {
    md << "| " << ShortName(source) << " | " << RobotName(perfect) << " | " << seed << " | "
       << poses << " | - | " << ToString(r.status) << " | | | | | | |\n";
    return row;
  }
  const HandEyeResult& c = r.calibration;
  const PoseDifference dx = Difference(c.flange_from_camera, cell.scenario.rig.flange_from_camera);
  const PoseDifference dz =
      Difference(c.base_from_plate.WithFrames({}, {}), observer.TrueBaseFromPlate());
  std::array<double, 6> mean_abs{};
  std::array<double, 6> max_abs{};
  for (const ChainError& e : c.chain_errors) {
    const std::array<double, 6> v{e.x_mm, e.y_mm, e.z_mm, e.alpha_deg, e.beta_deg, e.gamma_deg};
    for (int k = 0; k < 6; ++k) {
      mean_abs[k] += std::abs(v[k]);
      max_abs[k] = std::max(max_abs[k], std::abs(v[k]));
    }
  }
  for (double& m : mean_abs) m /= std::max<std::size_t>(1, c.chain_errors.size());
  const Vector6d x6 = c.flange_from_camera.inverse().ToXyzMmEulerDeg();  // as Table 34: ^cT_f
  row["poses_used"] = r.poses_with_plate;
  row["camera_from_flange_mm_deg"] = {x6[0], x6[1], x6[2], x6[3], x6[4], x6[5]};
  row["x_error_mm"] = MmFromM(dx.translation_m);
  row["x_error_deg"] = DegFromRad(dx.rotation_rad);
  row["z_error_mm"] = MmFromM(dz.translation_m);
  row["z_error_deg"] = DegFromRad(dz.rotation_rad);
  row["chain_mean_abs_xyz_mm_abg_deg"] = mean_abs;
  row["chain_max_abs_xyz_mm_abg_deg"] = max_abs;
  row["chain_mean_rotation_deg"] = c.mean_chain_rotation_deg;
  row["chain_max_translation_mm"] = c.max_chain_translation_mm;
  row["chain_max_rotation_deg"] = c.max_chain_rotation_deg;
  row["rms_px"] = c.rms_px;
  row["refinement"] = ToString(c.refinement_used);
  if (c.wrist_axis_tilt_deg) {
    const Eigen::Vector2d truth =
        cell.robot->error_model().wrist_axis_tilt().head<2>() * (180.0 / kPi);
    row["wrist_axis_tilt_deg"] = {c.wrist_axis_tilt_deg->x(), c.wrist_axis_tilt_deg->y()};
    row["true_wrist_axis_tilt_deg"] = {truth.x(), truth.y()};
  }
  if (r.identification) {
    row["kinematic_identification"] =
        KinematicsEvaluation(cell, observer, r, start, source, perfect, seed, poses, kinematics_md);
  }
  char line[600];
  std::snprintf(line, sizeof(line),
                "| %s | %s | %llu | %d | %d | %.4f | %.4f | %.3f / %.3f | %.2f / %.2f / %.2f | "
                "%.3f / %.3f / %.3f | %.2f / %.2f / %.2f | %.2f / %.2f / %.2f |\n",
                ShortName(source), RobotName(perfect), static_cast<unsigned long long>(seed), poses,
                r.poses_with_plate, MmFromM(dx.translation_m), DegFromRad(dx.rotation_rad),
                MmFromM(dz.translation_m), DegFromRad(dz.rotation_rad), mean_abs[0], mean_abs[1],
                mean_abs[2], mean_abs[3], mean_abs[4], mean_abs[5], max_abs[0], max_abs[1],
                max_abs[2], max_abs[3], max_abs[4], max_abs[5]);
  md << line;
  return row;
}

// ---------------------------------------------------------------------------------------------
// Drift study (5.7.3, Table 36).

// Table 36's columns of a series of poses: X, Y, Z (mm), alpha, beta, gamma (deg; unwrapped to
// the first sample so that 179.9 and -179.9 do not make a 360° range).
std::array<std::vector<double>, 6> Components(const std::vector<Pose>& poses) {
  std::array<std::vector<double>, 6> c;
  Vector6d first = Vector6d::Zero();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    Vector6d v = poses[i].ToXyzMmEulerDeg();
    if (i == 0) first = v;
    for (int k = 3; k < 6; ++k) v[k] -= 360.0 * std::round((v[k] - first[k]) / 360.0);
    for (int k = 0; k < 6; ++k) c[k].push_back(v[k]);
  }
  return c;
}

const char* kComponent[6] = {"X [mm]",      "Y [mm]",     "Z [mm]",
                             "alpha [deg]", "beta [deg]", "gamma [deg]"};
const char* kKey[6] = {"x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg"};

// Line fits of each component over the grid: against the flange's offset along base x (grid
// columns) and along base y (grid rows). The grid is a full factorial, so the two slopes are
// those of the joint affine fit; its residual says how linear the drift is.
struct DriftLinearity {
  std::array<double, 6> slope_per_100mm_x{};
  std::array<double, 6> slope_per_100mm_y{};
  std::array<double, 6> affine_rms{};    // RMS residual of the affine fit, component units
  std::array<double, 6> nonlinearity{};  // affine_rms / range (0 = perfectly linear)
};

DriftLinearity FitDrift(const std::array<std::vector<double>, 6>& c,
                        const std::vector<double>& offset_x_mm,
                        const std::vector<double>& offset_y_mm) {
  DriftLinearity d;
  for (int k = 0; k < 6; ++k) {
    const LineFit fx = FitLine(offset_x_mm, c[k]);
    const LineFit fy = FitLine(offset_y_mm, c[k]);
    d.slope_per_100mm_x[k] = 100.0 * fx.slope;
    d.slope_per_100mm_y[k] = 100.0 * fy.slope;
    double mean = 0.0;
    for (double v : c[k]) mean += v;
    mean /= c[k].size();
    double sum2 = 0.0;
    double lo = c[k].front(), hi = c[k].front();
    for (std::size_t i = 0; i < c[k].size(); ++i) {
      // offsets are centred, so the joint affine model is mean + kx x + ky y
      const double r = c[k][i] - mean - fx.slope * offset_x_mm[i] - fy.slope * offset_y_mm[i];
      sum2 += r * r;
      lo = std::min(lo, c[k][i]);
      hi = std::max(hi, c[k][i]);
    }
    d.affine_rms[k] = std::sqrt(sum2 / c[k].size());
    d.nonlinearity[k] = hi > lo ? d.affine_rms[k] / (hi - lo) : 0.0;
  }
  return d;
}

json StatsJson(const SampleStats& s) {
  return {
      {"mean", s.mean}, {"std_dev", s.std_dev}, {"min", s.min}, {"max", s.max}, {"range", s.range}};
}

void Table36(std::ostringstream& md, const std::string& title,
             const std::array<std::vector<double>, 6>& c, const DriftLinearity& lin, json& out) {
  std::array<SampleStats, 6> s;
  for (int k = 0; k < 6; ++k) s[k] = Describe(c[k]);
  md << "\n"
     << title << "\n\n| | X [mm] | Y [mm] | Z [mm] | alpha [deg] | beta [deg] | gamma [deg] |\n"
     << "|---|---|---|---|---|---|---|\n";
  auto line = [&](const char* name, auto value, const char* format) {
    md << "| " << name;
    for (int k = 0; k < 6; ++k) md << " | " << Fmt(format, value(k));
    md << " |\n";
  };
  line(
      "mean", [&](int k) { return s[k].mean; }, "%.2f");
  line(
      "Std. Dev", [&](int k) { return s[k].std_dev; }, "%.3f");
  line(
      "Min", [&](int k) { return s[k].min; }, "%.2f");
  line(
      "Max", [&](int k) { return s[k].max; }, "%.2f");
  line(
      "R", [&](int k) { return s[k].range; }, "%.3f");
  line(
      "slope / 100 mm flange x", [&](int k) { return lin.slope_per_100mm_x[k]; }, "%.3f");
  line(
      "slope / 100 mm flange y", [&](int k) { return lin.slope_per_100mm_y[k]; }, "%.3f");
  line(
      "affine-fit RMS residual", [&](int k) { return lin.affine_rms[k]; }, "%.3f");
  line(
      "residual / R", [&](int k) { return lin.nonlinearity[k]; }, "%.2f");
  for (int k = 0; k < 6; ++k) {
    json j = StatsJson(s[k]);
    j["slope_per_100mm_flange_x"] = lin.slope_per_100mm_x[k];
    j["slope_per_100mm_flange_y"] = lin.slope_per_100mm_y[k];
    j["affine_fit_rms"] = lin.affine_rms[k];
    j["nonlinearity"] = lin.nonlinearity[k];
    out[kKey[k]] = j;
  }
}

// The static object of the drift study: one or more rigid targets (the calibration plate, or
// the four FPM markers of the measurement plate), with their true poses and an observation that
// returns camera_from_target of each target seen (nullopt where not seen).
class DriftObserver {
 public:
  virtual ~DriftObserver() = default;
  virtual std::vector<std::string> Names() const = 0;
  virtual std::vector<Pose> TrueBaseFromTargets() const = 0;
  // False with `why` when the first target (the one of Table 36) is not seen.
  virtual bool Observe(std::vector<std::optional<Pose>>& camera_from_target, std::string& why) = 0;
  virtual std::string Description() const = 0;
};

class PlateDrift : public DriftObserver {
 public:
  explicit PlateDrift(PlateObserver& observer) : observer_(observer) {}
  std::vector<std::string> Names() const override { return {"calibration plate"}; }
  std::vector<Pose> TrueBaseFromTargets() const override { return {observer_.TrueBaseFromPlate()}; }
  bool Observe(std::vector<std::optional<Pose>>& out, std::string& why) override {
    PlateObservation left, right;
    out.assign(1, std::nullopt);
    if (!observer_.ObserveMarks(left, right, why)) return false;
    out[0] = PlatePoseFromStereo(observer_.rig(), observer_.plate().MarkCentres(), left, right);
    if (!out[0]) why = "no plate pose";
    return out[0].has_value();
  }
  std::string Description() const override {
    return "calibration plate (PlateDetection + PlatePoseFromStereo), instead of the thesis's "
           "FPM plate (--drift-object plate)";
  }

 private:
  PlateObserver& observer_;
};

// The static four-FPM-marker plate (ids 5..8 = A, B, F, G, 60 mm, exactly printed), lying where
// the calibration plate lay (which is taken away after the hand-eye calibration).
class FpmDrift : public DriftObserver {
 public:
  FpmDrift(SimCell& cell, const StereoRig& rig, const HandEyeExperimentOptions& o,
           std::uint64_t seed)
      : cell_(cell),
        rig_(rig),
        mode_(o.images),
        noise_px_(o.projected_noise_px),
        rng_(seed * 6421 + 5) {
    auto kit = MakeMarkerKit(markers::MarkerType::kFpm, o.width_px);
    Require(kit.has_value(), "the FPM detector is not part of this build");
    kit_ = std::move(*kit);
    const Pose world_from_plate = cell.scenario.workstation.patterns.front().world_from_plane;
    const double h = 0.5 * o.drift_marker_spacing_m;
    // Plate order A, B, F, G: top-left, top-right, bottom-left, bottom-right (marker_plate.h).
    const std::array<Eigen::Vector2d, 4> centres = {Eigen::Vector2d(-h, h), Eigen::Vector2d(h, h),
                                                    Eigen::Vector2d(-h, -h),
                                                    Eigen::Vector2d(h, -h)};
    sim::Scenario scenario = cell.scenario;
    scenario.workstation.patterns.clear();
    for (std::size_t k = 0; k < 4; ++k) {
      sim::PatternPlacement p;
      p.name = "fpm_" + std::to_string(kit_.plate_ids[k]);
      p.kind = sim::PatternKind::kFpm;
      p.marker_id = kit_.plate_ids[k];
      p.marker_size_mm = MmFromM(kit_.detector->Layout(p.marker_id).size_m);
      p.marker_tolerance_mm = 0.0;  // exactly printed: the truth is the placement
      p.world_from_plane =
          world_from_plate.WithFrames({}, {}) *
          Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(centres[k].x(), centres[k].y(), 0.0));
      world_from_marker_.push_back(p.world_from_plane);
      scenario.workstation.patterns.push_back(p);
    }
    if (mode_ == ObservationMode::kRendered) {
      sim::SimulatedRobot* robot = cell.robot.get();
      const Pose world_from_base = cell.scenario.world_from_base.WithFrames({}, {});
      const Pose flange_from_camera = cell.scenario.rig.flange_from_camera.WithFrames({}, {});
      cameras_ = std::make_unique<sim::SimulatedCameraPair>(scenario, [=] {
        return world_from_base * robot->TrueBaseFromFlange().WithFrames({}, {}) *
               flange_from_camera;
      });
      cameras_->Open();
    }
  }
  std::vector<std::string> Names() const override {
    return {"A (id 5)", "B (id 6)", "F (id 7)", "G (id 8)"};
  }
  std::vector<Pose> TrueBaseFromTargets() const override {
    std::vector<Pose> t;
    const Pose base_from_world = cell_.scenario.world_from_base.WithFrames({}, {}).inverse();
    for (const Pose& m : world_from_marker_) t.push_back(base_from_world * m.WithFrames({}, {}));
    return t;
  }
  bool Observe(std::vector<std::optional<Pose>>& out, std::string& why) override {
    out.assign(4, std::nullopt);
    if (mode_ == ObservationMode::kProjected) {
      const Pose base_from_camera = cell_.robot->TrueBaseFromFlange().WithFrames({}, {}) *
                                    cell_.scenario.rig.flange_from_camera.WithFrames({}, {});
      const std::vector<Pose> truth = TrueBaseFromTargets();
      for (std::size_t k = 0; k < 4; ++k) {
        out[k] = ProjectAndTriangulate(kit_.plate_ids[k], base_from_camera.inverse() * truth[k]);
      }
    } else {
      const FramePair pair = cameras_->Grab();
      const markers::StereoDetections d = markers::DetectStereo(*kit_.detector, pair, rig_);
      for (const markers::MarkerPose3d& m : d.markers) {
        for (std::size_t k = 0; k < 4; ++k) {
          if (m.id == kit_.plate_ids[k]) out[k] = m.camera_from_marker.WithFrames({}, {});
        }
      }
    }
    if (!out[0]) why = "marker A (id 5) not seen in both images";
    return out[0].has_value();
  }
  std::string Description() const override {
    return "static plate of four Fiducial Propeller markers (ids 5..8 = A, B, F, G, 60 mm) at " +
           Fmt("%.0f",
               MmFromM((world_from_marker_[1].translation() - world_from_marker_[0].translation())
                           .norm())) +
           " mm spacing (thesis: 170 mm, too wide for the stereo overlap over the grid); " +
           (mode_ == ObservationMode::kRendered
                ? "poses from FpmDetector + DetectStereo (rigid fit); Table 36 of marker A (ID5)"
                : "layout points (sub-marker centres) projected with noise, triangulated, rigid "
                  "fit; Table 36 of marker A (ID5)");
  }

 private:
  // Projected mode: the five layout points through the true rig with pixel noise, triangulated
  // with the measuring rig and fitted (as DetectStereo does after detection). nullopt unless every
  // point is inside both images.
  std::optional<Pose> ProjectAndTriangulate(int id, const Pose& camera_from_marker) {
    std::normal_distribution<double> noise(0.0, noise_px_);
    const markers::MarkerLayout layout = kit_.detector->Layout(id);
    const Pose right_from_left = cell_.rig.right_from_left().WithFrames({}, {});
    std::vector<std::optional<Eigen::Vector3d>> points;
    for (const markers::LayoutPoint& lp : layout.points) {
      const Eigen::Vector3d p =
          camera_from_marker * Eigen::Vector3d(lp.position_m.x(), lp.position_m.y(), 0.0);
      const auto l = cell_.rig.left().Project(p);
      const auto r = cell_.rig.right().Project(right_from_left * p);
      if (!l || !r || !cell_.rig.left().Contains(*l) || !cell_.rig.right().Contains(*r)) {
        return std::nullopt;
      }
      const auto t = rig_.Triangulate(*l + Eigen::Vector2d(noise(rng_), noise(rng_)),
                                      *r + Eigen::Vector2d(noise(rng_), noise(rng_)));
      if (!t) return std::nullopt;
      points.push_back(t->p_in_left);
    }
    return markers::EstimateMarkerFrame(layout, points, markers::FrameMethod::kRigidFit)
        .camera_from_marker;
  }

  SimCell& cell_;
  const StereoRig& rig_;  // the measuring stereo calibration (projections use the true cameras)
  ObservationMode mode_;
  double noise_px_;
  std::mt19937_64 rng_;
  MarkerKit kit_;
  std::vector<Pose> world_from_marker_;
  std::unique_ptr<sim::SimulatedCameraPair> cameras_;
};

json DriftRow(const HandEyeExperimentOptions& o, RigChooser& rigs, StereoSource source,
              bool perfect, std::uint64_t seed, std::ostringstream& md) {
  SimCell cell = MakeCell(o, perfect, seed);
  const StereoRig& rig = rigs.Rig(cell, source, seed);
  PlateObserver observer(cell, rig, o.images, o.projected_noise_px, seed);
  json row = {{"stereo_calibration", rigs.Report(cell, source, seed)},
              {"robot", perfect ? "perfect" : "default errors"},
              {"seed", seed},
              {"calibration_poses", o.drift_calibration_poses}};
  md << "\n### Drift study (Table 36), " << RobotName(perfect) << " robot, seed " << seed
     << ", stereo calibration: " << ToString(source) << "\n";
  const robot::JointVector start = cell.robot->Joints();
  const Pose start_flange = cell.robot->BaseFromFlange();
  const HandEyeSessionResult calibration = Calibrate(cell, observer, o, o.drift_calibration_poses);
  row["calibration_status"] = ToString(calibration.status);
  if (calibration.status != HandEyeSessionStatus::kOk) {
    row["message"] = calibration.message;
    md << "\nhand-eye calibration failed: " << calibration.message << "\n";
    return row;
  }
  const Pose x_est = calibration.calibration.flange_from_camera.WithFrames({}, {});
  const Pose x_true = cell.scenario.rig.flange_from_camera.WithFrames({}, {});
  const PoseDifference dx = Difference(x_est, x_true);
  row["x_error_mm"] = MmFromM(dx.translation_m);
  row["x_error_deg"] = DegFromRad(dx.rotation_rad);
  md << "\nHand-eye (calibration plate) from " << calibration.poses_with_plate << " poses: X error "
     << Fmt("%.3f", MmFromM(dx.translation_m)) << " mm / "
     << Fmt("%.4f", DegFromRad(dx.rotation_rad)) << " deg.\n";
  // After the calibration, the static object is placed in the cell.
  std::unique_ptr<DriftObserver> object;
  if (o.drift_object == DriftObject::kFpm) {
    object = std::make_unique<FpmDrift>(cell, rig, o, seed);
  } else {
    object = std::make_unique<PlateDrift>(observer);
  }
  row["observed_object"] = object->Description();
  md << "\nObserved object: " << object->Description() << ".\n";
  const std::vector<std::string> names = object->Names();
  const std::vector<Pose> truths = object->TrueBaseFromTargets();
  const std::size_t n = names.size();
  // Back to the start, then the grid (serpentine rows, linear moves, constant orientation).
  cell.robot->MoveJ(start);
  std::vector<Pose> measured, robot_only;    // target 0 (Table 36)
  std::vector<std::vector<Pose>> others(n);  // every target, where seen
  std::vector<double> offset_x_mm, offset_y_mm;
  std::vector<std::string> skipped;
  for (int r = 0; r < o.drift_rows; ++r) {
    for (int i = 0; i < o.drift_cols; ++i) {
      const int c = (r % 2 == 0) ? i : o.drift_cols - 1 - i;
      const Eigen::Vector3d offset((c - 0.5 * (o.drift_cols - 1)) * o.drift_spacing_m,
                                   (r - 0.5 * (o.drift_rows - 1)) * o.drift_spacing_m, 0.0);
      const Pose target(start_flange.rotation(), start_flange.translation() + offset, Frame::Base(),
                        Frame::Flange());
      const std::string where = "grid " + std::to_string(r) + "," + std::to_string(c) + ": ";
      const robot::MoveResult move = cell.robot->MoveL(target);
      if (!move.Moved() && move.status != robot::MoveStatus::kIgnoredTooSmall) {
        skipped.push_back(where + move.message);
        continue;
      }
      cell.robot->AdvanceClock(0.6);  // let the vibration die out, as the session does
      std::vector<std::optional<Pose>> seen;
      std::string why;
      const bool first_seen = object->Observe(seen, why);
      const Pose reported = cell.robot->BaseFromFlange().WithFrames({}, {});
      for (std::size_t k = 0; k < n; ++k) {
        if (seen[k]) others[k].push_back(reported * x_est * *seen[k]);
      }
      if (!first_seen) {
        skipped.push_back(where + why);
        continue;
      }
      measured.push_back(reported * x_est * *seen[0]);
      // The robot's share alone: perfect hand-eye, exact object pose (true camera_from_object).
      const Pose true_base_from_camera =
          cell.robot->TrueBaseFromFlange().WithFrames({}, {}) * x_true;
      robot_only.push_back(reported * x_true * true_base_from_camera.inverse() * truths[0]);
      offset_x_mm.push_back(MmFromM(offset.x()));
      offset_y_mm.push_back(MmFromM(offset.y()));
    }
  }
  row["grid"] = {{"rows", o.drift_rows},
                 {"cols", o.drift_cols},
                 {"spacing_mm", MmFromM(o.drift_spacing_m)},
                 {"points_used", measured.size()},
                 {"skipped", skipped}};
  md << "Grid " << o.drift_rows << " x " << o.drift_cols << ", pitch "
     << Fmt("%.0f", MmFromM(o.drift_spacing_m)) << " mm, constant orientation: " << measured.size()
     << " points with " << names[0] << " observed";
  if (!skipped.empty()) md << " (" << skipped.size() << " skipped: " << skipped.front() << ")";
  md << ".\n";
  if (measured.size() < 3) {
    row["message"] = "too few grid points observed";
    return row;
  }
  const auto mc = Components(measured);
  const auto rc = Components(robot_only);
  json measured_json, robot_json;
  Table36(md,
          "Measured base_from_" + std::string(n > 1 ? "marker A" : "plate") +
              " over the grid (as Table 36):",
          mc, FitDrift(mc, offset_x_mm, offset_y_mm), measured_json);
  Table36(md, "Robot share alone (true hand-eye, exact object pose):", rc,
          FitDrift(rc, offset_x_mm, offset_y_mm), robot_json);
  const Vector6d t = truths[0].ToXyzMmEulerDeg();
  std::array<double, 6> mean_error{};
  md << "\nGround truth base_from_object:";
  for (int k = 0; k < 6; ++k) {
    double mean = 0.0;
    for (double v : mc[k]) mean += v;
    mean /= mc[k].size();
    double truth_k = t[k];
    if (k >= 3) truth_k += 360.0 * std::round((mean - truth_k) / 360.0);
    mean_error[k] = mean - truth_k;
    md << " " << kComponent[k] << " " << Fmt("%.2f", truth_k);
  }
  md << "\nMean measured minus truth:";
  for (int k = 0; k < 6; ++k) md << " " << Fmt("%.3f", mean_error[k]);
  md << "\n";
  // Every target's range (the thesis reports marker A only).
  json targets = json::array();
  if (n > 1) md << "\nRange R of every marker (X / Y / Z mm, alpha / beta / gamma deg):\n";
  for (std::size_t k = 0; k < n && n > 1; ++k) {
    json tj = {{"name", names[k]}, {"points_seen", others[k].size()}};
    md << "- " << names[k] << ", " << others[k].size() << " points:";
    if (others[k].size() >= 2) {
      const auto ck = Components(others[k]);
      std::array<double, 6> range{};
      for (int j = 0; j < 6; ++j) {
        range[j] = Describe(ck[j]).range;
        md << " " << Fmt(j < 3 ? "%.3f" : "%.4f", range[j]);
      }
      tj["range_mm_deg"] = range;
      const Vector6d tk = truths[k].ToXyzMmEulerDeg();
      std::array<double, 6> error{};
      for (int j = 0; j < 6; ++j) {
        double mean = 0.0;
        for (double v : ck[j]) mean += v;
        mean /= ck[j].size();
        double truth_j = tk[j];
        if (j >= 3) truth_j += 360.0 * std::round((mean - truth_j) / 360.0);
        error[j] = mean - truth_j;
      }
      tj["mean_minus_truth_mm_deg"] = error;
    }
    md << "\n";
    targets.push_back(tj);
  }
  row["measured"] = measured_json;
  row["robot_share"] = robot_json;
  row["truth_base_from_object_mm_deg"] = {t[0], t[1], t[2], t[3], t[4], t[5]};
  row["mean_minus_truth_mm_deg"] = mean_error;
  if (n > 1) row["targets"] = targets;
  return row;
}

}  // namespace

std::string ToString(StereoSource source) {
  return source == StereoSource::kEstimated ? "estimated" : "true rig (reference)";
}

std::vector<std::string> HandEyeExperimentOptions::Validate() const {
  std::vector<std::string> p;
  if (pose_counts.empty()) p.push_back("pose_counts: empty");
  for (int n : pose_counts) {
    if (n < 3) p.push_back("pose_counts: " + std::to_string(n) + " is below 3");
  }
  if (perfect_robot.empty()) p.push_back("perfect_robot: empty");
  if (seeds.empty()) p.push_back("seeds: empty");
  if (stereo.empty()) p.push_back("stereo: empty (estimated and/or the true rig)");
  if (stereo_views < 6 || stereo_views > 500) {
    p.push_back("stereo_views: must be within 6..500, got " + std::to_string(stereo_views));
  }
  if (width_px < 320 || height_px < 256) p.push_back("width_px/height_px: below 320 x 256");
  if (!(projected_noise_px >= 0.0)) p.push_back("projected_noise_px: must be >= 0");
  if (!(max_roll_deg >= 0.0 && max_roll_deg <= 180.0))
    p.push_back("max_roll_deg: must be within [0, 180]");
  if (!(min_tilt_deg >= 0.0 && min_tilt_deg < max_tilt_deg && max_tilt_deg <= 70.0))
    p.push_back("min_tilt_deg/max_tilt_deg: need 0 <= min < max <= 70");
  if (drift_calibration_poses < 3) p.push_back("drift_calibration_poses: must be >= 3");
  if (drift_rows < 2 || drift_cols < 2) p.push_back("drift_rows/drift_cols: must be >= 2");
  if (!(drift_spacing_m > 0.0 && drift_spacing_m < 0.2)) {
    p.push_back("drift_spacing_m: must be within (0, 0.2) m");
  }
  if (!(drift_marker_spacing_m >= 0.065 && drift_marker_spacing_m <= 0.3)) {
    p.push_back("drift_marker_spacing_m: must be within [0.065, 0.3] m (60 mm markers)");
  }
  return p;
}

ExperimentReport RunHandEyeExperiment(const HandEyeExperimentOptions& options) {
  ThrowIfProblems("hand-eye experiment options", options.Validate());
  const bool projected = options.images == ObservationMode::kProjected;
  std::ostringstream md;
  json root = {{"experiment", "handeye"},
               {"thesis_sections", "5.7.2, 5.7.3"},
               {"images", projected ? "projected (no rendering; marks projected with noise)"
                                    : "rendered and detected"},
               {"resolution_px", {options.width_px, options.height_px}},
               {"max_roll_deg", options.max_roll_deg},
               {"tilt_deg", {options.min_tilt_deg, options.max_tilt_deg}},
               {"estimate_wrist_axis_tilt", options.estimate_wrist_axis_tilt},
               {"identify_kinematics", options.identify_kinematics}};
  if (projected) root["projected_noise_px"] = options.projected_noise_px;
  RigChooser rigs(options);
  if (options.study != HandEyeStudy::kDrift) {
    json rows = json::array();
    md << "### Chain study (5.7.2, Tables 34/35): "
       << (projected ? "projected marks" : "rendered images") << "\n\n"
       << "| stereo | robot | seed | poses | used | X err [mm] | X err [deg] | Z err [mm / deg] | "
          "chain "
          "mean X/Y/Z [mm] | chain mean a/b/g [deg] | chain max X/Y/Z [mm] | chain max a/b/g "
          "[deg] |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::ostringstream kinematics_md;
    for (const StereoSource source : options.stereo) {
      for (const bool perfect : options.perfect_robot) {
        for (const std::uint64_t seed : options.seeds) {
          for (const int poses : options.pose_counts) {
            rows.push_back(
                ChainRow(options, rigs, source, perfect, seed, poses, md, kinematics_md));
          }
        }
      }
    }
    md << "\nThesis Table 35 (60 poses, real UR10): chain mean 0.91 / 0.51 / 1.71 mm, "
          "0.14 / 0.13 / 0.13 deg; max 3.03 / 1.43 / 4.97 mm, 0.55 / 0.45 / 0.58 deg.\n";
    if (options.identify_kinematics) {
      md << "\n### Kinematic identification (issue 15): X true error [mm / deg] before (nominal "
            "kinematics) and after; 'vs reachable' compares with the true X moved by the true "
            "robot's joint-6 DH errors (the 'unobservable' column: no camera on the flange sees "
            "them); held-out: loop error (Eq. 85) RMS of the views kept out of the fit; unseen: "
            "flange and camera in the plate frame, predicted vs true, mean (max) over a second "
            "pose plan (50) and the Table 36 grid (100)\n\n"
         << "| stereo | robot | seed | poses | X before | X after | X vs reachable | "
            "unobservable | DH est. (held numerically) | cond. | held-out loop [mm] | unseen "
            "flange [mm] | unseen camera [mm] | applied |\n"
         << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
         << kinematics_md.str();
    }
    root["chain"] = rows;
  }
  if (options.study != HandEyeStudy::kChain) {
    json rows = json::array();
    for (const StereoSource source : options.stereo) {
      for (const bool perfect : options.perfect_robot) {
        for (const std::uint64_t seed : options.seeds) {
          rows.push_back(DriftRow(options, rigs, source, perfect, seed, md));
        }
      }
    }
    if (options.drift_object == DriftObject::kPlate)
      root["drift_object"] = "plate";
    else
      root["drift_object"] = "fpm";
    md << "\nThesis Table 36 (marker ID5, 100 grid points): mean 40.83 / -660.01 / 0.93 mm, "
          "178.89 / 0.23 / 178.93 deg; Std. Dev 1.80 / 1.06 / 0.86 mm, 0.10 / 0.16 / 0.02 deg; "
          "R 6.50 / 3.83 / 3.63 mm, 0.52 / 0.75 / 0.10 deg; X, Y, Z change almost linearly.\n";
    root["drift"] = rows;
  }
  return {root.dump(2) + "\n", md.str()};
}

}  // namespace waymark::experiments
