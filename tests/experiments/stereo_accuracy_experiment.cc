// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/stereo_accuracy_experiment.h"

#include <Eigen/SVD>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "engine/calibration/camera_calibration.h"
#include "engine/calibration/hand_eye.h"
#include "engine/calibration/plate.h"
#include "engine/calibration/plate_detection.h"
#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/geometry/rotation.h"
#include "engine/geometry/statistics.h"
#include "engine/sim/simulated_camera_pair.h"

namespace waymark::experiments {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// The thesis's figures (5.2–5.3), printed beside ours.
constexpr double kThesisMeanErrorPx = 0.0968;                 // Table 7, both cameras
constexpr double kThesisRectificationPx = 0.071;              // Eq. 39
constexpr double kThesisRangeRep[3] = {0.004, 0.004, 0.015};  // Table 10
constexpr double kThesisTolRep[3] = {0.005, 0.004, 0.02};
constexpr double kThesisMaxMeanDeviationMm = 0.028;  // Eq. 98: |112.5 - 112.528|
constexpr double kThesisDistanceTolMm = 0.05;        // Figure 77
constexpr double kThesisTolXyWorstMm = 0.054;        // Eq. 98
constexpr double kThesisTolXyBestMm = 0.025;         // Eq. 99
constexpr double kThesisPlaneRangeMm = 0.203;        // Figure 79
constexpr double kThesisTolZMm = 0.155;
constexpr double kThesisTolStereoWorstMm = 0.17;  // Eq. 100
constexpr double kThesisTolStereoBestMm = 0.16;   // Eq. 101
// Table 8 (c1, c2; P0/P1, P2/P3, P0/P2, P1/P3) and Eq. 97.
constexpr double kThesisTable8[2][4] = {{112.457, 112.505, 112.51, 112.537},
                                        {112.497, 112.471, 112.493, 112.543}};
constexpr double kThesisTable8TolMm = 0.072;
const double kThesisLeftFromRight[6] = {113.68, 0.18, 13.70, 359.63, 346.31, 359.71};  // Table 9

const char* const kPairNames[4] = {"P0/P1", "P2/P3", "P0/P2", "P1/P3"};
const int kPairs[4][2] = {{0, 1}, {2, 3}, {0, 2}, {1, 3}};

CirclePlate PlateFromScenario(const pattern::CalibrationPlateOptions& o) {
  CirclePlate plate;
  plate.rows = o.rows;
  plate.cols = o.cols;
  plate.pitch_m = MFromMm(o.pitch_mm);
  plate.mark_diameter_m = MFromMm(o.mark_diameter_mm);
  plate.frame_size_m = MFromMm(o.frame_size_mm);
  plate.frame_width_m = MFromMm(o.frame_width_mm);
  plate.tolerance_m = MFromMm(o.tolerance_mm);
  return plate;
}

// camera_from_plate facing the camera: plate +z towards the camera, tilted by (a, b) about the
// plate's x and y axes, spun by `spin` about its normal, centre at t (left camera frame).
Pose CameraFromPlate(double a_deg, double b_deg, double spin_deg, const Eigen::Vector3d& t) {
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix() *
      RotationFromEuler({RadFromDeg(a_deg), RadFromDeg(b_deg), RadFromDeg(spin_deg)});
  return Pose(r, t);
}

// The plate body (frame plus margin) fully inside both images, 2 % of the width from the border,
// and within 0.40–0.50 m of the left camera (the depth of field is 417–488 mm).
bool FullyVisible(const sim::Scenario& s, const pattern::CalibrationPlateOptions& plate,
                  const Pose& left_from_plate) {
  const CameraModel left = s.rig.left.Model();
  const CameraModel right = s.rig.right.Model();
  const Pose right_from_left = s.right_from_left().WithFrames({}, {});
  const double h = MFromMm(plate.frame_size_mm / 2.0 + plate.margin_mm);
  const double margin = 0.02 * left.width();
  for (const double x : {-h, 0.0, h}) {
    for (const double y : {-h, 0.0, h}) {
      const Eigen::Vector3d p_left = left_from_plate * Eigen::Vector3d(x, y, 0.0);
      if (p_left.z() < 0.40 || p_left.z() > 0.50) return false;
      for (const auto& [camera, p] :
           {std::pair{&left, p_left},
            std::pair{&right, Eigen::Vector3d(right_from_left * p_left)}}) {
        const auto pixel = camera->Project(p);
        if (!pixel || pixel->x() < margin || pixel->y() < margin ||
            pixel->x() > camera->width() - 1 - margin ||
            pixel->y() > camera->height() - 1 - margin) {
          return false;
        }
      }
    }
  }
  return true;
}

std::vector<Pose> CalibrationPlacementsFor(const StereoAccuracyOptions& o,
                                           const pattern::CalibrationPlateOptions& plate) {
  Random rng(MixSeed(o.seed, HashName("stereo-accuracy:calibration")));
  std::vector<Pose> poses;
  const int flat = o.views / 3;
  for (int i = 0; i < o.views; ++i) {
    for (int attempt = 0;; ++attempt) {
      Require(attempt < 100000, "no calibration placement fits both images");
      const bool tilted = i >= flat;
      // Tilt magnitude uniform in [max/3, max] for tilted views, in a random direction.
      const double tilt = tilted ? rng.Uniform(o.max_tilt_deg / 3.0, o.max_tilt_deg) : 0.0;
      const double direction = rng.Uniform(0.0, 2.0 * kPi);
      const Pose pose = CameraFromPlate(
          tilt * std::cos(direction), tilt * std::sin(direction), rng.Uniform(-180.0, 180.0),
          Eigen::Vector3d(rng.Uniform(-0.17, 0.23), rng.Uniform(-0.14, 0.14),
                          rng.Uniform(0.435, 0.465)));
      if (FullyVisible(o.scenario, plate, pose)) {
        poses.push_back(pose);
        break;
      }
    }
  }
  return poses;
}

// Placements of the plate in one plane facing the left camera at the working distance.
std::vector<Pose> PlanePlacements(const StereoAccuracyOptions& o,
                                  const pattern::CalibrationPlateOptions& plate, int count,
                                  const std::string& stream) {
  Random rng(MixSeed(o.seed, HashName("stereo-accuracy:" + stream)));
  std::vector<Pose> poses;
  for (int i = 0; i < count; ++i) {
    for (int attempt = 0;; ++attempt) {
      Require(attempt < 100000, "no placement in the measurement plane fits both images");
      const Pose pose =
          CameraFromPlate(0.0, 0.0, rng.Uniform(-180.0, 180.0),
                          Eigen::Vector3d(rng.Uniform(-0.12, 0.18), rng.Uniform(-0.10, 0.10),
                                          o.working_distance_m));
      if (FullyVisible(o.scenario, plate, pose)) {
        poses.push_back(pose);
        break;
      }
    }
  }
  return poses;
}

struct Detected {
  bool found = false;
  std::string why;
  PlateDetection left;
  PlateDetection right;
};

Detected DetectBoth(const FramePair& pair, const CirclePlate& plate) {
  Detected d;
  d.left = DetectCirclePlate(pair.left, plate);
  d.right = DetectCirclePlate(pair.right, plate);
  d.found = d.left.found && d.right.found;
  if (!d.left.found)
    d.why = "left image: " + d.left.message;
  else if (!d.right.found)
    d.why = "right image: " + d.right.message;
  return d;
}

// Least-squares plane homography H (nominal plate xy -> measured plane coordinates), normalised
// DLT (Hartley).
Eigen::Matrix3d FitHomography(const std::vector<Eigen::Vector2d>& from,
                              const std::vector<Eigen::Vector2d>& to) {
  auto normaliser = [](const std::vector<Eigen::Vector2d>& p) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& q : p) mean += q;
    mean /= static_cast<double>(p.size());
    double spread = 0.0;
    for (const auto& q : p) spread += (q - mean).norm();
    spread /= static_cast<double>(p.size());
    const double s = std::sqrt(2.0) / spread;
    Eigen::Matrix3d t;
    t << s, 0, -s * mean.x(), 0, s, -s * mean.y(), 0, 0, 1;
    return t;
  };
  const Eigen::Matrix3d ta = normaliser(from);
  const Eigen::Matrix3d tb = normaliser(to);
  Eigen::MatrixXd a(2 * from.size(), 9);
  for (std::size_t i = 0; i < from.size(); ++i) {
    const Eigen::Vector3d p = ta * from[i].homogeneous();
    const Eigen::Vector3d q = tb * to[i].homogeneous();
    a.row(2 * i) << 0, 0, 0, -p.x(), -p.y(), -1, q.y() * p.x(), q.y() * p.y(), q.y();
    a.row(2 * i + 1) << p.x(), p.y(), 1, 0, 0, 0, -q.x() * p.x(), -q.x() * p.y(), -q.x();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d hn;
  hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  return tb.inverse() * hn * ta;
}

struct Measurement {
  std::vector<int> ids;
  std::vector<Eigen::Vector3d> marks_in_left;        // triangulated, metres
  std::array<Eigen::Vector3d, 4> corners_in_left{};  // P0..P3 through the plane homography
  std::array<double, 4> distances_m{};
};

std::optional<Measurement> Measure(const StereoRig& rig, const CirclePlate& plate, Detected& d,
                                   std::string& why) {
  const std::vector<Eigen::Vector3d> nominal = plate.MarkCentres();
  if (const auto pose =
          PlatePoseFromStereo(rig, nominal, d.left.ToObservation(), d.right.ToObservation())) {
    CorrectMarkCentres(d.left, plate, rig.left(), *pose);
    CorrectMarkCentres(d.right, plate, rig.right(),
                       rig.right_from_left().WithFrames({}, {}) * *pose);
  }
  Measurement m;
  std::size_t j = 0;
  for (const DetectedMark& l : d.left.marks) {
    while (j < d.right.marks.size() && d.right.marks[j].id < l.id) ++j;
    if (j == d.right.marks.size() || d.right.marks[j].id != l.id) continue;
    if (const auto t = rig.Triangulate(l.centre_px, d.right.marks[j].centre_px)) {
      m.ids.push_back(l.id);
      m.marks_in_left.push_back(t->p_in_left);
    }
  }
  if (m.ids.size() < 12) {
    why = std::to_string(m.ids.size()) + " marks triangulated (need 12)";
    return std::nullopt;
  }
  const PlaneFit fit = FitPlane(m.marks_in_left);
  const Eigen::Vector3d u = fit.normal.unitOrthogonal();
  const Eigen::Vector3d v = fit.normal.cross(u);
  std::vector<Eigen::Vector2d> from;
  std::vector<Eigen::Vector2d> to;
  for (std::size_t i = 0; i < m.ids.size(); ++i) {
    from.push_back(nominal[m.ids[i]].head<2>());
    const Eigen::Vector3d q = m.marks_in_left[i] - fit.centroid;
    to.emplace_back(q.dot(u), q.dot(v));
  }
  const Eigen::Matrix3d h = FitHomography(from, to);
  const auto corners = plate.MeasurementPoints();
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d q = (h * corners[k].head<2>().homogeneous()).hnormalized();
    m.corners_in_left[k] = fit.centroid + q.x() * u + q.y() * v;
  }
  for (int k = 0; k < 4; ++k) {
    m.distances_m[k] = (m.corners_in_left[kPairs[k][0]] - m.corners_in_left[kPairs[k][1]]).norm();
  }
  return m;
}

// Table 8: the four P0..P3 distances (m) from one camera alone (see MonoPlaneMeasurement).
std::optional<std::array<double, 4>> MeasureMono(const CameraModel& camera,
                                                 const CirclePlate& plate, PlateDetection d,
                                                 std::string& why) {
  const std::vector<Eigen::Vector3d> nominal = plate.MarkCentres();
  std::optional<Pose> pose = PlatePoseFromMono(camera, nominal, d.ToObservation());
  if (pose) {
    CorrectMarkCentres(d, plate, camera, *pose);
    pose = PlatePoseFromMono(camera, nominal, d.ToObservation());
  }
  if (!pose) {
    why = "PnP failed";
    return std::nullopt;
  }
  const Pose plate_from_camera = pose->inverse();
  const Eigen::Vector3d centre = plate_from_camera * Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector2d> from;
  std::vector<Eigen::Vector2d> to;
  for (const DetectedMark& mark : d.marks) {
    const auto ray = camera.Unproject(mark.centre_px);
    if (!ray) continue;
    const Eigen::Vector3d dir = plate_from_camera * *ray - centre;
    if (std::abs(dir.z()) < 1e-12) continue;
    const Eigen::Vector3d q = centre - centre.z() / dir.z() * dir;  // on the plate plane z = 0
    from.push_back(nominal[mark.id].head<2>());
    to.push_back(q.head<2>());
  }
  if (from.size() < 12) {
    why = std::to_string(from.size()) + " marks in the plate plane (need 12)";
    return std::nullopt;
  }
  const Eigen::Matrix3d h = FitHomography(from, to);
  const auto corners = plate.MeasurementPoints();
  std::array<Eigen::Vector2d, 4> p{};
  for (int k = 0; k < 4; ++k) p[k] = (h * corners[k].head<2>().homogeneous()).hnormalized();
  std::array<double, 4> out{};
  for (int k = 0; k < 4; ++k) out[k] = (p[kPairs[k][0]] - p[kPairs[k][1]]).norm();
  return out;
}

MeasurementStats Stats(const std::string& name, const std::vector<double>& values_mm,
                       double truth_mm) {
  const SampleStats s = Describe(values_mm);
  MeasurementStats m;
  m.name = name;
  m.count = s.count;
  m.mean = s.mean;
  m.std_dev = s.std_dev;
  m.min = s.min;
  m.max = s.max;
  m.range = s.range;
  m.tol = ThesisTol(s.std_dev);
  m.truth = truth_mm;
  return m;
}

// Effect of the distortion error in pixels: over a grid of true pixels, the true and estimated
// distortion applied to the same undistorted normalised point, times the true focal length.
void DistortionEffectImpl(const CameraModel& truth, const CameraModel& estimate, double& rms,
                          double& max) {
  double sum2 = 0.0;
  int n = 0;
  max = 0.0;
  for (int gy = 0; gy <= 16; ++gy) {
    for (int gx = 0; gx <= 20; ++gx) {
      const Eigen::Vector2d pixel((truth.width() - 1) * gx / 20.0,
                                  (truth.height() - 1) * gy / 16.0);
      const UndistortResult u = truth.Undistort(truth.NormalizedFromPixel(pixel));
      if (!u.converged) continue;
      const Eigen::Vector2d d = estimate.Distort(u.normalized) - truth.Distort(u.normalized);
      const double e = std::hypot(d.x() * truth.intrinsics().fx, d.y() * truth.intrinsics().fy);
      sum2 += e * e;
      max = std::max(max, e);
      ++n;
    }
  }
  rms = n > 0 ? std::sqrt(sum2 / n) : 0.0;
}

void AddParameter(StereoAccuracyResult& r, const std::string& name, const std::string& unit,
                  double truth, double estimate, double std_dev) {
  ParameterCheck p;
  p.name = name;
  p.unit = unit;
  p.truth = truth;
  p.estimate = estimate;
  p.error = estimate - truth;
  p.std_dev = std_dev;
  p.within_3_sigma = std_dev > 0.0 && std::abs(p.error) <= 3.0 * std_dev;
  r.parameters.push_back(p);
}

void CompareWithTruth(StereoAccuracyResult& r, const StereoCalibrationResult& calib,
                      const sim::Scenario& s) {
  const char* const names[10] = {"fx", "fy", "cx", "cy", "skew", "k1", "k2", "k3", "p1", "p2"};
  for (const bool left : {true, false}) {
    const CameraModel truth = left ? s.rig.left.Model() : s.rig.right.Model();
    const CameraModel& estimate = left ? calib.rig->left() : calib.rig->right();
    const std::vector<double> t = truth.Parameters();
    const std::vector<double> e = estimate.Parameters();
    const std::vector<double>& sd = left ? calib.left_parameter_std : calib.right_parameter_std;
    for (int i = 0; i < 10; ++i) {
      if (i == 4) continue;  // skew is fixed at 0
      AddParameter(r, std::string(left ? "left." : "right.") + names[i], i < 4 ? "px" : "", t[i],
                   e[i], sd.size() == 10 ? sd[i] : 0.0);
    }
    (left ? r.fx_left_error_percent : r.fx_right_error_percent) = 100.0 * (e[0] - t[0]) / t[0];
    (left ? r.fy_left_error_percent : r.fy_right_error_percent) = 100.0 * (e[1] - t[1]) / t[1];
    DistortionEffectImpl(truth, estimate,
                         left ? r.distortion_rms_left_px : r.distortion_rms_right_px,
                         left ? r.distortion_max_left_px : r.distortion_max_right_px);
  }
  const Pose truth = s.right_from_left().WithFrames({}, {});
  const Pose estimate = calib.rig->right_from_left().WithFrames({}, {});
  const Eigen::Vector3d rt = truth.RotationVector();
  const Eigen::Vector3d re = estimate.RotationVector();
  const char* const axes = "xyz";
  const bool have_std = calib.extrinsic_std.size() == 6;
  for (int i = 0; i < 3; ++i) {
    AddParameter(r, std::string("right_from_left.r") + axes[i], "deg", DegFromRad(rt[i]),
                 DegFromRad(re[i]), have_std ? DegFromRad(calib.extrinsic_std[i]) : 0.0);
  }
  for (int i = 0; i < 3; ++i) {
    AddParameter(r, std::string("right_from_left.t") + axes[i], "mm",
                 MmFromM(truth.translation()[i]), MmFromM(estimate.translation()[i]),
                 have_std ? MmFromM(calib.extrinsic_std[3 + i]) : 0.0);
  }
  const PoseDifference d = Difference(estimate, truth);
  r.right_from_left_translation_error_mm = MmFromM(d.translation_m);
  r.right_from_left_rotation_error_deg = DegFromRad(d.rotation_rad);
  const Vector6d ours = estimate.inverse().ToXyzMmEulerDeg();
  const Vector6d true6 = truth.inverse().ToXyzMmEulerDeg();
  for (int i = 0; i < 6; ++i) {
    r.left_from_right_xyz_mm_abg_deg.push_back(i < 3 ? ours[i] : WrapDeg360(ours[i]));
    r.left_from_right_truth_xyz_mm_abg_deg.push_back(i < 3 ? true6[i] : WrapDeg360(true6[i]));
  }
}

}  // namespace

// Plate lying on the table; the cameras move around it (equivalent to moving the plate).
Pose WorldFromPlate() { return Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.001)); }

void DistortionEffect(const CameraModel& truth, const CameraModel& estimate, double& rms_px,
                      double& max_px) {
  DistortionEffectImpl(truth, estimate, rms_px, max_px);
}

PlateScene MakePlateScene(const sim::Scenario& scenario) {
  PlateScene scene;
  scene.scenario = scenario;
  bool found = false;
  for (const auto& p : scenario.workstation.patterns) {
    if (p.kind == sim::PatternKind::kCalibrationPlate) {
      scene.placement = p;
      found = true;
      break;
    }
  }
  Require(found, "the scenario has no calibration plate (workstation.patterns)");
  scene.placement.world_from_plane = WorldFromPlate();
  scene.scenario.workstation.patterns = {scene.placement};
  scene.scenario.workstation.parts.clear();
  scene.plate = PlateFromScenario(scene.placement.plate);
  return scene;
}

std::vector<Pose> CalibrationPlacements(const StereoAccuracyOptions& options) {
  return CalibrationPlacementsFor(options, MakePlateScene(options.scenario).placement.plate);
}

StereoCalibrationResult CalibrateWithPerspectiveCorrection(int width, int height,
                                                           const CirclePlate& plate,
                                                           std::vector<PlateDetection>& left,
                                                           std::vector<PlateDetection>& right,
                                                           int iterations) {
  const std::vector<Eigen::Vector3d> nominal = plate.MarkCentres();
  auto observations = [](const std::vector<PlateDetection>& detections) {
    std::vector<PlateObservation> obs;
    for (const PlateDetection& d : detections) obs.push_back(d.ToObservation());
    return obs;
  };
  // Only the last solve's covariance is reported; the earlier ones only feed the correction.
  CalibrationOptions intermediate;
  intermediate.compute_covariance = false;
  StereoCalibrationResult calib =
      CalibrateStereo(width, height, nominal, observations(left), observations(right),
                      iterations > 0 ? intermediate : CalibrationOptions{});
  for (int it = 0; it < iterations && calib.IsUsable(); ++it) {
    for (std::size_t v = 0; v < left.size(); ++v) {
      if (!calib.left_views[v].used) continue;
      const Pose left_from_plate = calib.left_views[v].camera_from_plate.WithFrames({}, {});
      CorrectMarkCentres(left[v], plate, calib.rig->left(), left_from_plate);
      CorrectMarkCentres(right[v], plate, calib.rig->right(),
                         calib.rig->right_from_left().WithFrames({}, {}) * left_from_plate);
    }
    calib = CalibrateStereo(width, height, nominal, observations(left), observations(right),
                            it + 1 < iterations ? intermediate : CalibrationOptions{});
  }
  return calib;
}

std::vector<std::string> StereoAccuracyOptions::Validate() const {
  std::vector<std::string> problems;
  for (const auto& p : sim::ValidateScenario(scenario)) problems.push_back("scenario." + p);
  if (views < 6 || views > 500)
    problems.push_back("views: must be within 6..500, got " + std::to_string(views));
  if (static_measurements < 2 || static_measurements > 1000) {
    problems.push_back("static_measurements: must be within 2..1000, got " +
                       std::to_string(static_measurements));
  }
  if (placements < 3 || placements > 1000) {
    problems.push_back("placements: must be within 3..1000, got " + std::to_string(placements));
  }
  if (!(max_tilt_deg > 0.0 && max_tilt_deg <= 60.0)) {
    problems.push_back("max_tilt_deg: must be within (0, 60], got " + std::to_string(max_tilt_deg));
  }
  if (!(working_distance_m >= 0.40 && working_distance_m <= 0.50)) {
    problems.push_back("working_distance_m: must be within 0.40..0.50 (the depth of field), got " +
                       std::to_string(working_distance_m));
  }
  if (perspective_iterations < 0 || perspective_iterations > 10) {
    problems.push_back("perspective_iterations: must be within 0..10, got " +
                       std::to_string(perspective_iterations));
  }
  std::size_t plates = 0;
  for (const auto& p : scenario.workstation.patterns)
    plates += p.kind == sim::PatternKind::kCalibrationPlate;
  if (plates == 0) problems.push_back("scenario.workstation.patterns: needs a calibration_plate");
  return problems;
}

StereoAccuracyResult RunStereoAccuracyExperiment(const StereoAccuracyOptions& options) {
  ThrowIfProblems("stereo-accuracy options", options.Validate());
  StereoAccuracyResult r;
  const PlateScene plate_scene = MakePlateScene(options.scenario);
  const sim::Scenario& s = plate_scene.scenario;
  const sim::PatternPlacement& plate_placement = plate_scene.placement;
  const CirclePlate& plate = plate_scene.plate;
  r.width_px = s.rig.left.width_px;
  r.height_px = s.rig.left.height_px;
  r.seed = options.seed;

  Pose world_from_left = Pose::Identity();
  sim::SimulatedCameraPair cameras(s, [&world_from_left] { return world_from_left; });
  cameras.Open();
  const Pose world_from_plate = WorldFromPlate();
  auto grab = [&](const Pose& left_from_plate) {
    world_from_left = world_from_plate * left_from_plate.inverse();
    const auto start = Clock::now();
    FramePair pair = cameras.Grab();
    r.render_s += Seconds(start);
    return pair;
  };

  // 1. Calibration views.
  const std::vector<Pose> placements = CalibrationPlacementsFor(options, plate_placement.plate);
  std::vector<Detected> detections;
  for (std::size_t v = 0; v < placements.size(); ++v) {
    const FramePair pair = grab(placements[v]);
    const auto start = Clock::now();
    Detected d = DetectBoth(pair, plate);
    r.detect_s += Seconds(start);
    ++r.views_rendered;
    if (!d.found) {
      r.rejected_views.push_back("view " + std::to_string(v) + ": " + d.why);
      continue;
    }
    detections.push_back(std::move(d));
  }
  r.views_detected = static_cast<int>(detections.size());
  std::vector<PlateDetection> left_detections;
  std::vector<PlateDetection> right_detections;
  for (const Detected& d : detections) {
    left_detections.push_back(d.left);
    right_detections.push_back(d.right);
  }
  const int w = s.rig.left.width_px;
  const int h = s.rig.left.height_px;
  const auto start = Clock::now();
  const StereoCalibrationResult calib = CalibrateWithPerspectiveCorrection(
      w, h, plate, left_detections, right_detections, options.perspective_iterations);
  r.calibrate_s = Seconds(start);
  auto observations = [](const std::vector<PlateDetection>& list) {
    std::vector<PlateObservation> obs;
    for (const PlateDetection& d : list) obs.push_back(d.ToObservation());
    return obs;
  };
  if (!calib.IsUsable()) {
    r.message = "stereo calibration failed: " + calib.message;
    return r;
  }
  for (std::size_t v = 0; v < calib.left_views.size(); ++v) {
    if (calib.left_views[v].outlier || calib.right_views[v].outlier) {
      r.rejected_views.push_back("detected view " + std::to_string(v) + " flagged: " +
                                 calib.left_views[v].reason + " " + calib.right_views[v].reason);
    }
  }
  r.mean_error_left_px = calib.mean_error_left_px;
  r.mean_error_right_px = calib.mean_error_right_px;
  r.rms_px = calib.rms_px;
  r.rectification_error_px = calib.rectification_error_px;
  r.best_single_view_rectification_error_px = calib.best_single_view_rectification_error_px;
  const StereoRig true_rig(s.rig.left.Model(), s.rig.right.Model(), s.right_from_left());
  r.rectification_error_truth_px =
      RectificationError(true_rig, observations(left_detections), observations(right_detections));
  CompareWithTruth(r, calib, s);
  const StereoRig& rig = *calib.rig;

  // True P0..P3 and marks of the as-built plate, plate frame.
  const pattern::PlanarPattern* built = nullptr;
  for (const auto& plane : cameras.scene().planes) {
    if (plane.name == plate_placement.name) built = &plane.pattern;
  }
  Require(built != nullptr, "the rendered scene lacks the plate");
  std::array<Eigen::Vector3d, 4> true_corners{};
  for (int k = 0; k < 4; ++k) {
    const auto f = built->FindFeaturePoint("P" + std::to_string(k));
    Require(f.has_value(), "the plate pattern lacks P" + std::to_string(k));
    true_corners[k] = Eigen::Vector3d(f->truth.x(), f->truth.y(), 0.0);
  }
  std::vector<Eigen::Vector3d> true_marks(plate.MarkCount());
  for (int id = 0; id < plate.MarkCount(); ++id) {
    const auto f = built->FindFeaturePoint("mark_" + std::to_string(id / plate.cols) + "_" +
                                           std::to_string(id % plate.cols));
    Require(f.has_value(), "the plate pattern lacks mark " + std::to_string(id));
    true_marks[id] = Eigen::Vector3d(f->truth.x(), f->truth.y(), 0.0);
  }

  // 2a. Table 10: the static plate.
  {
    const Pose left_from_plate =
        CameraFromPlate(0.0, 0.0, 10.0, Eigen::Vector3d(0.03, 0.0, options.working_distance_m));
    std::vector<double> coords[4][3];
    std::vector<double> dists[4];
    std::vector<double> mono_dists[2][4];
    for (int i = 0; i < options.static_measurements; ++i) {
      const FramePair pair = grab(left_from_plate);
      Detected d = DetectBoth(pair, plate);
      // Table 8: each camera alone, from its uncorrected detection (Measure corrects in place).
      for (int c = 0; c < 2 && d.found; ++c) {
        std::string mono_why;
        const auto mono = MeasureMono(c == 0 ? rig.left() : rig.right(), plate,
                                      c == 0 ? d.left : d.right, mono_why);
        if (!mono) {
          r.rejected_measurements.push_back("static " + std::to_string(i) + " c" +
                                            std::to_string(c + 1) + " alone: " + mono_why);
          continue;
        }
        for (int k = 0; k < 4; ++k) mono_dists[c][k].push_back(MmFromM((*mono)[k]));
      }
      std::string why = d.why;
      std::optional<Measurement> m;
      if (d.found) m = Measure(rig, plate, d, why);
      if (!m) {
        r.rejected_measurements.push_back("static " + std::to_string(i) + ": " + why);
        continue;
      }
      ++r.static_used;
      for (int k = 0; k < 4; ++k) {
        for (int a = 0; a < 3; ++a) coords[k][a].push_back(MmFromM(m->corners_in_left[k][a]));
        dists[k].push_back(MmFromM(m->distances_m[k]));
      }
    }
    if (r.static_used >= 2) {
      const char* const axis_names[3] = {"X", "Y", "Z"};
      for (int a = 0; a < 3; ++a) {
        MeasurementStats worst;
        for (int k = 0; k < 4; ++k) {
          MeasurementStats st = Stats(axis_names[a], coords[k][a], 0.0);
          if (k == 0 || st.range > worst.range) worst = st;
        }
        r.static_axes.push_back(worst);
      }
      for (int k = 0; k < 4; ++k) {
        r.static_distances.push_back(Stats(kPairNames[k], dists[k], MmFromM(plate.frame_size_m)));
      }
    }
    const double nominal_mm = MmFromM(plate.frame_size_m);
    for (int c = 0; c < 2; ++c) {
      MonoPlaneMeasurement t;
      t.camera = c == 0 ? "c1" : "c2";
      t.used = static_cast<int>(mono_dists[c][0].size());
      const CameraModel& camera = c == 0 ? rig.left() : rig.right();
      t.err_calib_px = c == 0 ? calib.mean_error_left_px : calib.mean_error_right_px;
      t.active_area_px = camera.height();
      t.fov_mm = camera.height() * MmFromM(options.working_distance_m) / camera.intrinsics().fy;
      t.err_meas_mm = t.fov_mm / t.active_area_px * t.err_calib_px;       // Eq. 96
      t.tolerance_mm = MmFromM(plate.tolerance_m) + 2.0 * t.err_meas_mm;  // Eq. 97
      if (t.used >= 2) {
        for (int k = 0; k < 4; ++k) {
          t.distances.push_back(Stats(kPairNames[k], mono_dists[c][k], nominal_mm));
          t.max_abs_deviation_mm =
              std::max(t.max_abs_deviation_mm, std::abs(nominal_mm - t.distances.back().mean));
        }
        t.within_tolerance = t.max_abs_deviation_mm <= t.tolerance_mm;
      }
      r.table8.push_back(t);
    }
  }

  // 2b. Figure 77 / 79: placements in a plane.
  std::vector<double> dists[4];
  std::vector<Eigen::Vector3d> plane_points;
  double mark_sum2 = 0.0, corner_sum2 = 0.0, dist_sum2 = 0.0;
  int mark_n = 0, corner_n = 0, dist_n = 0;
  Eigen::Vector3d mark_bias = Eigen::Vector3d::Zero();
  const std::vector<Pose> in_plane =
      PlanePlacements(options, plate_placement.plate, options.placements, "plane");
  for (std::size_t i = 0; i < in_plane.size(); ++i) {
    const FramePair pair = grab(in_plane[i]);
    Detected d = DetectBoth(pair, plate);
    std::string why = d.why;
    std::optional<Measurement> m;
    if (d.found) m = Measure(rig, plate, d, why);
    if (!m) {
      r.rejected_measurements.push_back("placement " + std::to_string(i) + ": " + why);
      continue;
    }
    ++r.placements_used;
    // Ground truth of this placement (true left camera pose of the grab).
    const Pose left_from_plate_true =
        cameras.TrueWorldFromLeft().WithFrames({}, {}).inverse() * world_from_plate;
    for (std::size_t j = 0; j < m->ids.size(); ++j) {
      plane_points.push_back(m->marks_in_left[j]);
      const Eigen::Vector3d e = m->marks_in_left[j] - left_from_plate_true * true_marks[m->ids[j]];
      mark_sum2 += e.squaredNorm();
      mark_bias += e;
      r.mark_error_max_mm = std::max(r.mark_error_max_mm, MmFromM(e.norm()));
      ++mark_n;
    }
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d e = m->corners_in_left[k] - left_from_plate_true * true_corners[k];
      corner_sum2 += e.squaredNorm();
      r.corner_error_max_mm = std::max(r.corner_error_max_mm, MmFromM(e.norm()));
      ++corner_n;
      dists[k].push_back(MmFromM(m->distances_m[k]));
      const double true_distance = (true_corners[kPairs[k][0]] - true_corners[kPairs[k][1]]).norm();
      const double de = MmFromM(m->distances_m[k] - true_distance);
      dist_sum2 += de * de;
      ++dist_n;
    }
  }
  if (r.placements_used < 3) {
    r.message = std::to_string(r.placements_used) + " of " + std::to_string(options.placements) +
                " placements in the plane could be measured (need 3)";
    return r;
  }
  r.mark_error_rms_mm = MmFromM(std::sqrt(mark_sum2 / mark_n));
  mark_bias /= mark_n;
  r.mark_error_mean_xyz_mm = {MmFromM(mark_bias.x()), MmFromM(mark_bias.y()),
                              MmFromM(mark_bias.z())};
  r.corner_error_rms_mm = MmFromM(std::sqrt(corner_sum2 / corner_n));
  r.distance_error_rms_mm = std::sqrt(dist_sum2 / dist_n);
  const double nominal_mm = MmFromM(plate.frame_size_m);
  for (int k = 0; k < 4; ++k) {
    r.distances.push_back(Stats(kPairNames[k], dists[k], nominal_mm));
    r.max_abs_mean_deviation_mm =
        std::max(r.max_abs_mean_deviation_mm, std::abs(nominal_mm - r.distances.back().mean));
    r.distance_tol_mm = std::max(r.distance_tol_mm, r.distances.back().tol);
  }
  r.manufacturer_tol_mm = MmFromM(plate.tolerance_m);
  // Eq. 98–99 take the full widths (the thesis's 0.06 for ±0.03, 0.1 for ±0.05).
  r.tol_xy_worst_mm = WorstCaseError(r.max_abs_mean_deviation_mm, 2.0 * r.manufacturer_tol_mm,
                                     2.0 * r.distance_tol_mm);
  r.tol_xy_best_mm = BestCaseError(2.0 * r.distance_tol_mm);
  const PlaneFit plane = FitPlane(plane_points);
  r.plane_points = static_cast<int>(plane_points.size());
  r.plane_range_mm = MmFromM(plane.deviation.range);
  r.tol_z_mm = MmFromM(ThesisTol(plane.deviation.std_dev));
  r.tol_stereo_worst_mm = CombinedTolerance(r.tol_xy_worst_mm, r.tol_z_mm);
  r.tol_stereo_best_mm = CombinedTolerance(r.tol_xy_best_mm, r.tol_z_mm);
  r.ok = true;
  std::ostringstream msg;
  msg.precision(3);
  msg << calib.message << "; " << r.placements_used << " placements measured, tol_Stereo_w ±"
      << r.tol_stereo_worst_mm << " mm";
  r.message = msg.str();
  return r;
}

std::string StereoAccuracyJson(const StereoAccuracyResult& r) {
  using nlohmann::json;
  auto stats = [](const std::vector<MeasurementStats>& list) {
    json rows = json::array();
    for (const auto& m : list) {
      rows.push_back({{"name", m.name},
                      {"count", m.count},
                      {"mean_mm", m.mean},
                      {"std_mm", m.std_dev},
                      {"min_mm", m.min},
                      {"max_mm", m.max},
                      {"range_mm", m.range},
                      {"tol_mm", m.tol},
                      {"truth_mm", m.truth}});
    }
    return rows;
  };
  json parameters = json::array();
  for (const auto& p : r.parameters) {
    parameters.push_back({{"name", p.name},
                          {"unit", p.unit},
                          {"truth", p.truth},
                          {"estimate", p.estimate},
                          {"error", p.error},
                          {"std", p.std_dev},
                          {"within_3_sigma", p.within_3_sigma}});
  }
  json table8 = {{"method",
                  "mean over the static grabs (thesis: one measurement); per camera "
                  "PnP of its own perspective-corrected marks, marks' rays on the plate "
                  "plane, plane homography to P0..P3"},
                 {"thesis_tol_mm", kThesisTable8TolMm},
                 {"cameras", json::array()}};
  for (std::size_t c = 0; c < r.table8.size(); ++c) {
    const MonoPlaneMeasurement& t = r.table8[c];
    table8["cameras"].push_back(
        {{"camera", t.camera},
         {"used", t.used},
         {"distances", stats(t.distances)},
         {"thesis_mm", std::vector<double>(kThesisTable8[c], kThesisTable8[c] + 4)},
         {"err_calib_px", t.err_calib_px},
         {"active_area_px", t.active_area_px},
         {"fov_mm", t.fov_mm},
         {"eq96_err_meas_mm", t.err_meas_mm},
         {"eq97_tol_mm", t.tolerance_mm},
         {"max_abs_deviation_mm", t.max_abs_deviation_mm},
         {"within_tolerance", t.within_tolerance}});
  }
  json root = {
      {"experiment", "stereo-accuracy"},
      {"thesis_section", "5.2-5.3"},
      {"ok", r.ok},
      {"message", r.message},
      {"resolution_px", {r.width_px, r.height_px}},
      {"seed", r.seed},
      {"calibration",
       {{"views_rendered", r.views_rendered},
        {"views_detected", r.views_detected},
        {"rejected_views", r.rejected_views},
        {"table7_mean_error_px",
         {{"left", r.mean_error_left_px},
          {"right", r.mean_error_right_px},
          {"thesis", kThesisMeanErrorPx}}},
        {"rms_px", r.rms_px},
        {"eq39_rectification_error_px",
         {{"ours", r.rectification_error_px},
          {"true_rig_same_detections", r.rectification_error_truth_px},
          {"thesis", kThesisRectificationPx}}},
        {"eq40_best_single_view_rectification_error_px", r.best_single_view_rectification_error_px},
        {"table9_left_from_right_xyz_mm_abg_deg",
         {{"ours", r.left_from_right_xyz_mm_abg_deg},
          {"truth", r.left_from_right_truth_xyz_mm_abg_deg},
          {"thesis", std::vector<double>(kThesisLeftFromRight, kThesisLeftFromRight + 6)}}}}},
      {"ground_truth",
       {{"parameters", parameters},
        {"fx_fy_error_percent",
         {{"left", {r.fx_left_error_percent, r.fy_left_error_percent}},
          {"right", {r.fx_right_error_percent, r.fy_right_error_percent}}}},
        {"distortion_effect_px",
         {{"left_rms", r.distortion_rms_left_px},
          {"left_max", r.distortion_max_left_px},
          {"right_rms", r.distortion_rms_right_px},
          {"right_max", r.distortion_max_right_px}}},
        {"right_from_left_translation_error_mm", r.right_from_left_translation_error_mm},
        {"right_from_left_rotation_error_deg", r.right_from_left_rotation_error_deg},
        {"triangulated_marks_error_mm",
         {{"rms", r.mark_error_rms_mm},
          {"max", r.mark_error_max_mm},
          {"mean_xyz", r.mark_error_mean_xyz_mm}}},
        {"p0_p3_error_mm", {{"rms", r.corner_error_rms_mm}, {"max", r.corner_error_max_mm}}},
        {"distance_error_rms_mm", r.distance_error_rms_mm}}},
      {"table8_mono_static", table8},
      {"table10_static",
       {{"used", r.static_used},
        {"axes", stats(r.static_axes)},
        {"distances", stats(r.static_distances)},
        {"thesis_range_rep_xyz_mm", {kThesisRangeRep[0], kThesisRangeRep[1], kThesisRangeRep[2]}},
        {"thesis_tol_rep_xyz_mm", {kThesisTolRep[0], kThesisTolRep[1], kThesisTolRep[2]}}}},
      {"figure77_distances",
       {{"used", r.placements_used},
        {"rejected", r.rejected_measurements},
        {"distances", stats(r.distances)},
        {"max_abs_mean_deviation_mm",
         {{"ours", r.max_abs_mean_deviation_mm}, {"thesis", kThesisMaxMeanDeviationMm}}},
        {"tol_mm", {{"ours", r.distance_tol_mm}, {"thesis", kThesisDistanceTolMm}}},
        {"mtol_mm", r.manufacturer_tol_mm}}},
      {"figure79_plane",
       {{"points", r.plane_points},
        {"range_mm", {{"ours", r.plane_range_mm}, {"thesis", kThesisPlaneRangeMm}}},
        {"tol_z_mm", {{"ours", r.tol_z_mm}, {"thesis", kThesisTolZMm}}}}},
      {"eq98_101",
       {{"tol_xy_worst_mm", {{"ours", r.tol_xy_worst_mm}, {"thesis", kThesisTolXyWorstMm}}},
        {"tol_xy_best_mm", {{"ours", r.tol_xy_best_mm}, {"thesis", kThesisTolXyBestMm}}},
        {"tol_stereo_worst_mm",
         {{"ours", r.tol_stereo_worst_mm}, {"thesis", kThesisTolStereoWorstMm}}},
        {"tol_stereo_best_mm",
         {{"ours", r.tol_stereo_best_mm}, {"thesis", kThesisTolStereoBestMm}}}}},
      {"seconds", {{"render", r.render_s}, {"detect", r.detect_s}, {"calibrate", r.calibrate_s}}}};
  return root.dump(2) + "\n";
}

std::string StereoAccuracyMarkdown(const StereoAccuracyResult& r) {
  std::ostringstream md;
  char line[512];
  auto row = [&](const char* format, auto... args) {
    std::snprintf(line, sizeof(line), format, args...);
    md << line;
  };
  md << "## stereo-accuracy (thesis 5.2-5.3), " << r.width_px << "x" << r.height_px << ", seed "
     << r.seed << "\n\n"
     << r.message << "\n\n";
  row("Calibration: %d views rendered, %d with the plate found in both images.\n\n",
      r.views_rendered, r.views_detected);
  for (const auto& why : r.rejected_views) md << "- " << why << "\n";
  md << "\n| figure | thesis | ours |\n|---|---|---|\n";
  row("| Table 7: mean calibration error c1 [px] | %.4f | %.4f |\n", kThesisMeanErrorPx,
      r.mean_error_left_px);
  row("| Table 7: mean calibration error c2 [px] | %.4f | %.4f |\n", kThesisMeanErrorPx,
      r.mean_error_right_px);
  row("| Eq. 39: rectification error (joint solve) [px] | %.3f | %.4f |\n", kThesisRectificationPx,
      r.rectification_error_px);
  row("| Eq. 39 with the true rig, same detections [px] | - | %.4f |\n",
      r.rectification_error_truth_px);
  row("| Eq. 40: best single view's own extrinsics [px] | - | %.4f |\n",
      r.best_single_view_rectification_error_px);
  if (r.left_from_right_xyz_mm_abg_deg.size() == 6) {
    md << "\nTable 9, c1_T_c2 (left_from_right):\n\n| | X [mm] | Y [mm] | Z [mm] | a [deg] | b "
          "[deg] | g [deg] |\n"
          "|---|---|---|---|---|---|---|\n";
    auto six = [&](const char* name, const double* v) {
      row("| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |\n", name, v[0], v[1], v[2], v[3], v[4],
          v[5]);
    };
    six("thesis", kThesisLeftFromRight);
    six("ours", r.left_from_right_xyz_mm_abg_deg.data());
    six("truth", r.left_from_right_truth_xyz_mm_abg_deg.data());
  }
  md << "\nGround truth (the thesis could not measure these):\n\n"
        "| parameter | truth | ours | error | reported sigma | within 3 sigma "
        "|\n|---|---|---|---|---|---|\n";
  for (const auto& p : r.parameters) {
    row("| %s%s%s%s | %.6g | %.6g | %.3g | %.3g | %s |\n", p.name.c_str(),
        p.unit.empty() ? "" : " [", p.unit.c_str(), p.unit.empty() ? "" : "]", p.truth, p.estimate,
        p.error, p.std_dev, p.within_3_sigma ? "yes" : "NO");
  }
  row("\nfx/fy error: left %+.4f %% / %+.4f %%, right %+.4f %% / %+.4f %%.\n",
      r.fx_left_error_percent, r.fy_left_error_percent, r.fx_right_error_percent,
      r.fy_right_error_percent);
  row("Distortion effect over the image: left rms %.4f px (max %.4f), right rms %.4f px (max "
      "%.4f).\n",
      r.distortion_rms_left_px, r.distortion_max_left_px, r.distortion_rms_right_px,
      r.distortion_max_right_px);
  row("right_from_left error: %.4f mm, %.5f deg.\n", r.right_from_left_translation_error_mm,
      r.right_from_left_rotation_error_deg);
  if (r.table8.size() == 2) {
    md << "\nTable 8, each camera alone on the static plate (mean over the grabs; the thesis took "
          "one "
          "measurement), nominal 112.5 mm:\n\n"
          "| [mm] | P0/P1 | P2/P3 | P0/P2 | P1/P3 | Eq. 96 err_meas | Eq. 97 tol | max dev | "
          "verdict |\n"
          "|---|---|---|---|---|---|---|---|---|\n";
    for (int c = 0; c < 2; ++c) {
      const MonoPlaneMeasurement& t = r.table8[c];
      row("| %s thesis | %.3f | %.3f | %.3f | %.3f | 0.021 | ±%.3f | %.3f | within |\n",
          t.camera.c_str(), kThesisTable8[c][0], kThesisTable8[c][1], kThesisTable8[c][2],
          kThesisTable8[c][3], kThesisTable8TolMm,
          0.043);  // 112.5 - 112.457 (c1), 112.543 - 112.5 (c2)
      if (t.distances.size() == 4) {
        row("| %s ours (%d grabs) | %.4f | %.4f | %.4f | %.4f | %.4f | ±%.4f | %.4f | %s |\n",
            t.camera.c_str(), t.used, t.distances[0].mean, t.distances[1].mean, t.distances[2].mean,
            t.distances[3].mean, t.err_meas_mm, t.tolerance_mm, t.max_abs_deviation_mm,
            t.within_tolerance ? "within" : "OUTSIDE");
        row("| %s ours std | %.4f | %.4f | %.4f | %.4f | | | | |\n", t.camera.c_str(),
            t.distances[0].std_dev, t.distances[1].std_dev, t.distances[2].std_dev,
            t.distances[3].std_dev);
      }
    }
    row("\nEq. 96 inputs (thesis: 450 mm / 2048 px, 0.0968 px): FOV c1 %.1f mm, c2 %.1f mm (image "
        "height at the working distance, calibrated fy) over %d px; err_calib c1 %.4f px, c2 %.4f "
        "px.\n",
        r.table8[0].fov_mm, r.table8[1].fov_mm, r.table8[0].active_area_px,
        r.table8[0].err_calib_px, r.table8[1].err_calib_px);
  }
  if (!r.static_axes.empty()) {
    row("\nTable 10, static plate (%d measurements; worst of P0..P3 per axis, left camera "
        "frame):\n\n",
        r.static_used);
    md << "| [mm] | X | Y | Z |\n|---|---|---|---|\n";
    row("| range_rep thesis | %.3f | %.3f | %.3f |\n", kThesisRangeRep[0], kThesisRangeRep[1],
        kThesisRangeRep[2]);
    row("| range_rep ours | %.4f | %.4f | %.4f |\n", r.static_axes[0].range, r.static_axes[1].range,
        r.static_axes[2].range);
    row("| tol_rep thesis | ±%.3f | ±%.3f | ±%.3f |\n", kThesisTolRep[0], kThesisTolRep[1],
        kThesisTolRep[2]);
    row("| tol_rep ours | ±%.4f | ±%.4f | ±%.4f |\n", r.static_axes[0].tol, r.static_axes[1].tol,
        r.static_axes[2].tol);
    md << "\nStatic distances: ";
    for (const auto& d : r.static_distances)
      row("%s range %.4f tol ±%.4f; ", d.name.c_str(), d.range, d.tol);
    md << "\n";
  }
  row("\nFigure 77, %d placements in a plane (nominal 112.5 mm; true frame distances are "
      "nominal):\n\n",
      r.placements_used);
  md << "| [mm] | mean | min | max | std | tol |\n|---|---|---|---|---|---|\n";
  for (const auto& d : r.distances) {
    row("| %s | %.4f | %.4f | %.4f | %.4f | ±%.4f |\n", d.name.c_str(), d.mean, d.min, d.max,
        d.std_dev, d.tol);
  }
  for (const auto& why : r.rejected_measurements) md << "- rejected: " << why << "\n";
  md << "\n| figure | thesis | ours |\n|---|---|---|\n";
  row("| max abs(nominal - mean) [mm] | %.3f | %.4f |\n", kThesisMaxMeanDeviationMm,
      r.max_abs_mean_deviation_mm);
  row("| tol of the distances [mm] | ±%.3f | ±%.4f |\n", kThesisDistanceTolMm, r.distance_tol_mm);
  row("| Eq. 98 tol_XY_w [mm] | ±%.3f | ±%.4f |\n", kThesisTolXyWorstMm, r.tol_xy_worst_mm);
  row("| Eq. 99 tol_XY_b [mm] | ±%.3f | ±%.4f |\n", kThesisTolXyBestMm, r.tol_xy_best_mm);
  row("| Figure 79 range (%d points) [mm] | %.3f | %.4f |\n", r.plane_points, kThesisPlaneRangeMm,
      r.plane_range_mm);
  row("| Figure 79 tol_Z [mm] | ±%.3f | ±%.4f |\n", kThesisTolZMm, r.tol_z_mm);
  row("| Eq. 100 tol_Stereo_w [mm] | ±%.2f | ±%.4f |\n", kThesisTolStereoWorstMm,
      r.tol_stereo_worst_mm);
  row("| Eq. 101 tol_Stereo_b [mm] | ±%.2f | ±%.4f |\n", kThesisTolStereoBestMm,
      r.tol_stereo_best_mm);
  if (r.mark_error_mean_xyz_mm.size() == 3) {
    row("\nTrue 3D error (left camera frame): triangulated marks rms %.4f mm, max %.4f mm, mean "
        "(%+.4f, %+.4f, %+.4f) mm; P0..P3 rms %.4f mm, max %.4f mm; distances rms %.4f mm.\n",
        r.mark_error_rms_mm, r.mark_error_max_mm, r.mark_error_mean_xyz_mm[0],
        r.mark_error_mean_xyz_mm[1], r.mark_error_mean_xyz_mm[2], r.corner_error_rms_mm,
        r.corner_error_max_mm, r.distance_error_rms_mm);
  }
  row("\nTime: render %.1f s, detect %.1f s, calibrate %.1f s.\n", r.render_s, r.detect_s,
      r.calibrate_s);
  return md.str();
}

ExperimentReport StereoAccuracyReport(const StereoAccuracyResult& result) {
  return {StereoAccuracyJson(result), StereoAccuracyMarkdown(result)};
}

}  // namespace waymark::experiments
