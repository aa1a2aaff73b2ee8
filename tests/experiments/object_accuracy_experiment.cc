// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/object_accuracy_experiment.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/geometry/statistics.h"
#include "engine/pattern/planar_pattern.h"
#include "tests/experiments/clutter_experiment.h"
#include "tests/experiments/line2d_baseline.h"

namespace waymark::experiments {

using detection::StereoMethod;

const char* ToString(Illumination illumination) {
  switch (illumination) {
    case Illumination::kAllSides:
      return "all_sides";
    case Illumination::kGrazing:
      return "grazing";
    case Illumination::kShadowedChamfer:
      return "shadowed_chamfer";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

Eigen::Matrix3d RotX(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d RotZ(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// Where the optical axis of `world_from_camera` meets the plane z = z_m.
Eigen::Vector3d AxisOnPlane(const Pose& world_from_camera, double z_m) {
  const Eigen::Vector3d o = world_from_camera.translation();
  const Eigen::Vector3d d = world_from_camera.rotation().col(2);
  return o + d * ((z_m - o.z()) / d.z());
}

Eigen::Vector3d TowardsLight(double elevation_deg, double azimuth_deg) {
  const double e = RadFromDeg(elevation_deg), a = RadFromDeg(azimuth_deg);
  return Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
}

// A progress sink mapping [0, 1] of a stage onto [lo, hi] of the whole run.
class SubProgress final : public ProgressSink {
 public:
  SubProgress(ProgressSink& parent, double lo, double hi) : parent_(parent), lo_(lo), hi_(hi) {}
  void Report(double fraction, std::string_view stage) override {
    parent_.Report(lo_ + (hi_ - lo_) * std::clamp(fraction, 0.0, 1.0), stage);
  }

 private:
  ProgressSink& parent_;
  double lo_, hi_;
};

}  // namespace

// --- the bench ------------------------------------------------------------------------------

PartBench::PartBench(const sim::Scenario& scenario, const PartBenchOptions& options)
    : scenario_(scenario), options_(options) {
  scenario_.workstation.patterns.clear();
  scenario_.workstation.parts.clear();
  scene_ = sim::BuildScene(scenario_);
  const double plate_top = MFromMm(options_.plate_thickness_mm);
  world_from_plate_ = Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, plate_top));
  scene_.planes.push_back({"measurement_plate", world_from_plate_,
                           pattern::MakeUniformPlane("measurement_plate", options_.plate_size_x_mm,
                                                     options_.plate_size_y_mm, 0.75)});
  scene_.planes.back().pattern.Prepare();
  fixed_planes_ = scene_.planes.size();
  real_mesh_ = sim::LoadPartModel(scenario_, "builtin:demo_real", 0.001);
  cad_mesh_ = sim::LoadPartModel(scenario_, "builtin:demo_cad", 0.001);
  sim::ScenePart part;
  part.name = "demo_part";
  part.real_mesh = real_mesh_;
  part.cad_mesh = cad_mesh_;
  part.reflectance = 0.55;
  scene_.parts.push_back(part);
  renderer_ = std::make_unique<sim::Renderer>(scene_, scenario_.render);
  rig_ = StereoRig(scenario_.rig.left.Model(), scenario_.rig.right.Model(),
                   scenario_.right_from_left());
  // The part's origin (top face) lies in z = plate top + part thickness.
  const double origin_z = plate_top - cad_mesh_->BoundsMin().z();
  const Eigen::Matrix3d r = RotX(kPi) * RotX(RadFromDeg(options_.tilt_deg));
  const Eigen::Vector3d target(0.0, 0.0, origin_z);
  world_from_left_ = Pose(r, target - options_.distance_m * r.col(2));
  const Pose left_from_right = scenario_.rig.left_from_right.WithFrames({}, {});
  world_from_right_ = world_from_left_ * left_from_right;
  // Put the plate centre below the middle of the two optical axes' hits.
  const Eigen::Vector3d middle =
      0.5 * (AxisOnPlane(world_from_left_, origin_z) + AxisOnPlane(world_from_right_, origin_z));
  world_from_left_ = Pose(r, world_from_left_.translation() - (middle - target));
  world_from_right_ = world_from_left_ * left_from_right;
  world_from_part_ = WorldFromPart(0.0, 0.0, 0.0);
  scene_.parts[0].world_from_object = world_from_part_;
  SetIllumination(Illumination::kAllSides);
}

Pose PartBench::WorldFromPart(double x_m, double y_m, double yaw_rad) const {
  const double origin_z = world_from_plate_.translation().z() - cad_mesh_->BoundsMin().z();
  return Pose(RotZ(yaw_rad), Eigen::Vector3d(x_m, y_m, origin_z));
}

void PartBench::SetPartPose(const Pose& world_from_part) {
  world_from_part_ = world_from_part;
  if (!scene_.parts.empty()) scene_.parts[0].world_from_object = world_from_part;
}

void PartBench::RemovePart() {
  scene_.parts.clear();
  has_part_ = false;
  renderer_ = std::make_unique<sim::Renderer>(scene_, scenario_.render);
}

void PartBench::SetIllumination(Illumination illumination) {
  scene_.lights.clear();
  sim::LightOptions light;
  switch (illumination) {
    case Illumination::kAllSides:
      // A diffuse "from all sides" set-up (ring light, diffuser): mostly ambient, one light
      // straight above whose shadow hides under the part. Four hard side lights at 55° cast four
      // overlapping shadow fringes around the part, edges the CAD model does not have.
      scene_.ambient = 0.6;
      light.direction = Eigen::Vector3d::UnitZ();
      light.intensity = 0.5;
      scene_.lights.push_back(light);
      break;
    case Illumination::kGrazing:
      scene_.ambient = 0.05;
      light.direction = TowardsLight(8.0, 30.0);
      light.intensity = 0.8;
      scene_.lights.push_back(light);
      break;
    case Illumination::kShadowedChamfer:
      scene_.ambient = 0.03;
      light.direction = TowardsLight(25.0, 180.0);
      light.intensity = 0.9;
      scene_.lights.push_back(light);
      break;
  }
}

void PartBench::AddPlane(sim::ScenePlane plane) { scene_.planes.push_back(std::move(plane)); }

void PartBench::ClearExtraPlanes() { scene_.planes.resize(fixed_planes_); }

bool PartBench::PartInView(const Pose& world_from_part) const {
  const Eigen::Vector3d lo = cad_mesh_->BoundsMin(), hi = cad_mesh_->BoundsMax();
  const auto inside = [&](const CameraModel& camera, const Pose& world_from_camera) {
    const Pose camera_from_part = world_from_camera.inverse() * world_from_part;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d p((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(),
                              (c & 4) ? hi.z() : lo.z());
      const auto px = camera.Project(camera_from_part * p);
      const double m = options_.margin_px;
      if (!px || px->x() < m || px->y() < m || px->x() > camera.width() - 1 - m ||
          px->y() > camera.height() - 1 - m) {
        return false;
      }
    }
    return true;
  };
  return inside(rig_.left(), world_from_left_) && inside(rig_.right(), world_from_right_);
}

Eigen::Vector3d PartBench::ViewAngles(const Pose& world_from_part, bool right) const {
  const Pose& world_from_camera = right ? world_from_right_ : world_from_left_;
  const Eigen::Vector3d p = (world_from_part.inverse() * world_from_camera).translation();
  const double distance = p.norm();
  return {DegFromRad(std::asin(p.z() / distance)), DegFromRad(std::atan2(p.y(), p.x())), distance};
}

void PartBench::Render() {
  const auto start = Clock::now();
  left_ = renderer_->RenderOptics(rig_.left(), scenario_.rig.left, world_from_left_);
  right_ = renderer_->RenderOptics(rig_.right(), scenario_.rig.right, world_from_right_);
  render_seconds_ += SecondsSince(start);
}

FramePair PartBench::Expose(std::uint64_t exposure_index) const {
  Require(left_.width > 0, "PartBench::Expose before Render");
  FramePair pair;
  pair.pair_id = exposure_index;
  const auto& e = scenario_.exposure;
  pair.left =
      sim::ExposeImage(left_, scenario_.noise, e.exposure_us, e.gain_db, e.electrons_per_us,
                       MixSeed(MixSeed(scenario_.seed, HashName("part:left")), exposure_index));
  pair.right =
      sim::ExposeImage(right_, scenario_.noise, e.exposure_us, e.gain_db, e.electrons_per_us,
                       MixSeed(MixSeed(scenario_.seed, HashName("part:right")), exposure_index));
  return pair;
}

Pose PartBench::TrueLeftFromPart() const {
  Require(has_part_, "PartBench: no part in the scene");
  return world_from_left_.inverse() * world_from_part_;
}

// Clutter scene content: a clutter pattern, square markers, a calibration plate and plain
// plates on the measurement plate, all random.
void AddClutter(PartBench& bench, std::uint64_t seed) {
  Random rng(seed);
  sim::Scenario s = bench.scenario();
  s.workstation.parts.clear();
  s.workstation.patterns.clear();
  const double top = MFromMm(10.0);
  const auto on_plate = [&](double lift_m) {
    return Pose(RotZ(rng.Uniform(-kPi, kPi)),
                Eigen::Vector3d(rng.Uniform(-0.12, 0.12), rng.Uniform(-0.09, 0.09), top + lift_m));
  };
  const int markers = 1 + static_cast<int>(rng.Uniform() * 3.0);
  for (int k = 0; k < markers; ++k) {
    sim::PatternPlacement m;
    m.kind = sim::PatternKind::kSquareMarker;
    m.marker_id = 5 + static_cast<int>(rng.Uniform() * 20.0);
    m.name = "marker_" + std::to_string(k);
    m.marker_size_mm = rng.Uniform(40.0, 80.0);
    m.world_from_plane = on_plate(0.0008 + 0.0002 * k);
    s.workstation.patterns.push_back(m);
  }
  if (rng.Uniform() < 0.5) {
    sim::PatternPlacement plate;
    plate.kind = sim::PatternKind::kCalibrationPlate;
    plate.name = "calibration_plate";
    plate.world_from_plane = on_plate(0.002);
    s.workstation.patterns.push_back(plate);
  }
  for (int k = 0; k < 2; ++k) {
    sim::PatternPlacement u;
    u.kind = sim::PatternKind::kUniform;
    u.name = "plain_plate_" + std::to_string(k);
    u.size_x_mm = rng.Uniform(50.0, 140.0);
    u.size_y_mm = rng.Uniform(30.0, 90.0);
    u.reflectance = rng.Uniform(0.1, 0.9);
    u.world_from_plane = on_plate(0.0003 + 0.0001 * k);
    s.workstation.patterns.push_back(u);
  }
  const sim::Scene scene = sim::BuildScene(s);
  bench.AddPlane({"clutter", on_plate(0.0002),
                  MakeClutterPattern(MixSeed(seed, HashName("clutter")), 40, 0.2)});
  for (const auto& plane : scene.planes) {
    if (plane.name != "table") bench.AddPlane(plane);
  }
}

sim::Scenario ScenarioAtResolution(const sim::Scenario& scenario, int divisor) {
  Require(divisor == 1 || divisor == 2 || divisor == 4,
          "resolution divisor must be 1, 2 or 4, got " + std::to_string(divisor));
  sim::Scenario s = scenario;
  if (divisor != 1) {
    sim::SetResolution(s, scenario.rig.left.width_px / divisor,
                       scenario.rig.left.height_px / divisor);
  }
  return s;
}

StereoRig ScaleRig(const StereoRig& estimate, const StereoRig& true_full,
                   const StereoRig& true_small) {
  const auto scale = [](const CameraModel& est, const CameraModel& full, const CameraModel& small) {
    const double a = static_cast<double>(small.width()) / full.width();
    Intrinsics k = est.intrinsics();
    k.fx *= a;
    k.fy *= a;
    k.skew *= a;
    k.cx = small.intrinsics().cx + a * (est.intrinsics().cx - full.intrinsics().cx);
    k.cy = small.intrinsics().cy + a * (est.intrinsics().cy - full.intrinsics().cy);
    return CameraModel(small.width(), small.height(), k, est.distortion());
  };
  return StereoRig(scale(estimate.left(), true_full.left(), true_small.left()),
                   scale(estimate.right(), true_full.right(), true_small.right()),
                   estimate.right_from_left());
}

// --- options --------------------------------------------------------------------------------

std::vector<std::string> ObjectAccuracyOptions::Validate() const {
  std::vector<std::string> problems;
  const auto check = [&](bool ok, const std::string& message) {
    if (!ok) problems.push_back(message);
  };
  check(!methods.empty(), "methods: at least one method is needed");
  check(grabs >= 2 && grabs <= 10000, "grabs: must be in [2, 10000], got " + std::to_string(grabs));
  check(placements >= 3 && placements <= 10000,
        "placements: must be in [3, 10000], got " + std::to_string(placements));
  check(error_case_grabs >= 1 && error_case_grabs <= 1000,
        "error_case_grabs: must be in [1, 1000], got " + std::to_string(error_case_grabs));
  check(clutter_scenes >= 0 && clutter_scenes <= 100000,
        "clutter_scenes: must be in [0, 100000], got " + std::to_string(clutter_scenes));
  check(clutter_width_px >= 160,
        "clutter_width_px: must be >= 160, got " + std::to_string(clutter_width_px));
  check(reference_grabs >= 0,
        "reference_grabs: must be >= 0, got " + std::to_string(reference_grabs));
  check(
      baseline_roll_step_deg >= 1 && baseline_roll_step_deg <= 90,
      "baseline_roll_step_deg: must be in [1, 90], got " + std::to_string(baseline_roll_step_deg));
  check(position_spacing_x_mm > 0 && position_spacing_y_mm > 0,
        "position_spacing_x_mm/position_spacing_y_mm: must be > 0");
  check(position_tolerance_mm >= 0, "position_tolerance_mm: must be >= 0");
  check(caliper_tol_mm >= 0, "caliper_tol_mm: must be >= 0");
  check(outlier_mm > 0, "outlier_mm: must be > 0");
  check(std::abs(focal_error_mm) < 5.0, "focal_error_mm: must be within ±5 mm");
  for (const auto& p : pose_range.Validate()) problems.push_back("pose_range." + p);
  for (const auto& p : detection.Validate()) problems.push_back("detection." + p);
  for (const auto& p : calibration.Validate()) problems.push_back("calibration." + p);
  return problems;
}

// --- evaluation -----------------------------------------------------------------------------
namespace {

struct Record {
  std::optional<detection::StereoObjectDetection> detection;
  Pose truth;
  double seconds = 0.0;
};

TruthSummary Summarise(const std::vector<const Record*>& records, double outlier_mm) {
  TruthSummary s;
  std::vector<double> mm, deg, seconds;
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  std::map<std::string, int> rules;
  for (const Record* r : records) {
    ++s.attempts;
    seconds.push_back(r->seconds);
    if (!r->detection) continue;
    ++s.detections;
    const PoseDifference d = Difference(r->truth, r->detection->camera_from_object);
    const double e_mm = MmFromM(d.translation_m);
    mm.push_back(e_mm);
    deg.push_back(DegFromRad(d.rotation_rad));
    bias +=
        MmFromM(1.0) * (r->detection->camera_from_object.translation() - r->truth.translation());
    const bool flagged = r->detection->flagged();
    const bool outlier = e_mm > outlier_mm;
    s.flagged += flagged ? 1 : 0;
    s.true_outliers += outlier ? 1 : 0;
    s.missed_outliers += (outlier && !flagged) ? 1 : 0;
    s.good_flagged += (!outlier && flagged) ? 1 : 0;
    for (const auto& f : r->detection->flags) ++rules[f.rule];
  }
  if (!seconds.empty()) {
    const SampleStats t = Describe(seconds);
    s.mean_seconds = t.mean;
    s.max_seconds = t.max;
  }
  if (!mm.empty()) {
    const SampleStats t = Describe(mm), r = Describe(deg);
    s.mean_mm = t.mean;
    s.max_mm = t.max;
    double sq = 0.0;
    for (const double e : mm) sq += e * e;
    s.rms_mm = std::sqrt(sq / static_cast<double>(mm.size()));
    s.mean_deg = r.mean;
    s.max_deg = r.max;
    for (int i = 0; i < 3; ++i) s.bias_mm[static_cast<std::size_t>(i)] = bias[i] / s.detections;
  }
  for (const auto& [rule, count] : rules)
    s.flag_rules.push_back(rule + ": " + std::to_string(count));
  return s;
}

// A plane fit, or nothing for fewer than 3 points or collinear ones (e.g. a quick run).
std::optional<PlaneFit> SafePlaneFit(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 3) return std::nullopt;
  try {
    return FitPlane(points);
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
}

inline constexpr std::array<std::array<int, 2>, 6> kPairs = {
    {{0, 1}, {2, 3}, {0, 2}, {1, 3}, {0, 3}, {1, 2}}};

struct RowData {
  StereoMethod method = StereoMethod::kEct;
  bool true_rig = false;
  std::vector<std::vector<Record>> statics;  // per position, per grab
  std::vector<Record> placements;
};

MethodRow Evaluate(const RowData& data, const ObjectAccuracyOptions& options,
                   const std::vector<Eigen::Vector2d>& true_positions_m,
                   const std::vector<double>& caliper_mm) {
  MethodRow row;
  row.method = data.method;
  row.true_rig = data.true_rig;
  std::vector<const Record*> all_static;
  for (const auto& position : data.statics) {
    std::vector<Vector6d> samples;
    for (const Record& r : position) {
      all_static.push_back(&r);
      if (!r.detection) continue;
      samples.push_back(
          PoseComponents(r.detection->camera_from_object, samples.empty() ? nullptr : &samples[0]));
    }
    row.per_position.push_back(SpreadOf(samples));
  }
  for (const Spread6& s : row.per_position) {
    for (std::size_t c = 0; c < 6; ++c) {
      row.repeatability.range[c] = std::max(row.repeatability.range[c], s.range[c]);
      row.repeatability.tol[c] = std::max(row.repeatability.tol[c], s.tol[c]);
    }
  }
  row.static_truth = Summarise(all_static, options.outlier_mm);

  // Distances per grab between the positions (Figures 82, 85, 88).
  static const std::array<const char*, 6> kNames = {"P0/P1", "P2/P3", "P0/P2",
                                                    "P1/P3", "P0/P3", "P1/P2"};
  double pooled_sq = 0.0;
  int pooled_n = 0, groups = 0;
  for (std::size_t q = 0; q < kPairs.size(); ++q) {
    const auto i = static_cast<std::size_t>(kPairs[q][0]);
    const auto j = static_cast<std::size_t>(kPairs[q][1]);
    if (i >= data.statics.size() || j >= data.statics.size()) continue;
    std::vector<double> d;
    const std::size_t n = std::min(data.statics[i].size(), data.statics[j].size());
    for (std::size_t g = 0; g < n; ++g) {
      const auto& a = data.statics[i][g].detection;
      const auto& b = data.statics[j][g].detection;
      if (!a || !b) continue;
      d.push_back(MmFromM(
          (a->camera_from_object.translation() - b->camera_from_object.translation()).norm()));
    }
    DistanceEval e;
    e.pair = kNames[q];
    const double sx = options.position_spacing_x_mm, sy = options.position_spacing_y_mm;
    e.nominal_mm = q < 2 ? sx : (q < 4 ? sy : std::hypot(sx, sy));
    e.true_mm = MmFromM((true_positions_m[i] - true_positions_m[j]).norm());
    e.caliper_mm = caliper_mm[q];
    e.count = static_cast<int>(d.size());
    if (!d.empty()) {
      const SampleStats s = Describe(d);
      e.mean_mm = s.mean;
      e.min_mm = s.min;
      e.max_mm = s.max;
      e.std_mm = s.std_dev;
      e.mean_minus_true_mm = s.mean - e.true_mm;
      for (const double x : d) pooled_sq += (x - s.mean) * (x - s.mean);
      pooled_n += e.count;
      ++groups;
      row.max_abs_caliper_deviation_mm =
          std::max(row.max_abs_caliper_deviation_mm, std::abs(e.caliper_mm - s.mean));
    }
    row.distances.push_back(e);
  }
  if (pooled_n > groups) {
    row.distance_tol_mm = ThesisTol(std::sqrt(pooled_sq / (pooled_n - groups)));
    // Eq. 102–107 as printed: caliperTol 0.1 and tol as the full width 2 x ±tol.
    row.tol_xy_w_mm = WorstCaseError(row.max_abs_caliper_deviation_mm, options.caliper_tol_mm,
                                     2.0 * row.distance_tol_mm);
    row.tol_xy_b_mm = BestCaseError(2.0 * row.distance_tol_mm);
  }

  // Placements: deviation from a best-fit plane (Figures 83–90).
  std::vector<const Record*> placed;
  std::array<std::vector<Eigen::Vector3d>, 3> sets, sets_unflagged;
  Vector6d first;
  const Vector6d* reference = nullptr;
  for (const Record& r : data.placements) {
    placed.push_back(&r);
    if (!r.detection) continue;
    const Vector6d v = PoseComponents(r.detection->camera_from_object, reference);
    if (reference == nullptr) {
      first = v;
      reference = &first;
    }
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d p(v[0], v[1], v[c == 0 ? 2 : 2 + c]);
      sets[static_cast<std::size_t>(c)].push_back(p);
      if (!r.detection->flagged()) sets_unflagged[static_cast<std::size_t>(c)].push_back(p);
    }
  }
  row.plane_points = static_cast<int>(sets[0].size());
  row.plane_points_unflagged = static_cast<int>(sets_unflagged[0].size());
  for (std::size_t c = 0; c < 3; ++c) {
    if (const auto fit = SafePlaneFit(sets[c])) {
      row.plane_range[c] = fit->deviation.range;
      row.plane_tol[c] = ThesisTol(fit->deviation.std_dev);
    }
    if (const auto fit = SafePlaneFit(sets_unflagged[c])) {
      row.plane_tol_unflagged[c] = ThesisTol(fit->deviation.std_dev);
    }
  }
  row.placement_truth = Summarise(placed, options.outlier_mm);
  return row;
}

detection::StereoDetectionOptions WithMethod(const detection::StereoDetectionOptions& base,
                                             StereoMethod method) {
  detection::StereoDetectionOptions o = base;
  o.method = method;
  return o;
}

Record Detect(const detection::ObjectDetector& detector, const FramePair& frames,
              const detection::StereoDetectionOptions& options, const Pose& truth) {
  Record r;
  r.truth = truth;
  const auto start = Clock::now();
  r.detection = detector.Detect(frames, options);
  r.seconds = SecondsSince(start);
  return r;
}

StereoRig ShortenFocalLength(const StereoRig& rig, double focal_mm, double error_mm) {
  const double a = (focal_mm - error_mm) / focal_mm;
  const auto shorten = [&](const CameraModel& c) {
    Intrinsics k = c.intrinsics();
    k.fx *= a;
    k.fy *= a;
    k.skew *= a;
    return CameraModel(c.width(), c.height(), k, c.distortion());
  };
  return StereoRig(shorten(rig.left()), shorten(rig.right()), rig.right_from_left());
}

struct ShapeModels {
  detection::ShapeModel left, right;
  double seconds = 0.0;
  bool cached = false;
};

ShapeModels BuildShapeModels(const cad::CadModel& model, const StereoRig& rig,
                             const ObjectAccuracyOptions& options, ProgressSink& progress) {
  detection::ShapeModelOptions m = options.model;
  m.range = options.pose_range;
  ShapeModels out;
  const auto start = Clock::now();
  SubProgress left(progress, 0.0, 0.5), right(progress, 0.5, 1.0);
  if (!options.model_cache.empty()) {
    const auto key = detection::ShapeModelKey(model.fingerprint, rig.left(), m);
    out.cached = std::filesystem::exists(options.model_cache / (key + ".wsm"));
    out.left = detection::LoadOrCreateShapeModel(options.model_cache, model.mesh, model.fingerprint,
                                                 rig.left(), m, left);
    out.right = detection::LoadOrCreateShapeModel(options.model_cache, model.mesh,
                                                  model.fingerprint, rig.right(), m, right);
  } else {
    out.left = detection::CreateShapeModel(model.mesh, model.fingerprint, rig.left(), m, left);
    out.right = detection::CreateShapeModel(model.mesh, model.fingerprint, rig.right(), m, right);
  }
  out.seconds = SecondsSince(start);
  return out;
}

bool InPoseRange(const Eigen::Vector3d& view, const detection::PoseRange& range) {
  const double margin_deg = 1.0;
  const bool full_longitude = range.longitude_max_deg - range.longitude_min_deg >= 359.999;
  const bool latitude_ok =
      view[0] >= range.latitude_min_deg + margin_deg && view[0] <= range.latitude_max_deg;
  const bool longitude_ok = full_longitude || view[0] > 89.0 ||
                            (view[1] >= range.longitude_min_deg + margin_deg &&
                             view[1] <= range.longitude_max_deg - margin_deg);
  const bool distance_ok = view[2] >= range.distance_min_m && view[2] <= range.distance_max_m;
  return latitude_ok && longitude_ok && distance_ok;
}

}  // namespace

// --- the run --------------------------------------------------------------------------------

ObjectAccuracyResult RunObjectAccuracy(const ObjectAccuracyOptions& options,
                                       ProgressSink& progress) {
  ThrowIfProblems("object-accuracy options", options.Validate());
  const auto start = Clock::now();
  ObjectAccuracyResult result;
  const sim::Scenario& scenario = options.scenario;
  result.width_px = scenario.rig.left.width_px;
  result.height_px = scenario.rig.left.height_px;
  result.seed = options.seed;

  // 1. The stereo calibration from rendered views: what every detection uses.
  SubProgress calibration_progress(progress, 0.0, 0.15);
  result.calibration = CalibrateRigFromRenders(scenario, options.calibration, calibration_progress);
  const StereoRig& rig = result.calibration->rig;

  // 2. The CAD model and one shape model per calibrated camera.
  PartBench bench(scenario, options.bench);
  const cad::CadModel cad_model = cad::ModelFromMesh(bench.cad_mesh(), "demo_part");
  SubProgress model_progress(progress, 0.15, 0.25);
  ShapeModels models = BuildShapeModels(cad_model, rig, options, model_progress);
  result.shape_model_seconds = models.seconds;
  result.shape_model_cached = models.cached;
  result.shape_model_views = models.left.views.size() + models.right.views.size();
  result.shape_model_points = models.left.PointCount() + models.right.PointCount();
  const detection::ObjectDetector detector(cad_model, models.left, models.right, rig);
  std::optional<detection::ObjectDetector> reference;
  if (options.reference_true_rig) {
    reference.emplace(cad_model, models.left, models.right, bench.true_rig());
  }
  std::unique_ptr<Line2dDetector> line2d;
  BaselineResult baseline;
  if (options.baseline) {
    Line2dOptions lo;
    lo.roll_step_deg = options.baseline_roll_step_deg;
    line2d = std::make_unique<Line2dDetector>(bench.cad_mesh(), rig.left(), options.pose_range,
                                              scenario, lo);
    baseline.templates = line2d->templates();
    baseline.template_seconds = line2d->training_seconds();
    for (const StereoMethod m : options.methods) baseline.ours.push_back({m});
  }
  std::vector<std::vector<double>> line2d_mm(1), line2d_deg(1), line2d_s(1);
  std::vector<std::vector<double>> ours_mm(options.methods.size()),
      ours_deg(options.methods.size()), ours_s(options.methods.size());
  const auto run_baseline = [&](const FramePair& frames, const Pose& truth,
                                const std::vector<Record>& ours) {
    if (!line2d) return;
    ++baseline.images;
    const auto found = line2d->Detect(frames.left);
    if (found) {
      ++baseline.found;
      const PoseDifference d = Difference(truth, found->camera_from_object);
      line2d_mm[0].push_back(MmFromM(d.translation_m));
      line2d_deg[0].push_back(DegFromRad(d.rotation_rad));
      if (MmFromM(d.translation_m) <= baseline.success_mm &&
          DegFromRad(d.rotation_rad) <= baseline.success_deg) {
        ++baseline.successes;
      }
      line2d_s[0].push_back(found->seconds);
    }
    for (std::size_t m = 0; m < ours.size(); ++m) {
      ours_s[m].push_back(ours[m].seconds);
      if (!ours[m].detection) continue;
      ++baseline.ours[m].found;
      const PoseDifference d = Difference(truth, ours[m].detection->camera_from_object);
      ours_mm[m].push_back(MmFromM(d.translation_m));
      ours_deg[m].push_back(DegFromRad(d.rotation_rad));
      if (MmFromM(d.translation_m) <= baseline.success_mm &&
          DegFromRad(d.rotation_rad) <= baseline.success_deg) {
        ++baseline.ours[m].successes;
      }
    }
  };

  std::vector<RowData> rows;
  for (const StereoMethod m : options.methods) rows.push_back({m, false, {}, {}});
  if (reference) {
    for (const StereoMethod m : options.methods) rows.push_back({m, true, {}, {}});
  }
  const std::size_t n_methods = options.methods.size();
  const auto detect_all = [&](const FramePair& frames, const Pose& truth, bool with_reference,
                              std::vector<Record>* estimated) {
    std::vector<Record> out;
    for (std::size_t m = 0; m < n_methods; ++m) {
      out.push_back(
          Detect(detector, frames, WithMethod(options.detection, options.methods[m]), truth));
    }
    if (estimated) *estimated = out;
    if (with_reference && reference) {
      for (std::size_t m = 0; m < n_methods; ++m) {
        out.push_back(
            Detect(*reference, frames, WithMethod(options.detection, options.methods[m]), truth));
      }
    }
    return out;
  };

  // 3. The measurement plate: four positions, static grabs.
  Random rng(MixSeed(options.seed, HashName("object-accuracy")));
  const double hx = MFromMm(options.position_spacing_x_mm) / 2.0;
  const double hy = MFromMm(options.position_spacing_y_mm) / 2.0;
  const std::array<Eigen::Vector2d, 4> nominal = {
      Eigen::Vector2d(-hx, -hy), Eigen::Vector2d(hx, -hy), Eigen::Vector2d(-hx, hy),
      Eigen::Vector2d(hx, hy)};
  // The dowel pins fix one orientation on the plate: the yaw that puts the left camera at
  // longitude 0 seen from the plate centre.
  const double yaw0 = RadFromDeg(bench.ViewAngles(bench.WorldFromPart(0, 0, 0), false)[1]);
  std::vector<Eigen::Vector2d> true_positions;
  std::vector<Pose> world_from_positions;
  const double tol = MFromMm(options.position_tolerance_mm);
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d offset(rng.Uniform(-tol / 2, tol / 2), rng.Uniform(-tol / 2, tol / 2));
    const Eigen::Vector2d p = nominal[static_cast<std::size_t>(k)] + offset;
    const double yaw = yaw0 + RadFromDeg(rng.Uniform(-0.05, 0.05));
    const Pose pose = bench.WorldFromPart(p.x(), p.y(), yaw);
    if (!bench.PartInView(pose)) {
      ThrowBadInput("object-accuracy: plate position P" + std::to_string(k) +
                    " is not fully in both images (spacing " +
                    Fixed(options.position_spacing_x_mm, 0) + " x " +
                    Fixed(options.position_spacing_y_mm, 0) +
                    " mm); choose smaller position spacings");
    }
    true_positions.push_back(p);
    world_from_positions.push_back(pose);
    result.positions_nominal_mm.push_back({MmFromM(nominal[static_cast<std::size_t>(k)].x()),
                                           MmFromM(nominal[static_cast<std::size_t>(k)].y())});
    result.positions_true_mm.push_back({MmFromM(p.x()), MmFromM(p.y())});
  }
  std::vector<double> caliper;
  for (const auto& pair : kPairs) {
    const double truth = MmFromM((true_positions[static_cast<std::size_t>(pair[0])] -
                                  true_positions[static_cast<std::size_t>(pair[1])])
                                     .norm());
    caliper.push_back(truth + rng.Uniform(-options.caliper_tol_mm / 2, options.caliper_tol_mm / 2));
  }
  const double total = 4.0 * options.grabs + options.placements + 4.0 * options.error_case_grabs +
                       options.clutter_scenes;
  double done = 0.0;
  const auto step = [&](const char* stage) {
    progress.Report(0.25 + 0.75 * (++done / total), stage);
  };
  for (auto& r : rows) r.statics.resize(4);
  for (int k = 0; k < 4; ++k) {
    bench.SetPartPose(world_from_positions[static_cast<std::size_t>(k)]);
    bench.Render();
    const Pose truth = bench.TrueLeftFromPart();
    for (int g = 0; g < options.grabs; ++g) {
      const FramePair frames = bench.Expose(MixSeed(options.seed, 1000000u + 10000u * k + g));
      std::vector<Record> estimated;
      const auto records = detect_all(frames, truth, g < options.reference_grabs, &estimated);
      for (std::size_t i = 0; i < records.size(); ++i) rows[i].statics[k].push_back(records[i]);
      if (g == 0) run_baseline(frames, truth, estimated);
      if (g == 0 && k == 0 && !options.save_images.empty()) {
        std::filesystem::create_directories(options.save_images);
        for (const auto& [name, image] :
             {std::pair{"p0_left.png", &frames.left}, std::pair{"p0_right.png", &frames.right}}) {
          const cv::Mat m(image->height, image->width, CV_8UC1,
                          const_cast<std::uint8_t*>(image->pixels.data()));
          cv::imwrite((options.save_images / name).string(), m);
        }
      }
      step("static grabs on the measurement plate");
    }
  }

  // 4. Random placements on the plate (one plane), inside the pose range, fully in view.
  const double px = MFromMm(options.bench.plate_size_x_mm) / 2.0 - 0.05;
  const double py = MFromMm(options.bench.plate_size_y_mm) / 2.0 - 0.035;
  int placed = 0;
  while (placed < options.placements) {
    if (++result.placement_tries > 2000 * options.placements) {
      ThrowBadInput("object-accuracy: only " + std::to_string(placed) + " of " +
                    std::to_string(options.placements) +
                    " random placements fit into both images and the pose range; widen the "
                    "pose range or reduce the camera tilt");
    }
    const Pose pose =
        bench.WorldFromPart(rng.Uniform(-px, px), rng.Uniform(-py, py), rng.Uniform(-kPi, kPi));
    if (!bench.PartInView(pose) ||
        !InPoseRange(bench.ViewAngles(pose, false), options.pose_range) ||
        !InPoseRange(bench.ViewAngles(pose, true), options.pose_range)) {
      continue;
    }
    bench.SetPartPose(pose);
    bench.Render();
    const Pose truth = bench.TrueLeftFromPart();
    const FramePair frames = bench.Expose(MixSeed(options.seed, 2000000u + placed));
    std::vector<Record> estimated;
    const auto records = detect_all(frames, truth, true, &estimated);
    for (std::size_t i = 0; i < records.size(); ++i) rows[i].placements.push_back(records[i]);
    run_baseline(frames, truth, estimated);
    ++placed;
    step("random placements");
  }
  for (const auto& r : rows) {
    result.rows.push_back(Evaluate(r, options, true_positions, caliper));
  }

  // 5. The 5.4.4 error cases at P0.
  {
    bench.SetPartPose(world_from_positions[0]);
    const detection::ObjectDetector focal(
        cad_model, models.left, models.right,
        ShortenFocalLength(rig, scenario.rig.left.focal_length_mm, options.focal_error_mm));
    struct Case {
      std::string name;
      Illumination light;
      const detection::ObjectDetector* detector;
    };
    const std::vector<Case> cases = {
        {"reference", Illumination::kAllSides, &detector},
        {"focal_length_-" + Fixed(options.focal_error_mm, 1) + "mm", Illumination::kAllSides,
         &focal},
        {"poor_illumination", Illumination::kGrazing, &detector},
        {"shadowed_chamfer", Illumination::kShadowedChamfer, &detector}};
    std::map<StereoMethod, std::array<double, 6>> reference_pose;
    Illumination rendered = Illumination::kAllSides;
    bool have_render = false;
    for (std::size_t c = 0; c < cases.size(); ++c) {
      if (!have_render || cases[c].light != rendered) {
        bench.SetIllumination(cases[c].light);
        bench.Render();
        rendered = cases[c].light;
        have_render = true;
      }
      const Pose truth = bench.TrueLeftFromPart();
      std::vector<std::vector<Record>> per_method(n_methods);
      for (int g = 0; g < options.error_case_grabs; ++g) {
        // The focal case measures the very images of the reference case.
        const std::uint64_t index = cases[c].light == Illumination::kAllSides ? 0 : c;
        const FramePair frames = bench.Expose(MixSeed(options.seed, 3000000u + 1000u * index + g));
        for (std::size_t m = 0; m < n_methods; ++m) {
          per_method[m].push_back(Detect(*cases[c].detector, frames,
                                         WithMethod(options.detection, options.methods[m]), truth));
        }
        step("5.4.4 error cases");
      }
      for (std::size_t m = 0; m < n_methods; ++m) {
        ErrorCaseRow row;
        row.name = cases[c].name;
        row.method = options.methods[m];
        std::vector<const Record*> pointers;
        std::vector<Vector6d> samples;
        for (const Record& r : per_method[m]) {
          pointers.push_back(&r);
          if (!r.detection) continue;
          samples.push_back(PoseComponents(r.detection->camera_from_object,
                                           samples.empty() ? nullptr : &samples[0]));
        }
        row.detections = static_cast<int>(samples.size());
        row.truth = Summarise(pointers, options.outlier_mm);
        if (!samples.empty()) {
          Vector6d mean = Vector6d::Zero();
          for (const auto& s : samples) mean += s;
          mean /= static_cast<double>(samples.size());
          for (int i = 0; i < 6; ++i) {
            // Angles in [0, 360) as the thesis prints them.
            row.mean_pose[static_cast<std::size_t>(i)] =
                i < 3 ? mean[i] : mean[i] - 360.0 * std::floor(mean[i] / 360.0);
          }
          if (c == 0) reference_pose[row.method] = row.mean_pose;
          if (const auto it = reference_pose.find(row.method); it != reference_pose.end()) {
            for (std::size_t i = 0; i < 6; ++i) {
              row.minus_reference[i] =
                  i < 3 ? row.mean_pose[i] - it->second[i]
                        : std::remainder(row.mean_pose[i] - it->second[i], 360.0);
            }
          }
        }
        result.error_cases.push_back(row);
      }
    }
    bench.SetIllumination(Illumination::kAllSides);
  }
  if (line2d) {
    if (!line2d_mm[0].empty()) {
      const SampleStats t = Describe(line2d_mm[0]), r = Describe(line2d_deg[0]),
                        s = Describe(line2d_s[0]);
      baseline.mean_mm = t.mean;
      baseline.max_mm = t.max;
      baseline.mean_deg = r.mean;
      baseline.max_deg = r.max;
      baseline.mean_seconds = s.mean;
      baseline.max_seconds = s.max;
    }
    for (std::size_t m = 0; m < baseline.ours.size(); ++m) {
      if (!ours_mm[m].empty()) {
        baseline.ours[m].mean_mm = Describe(ours_mm[m]).mean;
        baseline.ours[m].mean_deg = Describe(ours_deg[m]).mean;
      }
      if (!ours_s[m].empty()) baseline.ours[m].mean_seconds = Describe(ours_s[m]).mean;
    }
    result.baseline = baseline;
  }
  result.render_seconds = bench.render_seconds();

  // 6. Scenes without the part.
  if (options.clutter_scenes > 0) {
    const auto clutter_start = Clock::now();
    ClutterCheck check;
    const int width = std::min(options.clutter_width_px, scenario.rig.left.width_px);
    sim::Scenario small = scenario;
    if (width != scenario.rig.left.width_px) {
      const int height = static_cast<int>(std::lround(
          static_cast<double>(width) * scenario.rig.left.height_px / scenario.rig.left.width_px));
      sim::SetResolution(small, width, height);
    }
    PartBench clutter_bench(small, options.bench);
    clutter_bench.RemovePart();
    check.width_px = small.rig.left.width_px;
    check.height_px = small.rig.left.height_px;
    std::optional<ShapeModels> small_models;
    std::optional<detection::ObjectDetector> small_detector;
    const detection::ObjectDetector* clutter_detector = &detector;
    if (width != scenario.rig.left.width_px) {
      const StereoRig small_rig = ScaleRig(rig, bench.true_rig(), clutter_bench.true_rig());
      NullProgress quiet;
      small_models = BuildShapeModels(cad_model, small_rig, options, quiet);
      small_detector.emplace(cad_model, small_models->left, small_models->right, small_rig);
      clutter_detector = &*small_detector;
    }
    std::vector<int> counts(n_methods, 0);
    std::map<std::string, int> rejections;
    for (int s = 0; s < options.clutter_scenes; ++s) {
      clutter_bench.ClearExtraPlanes();
      AddClutter(clutter_bench, MixSeed(options.seed, 4000000u + s));
      clutter_bench.Render();
      const FramePair frames = clutter_bench.Expose(MixSeed(options.seed, 5000000u + s));
      for (std::size_t m = 0; m < n_methods; ++m) {
        const detection::DetectionAttempt attempt =
            clutter_detector->Attempt(frames, WithMethod(options.detection, options.methods[m]));
        check.candidates += static_cast<int>(attempt.candidates.size());
        for (const detection::DetectionFlag& r : attempt.rejections) ++rejections[r.rule];
        const auto& found = attempt.detection;
        if (!found) continue;
        ++counts[m];
        if (check.examples.size() < 10) {
          check.examples.push_back(
              "scene " + std::to_string(s) + " " + detection::ToString(options.methods[m]) +
              (found->left ? ": score " + Fixed(found->left->score, 3) : std::string()));
        }
      }
      ++check.scenes;
      step("scenes without the part");
    }
    for (std::size_t m = 0; m < n_methods; ++m) {
      check.detections.emplace_back(detection::ToString(options.methods[m]), counts[m]);
    }
    for (const auto& [rule, count] : rejections) {
      check.rejections.push_back(rule + ": " + std::to_string(count));
    }
    check.seconds = SecondsSince(clutter_start);
    result.render_seconds += clutter_bench.render_seconds();
    result.clutter = check;
  }
  result.seconds = SecondsSince(start);
  return result;
}

// --- output ---------------------------------------------------------------------------------
namespace {

// Thesis 5.4 reference values (Tables 11–16, Eq. 102–107, Figures 83/86/89).
struct ThesisObjectRow {
  std::array<double, 6> rep_range, rep_tol;
  double distance_tol, caliper, mean, tol_xy_w, tol_xy_b;
  std::array<double, 3> plane_range, plane_tol;
  std::array<double, 6> table14, table15, table16;
  const char* source;
};

std::optional<ThesisObjectRow> ThesisRow(StereoMethod method) {
  switch (method) {
    case StereoMethod::kSbm:
      return ThesisObjectRow{{0.01, 0.06, 0.13, 0.17, 0.05, 0.02},
                             {0.02, 0.1, 0.16, 0.215, 0.055, 0.02},
                             0.09,
                             293.48,
                             294.17,
                             0.42,
                             0.045,
                             {6.87, 8.36, 6.27},
                             {6.0, 5.5, 4.9},
                             {-33.51, 56.44, 420.49, 343.05, 356.52, 155.41},
                             {-32.76, 56.43, 417.51, 343.06, 356.50, 155.41},
                             {-36.88, 57.30, 427.21, 342.98, 355.69, 155.33},
                             "Table 11, Figure 82, Eq. 102-103, Figure 83, Tables 14-16"};
    case StereoMethod::kSot:
      return ThesisObjectRow{{0.02, 0.03, 0.06, 0.11, 0.03, 0.01},
                             {0.02, 0.04, 0.05, 0.12, 0.04, 0.02},
                             0.045,
                             293.48,
                             293.37,
                             0.1,
                             0.023,
                             {3.44, 4.62, 6.19},
                             {2.8, 4.3, 4.7},
                             {-33.11, 56.29, 419.48, 343.14, 356.51, 155.44},
                             {-32.98, 56.30, 418.14, 343.03, 356.46, 155.41},
                             {-32.88, 55.79, 416.22, 343.07, 356.04, 155.34},
                             "Table 12, Figure 85, Eq. 104-105, Figure 86, Tables 14-16"};
    case StereoMethod::kEct:
      return ThesisObjectRow{{0.06, 0.07, 0.22, 0.09, 0.03, 0.02},
                             {0.07, 0.07, 0.22, 0.11, 0.04, 0.03},
                             0.085,
                             293.48,
                             293.4,
                             0.11,
                             0.043,
                             {1.67, 3.28, 4.13},
                             {1.05, 3.2, 3.5},
                             {-33.36, 56.45, 419.85, 343.10, 356.52, 155.43},
                             {-33.25, 56.49, 418.46, 343.04, 356.47, 155.41},
                             {-33.35, 56.23, 419.69, 343.142, 356.31, 155.42},
                             "Table 13, Figure 88, Eq. 106-107, Figure 89, Tables 14-16"};
    case StereoMethod::kJoint:
      return std::nullopt;  // beyond the thesis
  }
  return std::nullopt;
}

template <std::size_t N>
nlohmann::json Arr(const std::array<double, N>& a) {
  nlohmann::json j = nlohmann::json::array();
  for (const double x : a) j.push_back(x);
  return j;
}

nlohmann::json TruthJson(const TruthSummary& t) {
  return {{"attempts", t.attempts},
          {"detections", t.detections},
          {"mean_mm", t.mean_mm},
          {"max_mm", t.max_mm},
          {"rms_mm", t.rms_mm},
          {"mean_deg", t.mean_deg},
          {"max_deg", t.max_deg},
          {"bias_xyz_mm", Arr(t.bias_mm)},
          {"flagged", t.flagged},
          {"true_outliers", t.true_outliers},
          {"missed_true_outliers", t.missed_outliers},
          {"good_flagged", t.good_flagged},
          {"flag_rules", t.flag_rules},
          {"mean_seconds", t.mean_seconds},
          {"max_seconds", t.max_seconds}};
}

std::string RowLabel(const MethodRow& row) {
  return std::string(detection::ToString(row.method)) +
         (row.true_rig ? " (true rig, reference)" : "");
}

std::string F(double v, int digits = 3) { return Fixed(v, digits); }

std::string Cells(const std::vector<double>& values, int digits = 3) {
  std::string s;
  for (const double v : values) s += " " + F(v, digits) + " |";
  return s;
}

template <std::size_t N>
std::vector<double> V(const std::array<double, N>& a) {
  return std::vector<double>(a.begin(), a.end());
}

std::string TruthCells(const TruthSummary& t) {
  return " " + std::to_string(t.detections) + "/" + std::to_string(t.attempts) + " | " +
         F(t.mean_mm) + " / " + F(t.max_mm) + " | " + F(t.mean_deg) + " / " + F(t.max_deg) + " | " +
         std::to_string(t.flagged) + " | " + std::to_string(t.true_outliers) + " | " +
         std::to_string(t.missed_outliers) + " | " + std::to_string(t.good_flagged) + " | " +
         F(t.mean_seconds) + " |";
}

}  // namespace

ExperimentReport FormatObjectAccuracy(const ObjectAccuracyResult& result,
                                      const ObjectAccuracyOptions& options) {
  nlohmann::json root;
  root["experiment"] = "object-accuracy";
  root["thesis"] = "5.4 (5.4.1-5.4.4)";
  root["width_px"] = result.width_px;
  root["height_px"] = result.height_px;
  root["seed"] = result.seed;
  root["grabs"] = options.grabs;
  root["placements"] = options.placements;
  root["placement_tries"] = result.placement_tries;
  root["outlier_mm"] = options.outlier_mm;
  nlohmann::json methods = nlohmann::json::array();
  for (const auto m : options.methods) methods.push_back(detection::ToString(m));
  root["methods"] = methods;
  if (result.calibration) {
    const auto& c = *result.calibration;
    root["calibration"] = {
        {"views_rendered", c.views_rendered},
        {"views_used", c.views_used},
        {"rms_px", c.rms_px},
        {"baseline_error_mm", c.baseline_error_mm},
        {"right_from_left_translation_error_mm", c.right_from_left_translation_error_mm},
        {"right_from_left_rotation_error_deg", c.right_from_left_rotation_error_deg},
        {"fx_left_error_px", c.fx_left_error_px},
        {"fx_right_error_px", c.fx_right_error_px},
        {"seconds", c.seconds}};
  }
  root["shape_model"] = {
      {"seconds", result.shape_model_seconds},
      {"from_cache", result.shape_model_cached},
      {"views_both_cameras", result.shape_model_views},
      {"points_both_cameras", result.shape_model_points},
      {"pose_range",
       {{"longitude_deg",
         {options.pose_range.longitude_min_deg, options.pose_range.longitude_max_deg}},
        {"latitude_deg",
         {options.pose_range.latitude_min_deg, options.pose_range.latitude_max_deg}},
        {"distance_m", {options.pose_range.distance_min_m, options.pose_range.distance_max_m}},
        {"roll_deg", {options.pose_range.roll_min_deg, options.pose_range.roll_max_deg}}}}};
  nlohmann::json positions = nlohmann::json::array();
  for (std::size_t k = 0; k < result.positions_true_mm.size(); ++k) {
    positions.push_back({{"name", "P" + std::to_string(k)},
                         {"nominal_xy_mm", Arr(result.positions_nominal_mm[k])},
                         {"true_xy_mm", Arr(result.positions_true_mm[k])}});
  }
  root["plate_positions"] = positions;
  nlohmann::json rows = nlohmann::json::array();
  for (const MethodRow& r : result.rows) {
    nlohmann::json distances = nlohmann::json::array();
    for (const auto& d : r.distances) {
      distances.push_back({{"pair", d.pair},
                           {"nominal_mm", d.nominal_mm},
                           {"true_mm", d.true_mm},
                           {"caliper_mm", d.caliper_mm},
                           {"count", d.count},
                           {"mean_mm", d.mean_mm},
                           {"min_mm", d.min_mm},
                           {"max_mm", d.max_mm},
                           {"std_mm", d.std_mm},
                           {"mean_minus_true_mm", d.mean_minus_true_mm}});
    }
    nlohmann::json per_position = nlohmann::json::array();
    for (const auto& s : r.per_position) {
      per_position.push_back({{"range_rep", Arr(s.range)}, {"tol_rep", Arr(s.tol)}});
    }
    nlohmann::json row = {{"method", detection::ToString(r.method)},
                          {"rig", r.true_rig ? "true rig (reference, not reachable in practice)"
                                             : "estimated rig (calibrated from rendered views)"},
                          {"static",
                           {{"range_rep_xyz_mm_abg_deg", Arr(r.repeatability.range)},
                            {"tol_rep_xyz_mm_abg_deg", Arr(r.repeatability.tol)},
                            {"per_position", per_position},
                            {"truth", TruthJson(r.static_truth)}}},
                          {"distances",
                           {{"pairs", distances},
                            {"tol_mm", r.distance_tol_mm},
                            {"max_abs_caliper_minus_mean_mm", r.max_abs_caliper_deviation_mm},
                            {"tol_xy_w_mm", r.tol_xy_w_mm},
                            {"tol_xy_b_mm", r.tol_xy_b_mm}}},
                          {"placements",
                           {{"points", r.plane_points},
                            {"plane_range_z_mm_a_b_deg", Arr(r.plane_range)},
                            {"plane_tol_z_mm_a_b_deg", Arr(r.plane_tol)},
                            {"unflagged_points", r.plane_points_unflagged},
                            {"plane_tol_unflagged_z_mm_a_b_deg", Arr(r.plane_tol_unflagged)},
                            {"truth", TruthJson(r.placement_truth)}}}};
    if (const auto t = ThesisRow(r.method); t && !r.true_rig) {
      row["thesis"] = {{"source", t->source},
                       {"range_rep_xyz_mm_abg_deg", Arr(t->rep_range)},
                       {"tol_rep_xyz_mm_abg_deg", Arr(t->rep_tol)},
                       {"distance_tol_mm", t->distance_tol},
                       {"caliper_mm", t->caliper},
                       {"mean_mm", t->mean},
                       {"tol_xy_w_mm", t->tol_xy_w},
                       {"tol_xy_b_mm", t->tol_xy_b},
                       {"plane_range_z_mm_a_b_deg", Arr(t->plane_range)},
                       {"plane_tol_z_mm_a_b_deg", Arr(t->plane_tol)}};
    }
    rows.push_back(row);
  }
  root["rows"] = rows;
  nlohmann::json cases = nlohmann::json::array();
  for (const auto& c : result.error_cases) {
    nlohmann::json j = {{"case", c.name},
                        {"method", detection::ToString(c.method)},
                        {"detections", c.detections},
                        {"mean_pose_xyz_mm_abg_deg", Arr(c.mean_pose)},
                        {"minus_reference", Arr(c.minus_reference)},
                        {"truth", TruthJson(c.truth)}};
    if (const auto t = ThesisRow(c.method)) {
      const std::array<double, 6>* table = c.name == "reference"           ? &t->table14
                                           : c.name == "poor_illumination" ? &t->table16
                                           : c.name.rfind("focal", 0) == 0 ? &t->table15
                                                                           : nullptr;
      if (table != nullptr) {
        std::array<double, 6> minus{};
        for (std::size_t i = 0; i < 6; ++i) minus[i] = (*table)[i] - t->table14[i];
        j["thesis"] = {{"pose_xyz_mm_abg_deg", Arr(*table)},
                       {"minus_reference", Arr(minus)},
                       {"source", c.name == "reference"           ? "Table 14"
                                  : c.name == "poor_illumination" ? "Table 16"
                                                                  : "Table 15"}};
      }
    }
    cases.push_back(j);
  }
  root["error_cases"] = cases;
  if (result.baseline) {
    const auto& b = *result.baseline;
    nlohmann::json ours = nlohmann::json::array();
    for (const auto& o : b.ours) {
      ours.push_back({{"method", detection::ToString(o.method)},
                      {"found", o.found},
                      {"successes", o.successes},
                      {"mean_mm", o.mean_mm},
                      {"mean_deg", o.mean_deg},
                      {"mean_seconds", o.mean_seconds}});
    }
    root["baseline"] = {{"name", b.name},
                        {"templates", b.templates},
                        {"template_seconds", b.template_seconds},
                        {"images", b.images},
                        {"found", b.found},
                        {"successes", b.successes},
                        {"success_mm", b.success_mm},
                        {"success_deg", b.success_deg},
                        {"mean_mm", b.mean_mm},
                        {"max_mm", b.max_mm},
                        {"mean_deg", b.mean_deg},
                        {"max_deg", b.max_deg},
                        {"mean_seconds", b.mean_seconds},
                        {"max_seconds", b.max_seconds},
                        {"ours_same_images", ours}};
  }
  if (result.clutter) {
    nlohmann::json d = nlohmann::json::object();
    for (const auto& [m, n] : result.clutter->detections) d[m] = n;
    root["clutter"] = {{"scenes", result.clutter->scenes},
                       {"width_px", result.clutter->width_px},
                       {"height_px", result.clutter->height_px},
                       {"scenes_with_detection", d},
                       {"examples", result.clutter->examples},
                       {"seconds", result.clutter->seconds},
                       {"verified_candidates", result.clutter->candidates},
                       {"rejections", result.clutter->rejections}};
  }
  root["render_seconds"] = result.render_seconds;
  root["seconds"] = result.seconds;

  // Markdown.
  std::ostringstream md;
  md << "# Object accuracy (thesis 5.4) on the simulator\n\n"
     << result.width_px << " x " << result.height_px << " px, seed " << result.seed << ", "
     << options.grabs << " static grabs at each of P0-P3, " << options.placements
     << " random placements, true outlier: error > " << F(options.outlier_mm, 1) << " mm.\n";
  if (result.calibration) {
    const auto& c = *result.calibration;
    md << "Stereo rig calibrated from " << c.views_used << "/" << c.views_rendered
       << " rendered plate views (RMS " << F(c.rms_px, 3) << " px; right_from_left off by "
       << F(c.right_from_left_translation_error_mm, 3) << " mm / "
       << F(c.right_from_left_rotation_error_deg, 4)
       << "°). Shape models (both cameras): " << result.shape_model_views << " views, "
       << result.shape_model_points << " points, " << F(result.shape_model_seconds, 1) << " s"
       << (result.shape_model_cached ? " (cache)" : "") << ".\n\n";
  }
  md << "## Static repeatability (Tables 11-13), worst of P0-P3\n\n"
     << "| row | | X [mm] | Y [mm] | Z [mm] | α [°] | β [°] | γ [°] |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  for (const MethodRow& r : result.rows) {
    md << "| " << RowLabel(r) << " | range_rep |" << Cells(V(r.repeatability.range)) << "\n"
       << "| " << RowLabel(r) << " | tol_rep ± |" << Cells(V(r.repeatability.tol)) << "\n";
    if (const auto t = ThesisRow(r.method); t && !r.true_rig) {
      md << "| thesis " << detection::ToString(r.method) << " | range_rep |"
         << Cells(V(t->rep_range), 3) << "\n| thesis " << detection::ToString(r.method)
         << " | tol_rep ± |" << Cells(V(t->rep_tol), 3) << "\n";
    }
  }
  md << "\n## Distances between the plate positions (Figures 82/85/88, Eq. 102-107)\n\n"
     << "| row | pair | nominal | true | caliper | mean | min | max | mean - true |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (const MethodRow& r : result.rows) {
    for (const auto& d : r.distances) {
      md << "| " << RowLabel(r) << " | " << d.pair << " |"
         << Cells({d.nominal_mm, d.true_mm, d.caliper_mm, d.mean_mm, d.min_mm, d.max_mm,
                   d.mean_minus_true_mm})
         << "\n";
    }
  }
  md << "\n| row | tol ± [mm] | max abs(caliper - mean) | tol_XY_w | tol_XY_b "
        "|\n|---|---|---|---|---|\n";
  for (const MethodRow& r : result.rows) {
    md << "| " << RowLabel(r) << " |"
       << Cells({r.distance_tol_mm, r.max_abs_caliper_deviation_mm, r.tol_xy_w_mm, r.tol_xy_b_mm})
       << "\n";
    if (const auto t = ThesisRow(r.method); t && !r.true_rig) {
      md << "| thesis " << detection::ToString(r.method) << " |"
         << Cells({t->distance_tol, std::abs(t->caliper - t->mean), t->tol_xy_w, t->tol_xy_b})
         << "\n";
    }
  }
  md << "\n## Random placements in a plane (Figures 83-90)\n\n"
     << "| row | points | range Z / α / β | tol_Z ± | tol_α ± | tol_β ± | tol_Z/α/β unflagged ± |\n"
     << "|---|---|---|---|---|---|---|\n";
  for (const MethodRow& r : result.rows) {
    md << "| " << RowLabel(r) << " | " << r.plane_points << " | " << F(r.plane_range[0]) << " / "
       << F(r.plane_range[1]) << " / " << F(r.plane_range[2]) << " |" << Cells(V(r.plane_tol))
       << " " << F(r.plane_tol_unflagged[0]) << " / " << F(r.plane_tol_unflagged[1]) << " / "
       << F(r.plane_tol_unflagged[2]) << " (" << r.plane_points_unflagged << ") |\n";
    if (const auto t = ThesisRow(r.method); t && !r.true_rig) {
      md << "| thesis " << detection::ToString(r.method) << " | 70 | " << F(t->plane_range[0], 2)
         << " / " << F(t->plane_range[1], 2) << " / " << F(t->plane_range[2], 2) << " |"
         << Cells(V(t->plane_tol), 2) << " - |\n";
    }
  }
  md << "\n## True errors and outlier flags (not measurable in the thesis)\n\n"
     << "| row | set | found | error mean / max [mm] | error mean / max [°] | flagged | true "
        "outliers | missed | good flagged | s / detection |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const MethodRow& r : result.rows) {
    md << "| " << RowLabel(r) << " | static |" << TruthCells(r.static_truth) << "\n"
       << "| " << RowLabel(r) << " | placements |" << TruthCells(r.placement_truth) << "\n";
  }
  md << "\n## Erroneous detections (5.4.4), the part static at P0\n\n"
     << "| case | method | found | X | Y | Z | α | β | γ | minus reference (X Y Z mm, α β γ °) | "
        "thesis minus reference | true error mean [mm / °] | flags |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& c : result.error_cases) {
    std::string thesis = "-";
    if (const auto t = ThesisRow(c.method)) {
      const std::array<double, 6>* table = c.name == "poor_illumination"   ? &t->table16
                                           : c.name.rfind("focal", 0) == 0 ? &t->table15
                                                                           : nullptr;
      if (table != nullptr) {
        thesis.clear();
        for (std::size_t i = 0; i < 6; ++i) thesis += F((*table)[i] - t->table14[i], 2) + " ";
      }
    }
    std::string minus;
    for (const double x : c.minus_reference) minus += F(x, 3) + " ";
    md << "| " << c.name << " | " << detection::ToString(c.method) << " | " << c.detections << "/"
       << c.truth.attempts << " |" << Cells(V(c.mean_pose), 2) << " " << minus << "| " << thesis
       << " | " << F(c.truth.mean_mm) << " / " << F(c.truth.mean_deg) << " | "
       << (c.truth.flag_rules.empty() ? "-" : Join(c.truth.flag_rules, ", ")) << " |\n";
  }
  md << "\nThesis Table 14 (reference, mm / °): SBM -33.51 56.44 420.49 343.05 356.52 155.41; "
        "SOT -33.11 56.29 419.48 343.14 356.51 155.44; ECT -33.36 56.45 419.85 343.10 356.52 "
        "155.43 (another scene: compare the differences).\n";
  if (result.baseline) {
    const auto& b = *result.baseline;
    md << "\n## Baseline: " << b.name << " on the same left images\n\n"
       << b.templates << " templates (" << F(b.template_seconds, 1)
       << " s to render and train); success: error <= " << F(b.success_mm, 0)
       << " mm and <= " << F(b.success_deg, 0) << "°.\n\n"
       << "| detector | images | found | successes | error mean [mm] | error mean [°] | s / image "
          "|\n"
       << "|---|---|---|---|---|---|---|\n"
       << "| LINE-2D | " << b.images << " | " << b.found << " | " << b.successes << " | "
       << F(b.mean_mm) << " | " << F(b.mean_deg) << " | " << F(b.mean_seconds) << " |\n";
    for (const auto& o : b.ours) {
      md << "| " << detection::ToString(o.method) << " (stereo pair) | " << b.images << " | "
         << o.found << " | " << o.successes << " | " << F(o.mean_mm) << " | " << F(o.mean_deg)
         << " | " << F(o.mean_seconds) << " |\n";
    }
  }
  if (result.clutter) {
    const auto& c = *result.clutter;
    md << "\n## Scenes without the part (" << c.scenes << " scenes, " << c.width_px << " x "
       << c.height_px << " px; target 0)\n\n| method | scenes with a detection |\n|---|---|\n";
    for (const auto& [m, n] : c.detections) md << "| " << m << " | " << n << " |\n";
    if (!c.examples.empty()) md << "\nExamples: " << Join(c.examples, "; ") << "\n";
    md << "\nVerification: " << c.candidates << " search candidates looked at"
       << (c.rejections.empty() ? std::string(", none rejected")
                                : ", rejected: " + Join(c.rejections, ", "))
       << ".\n";
  }
  md << "\nRendering " << F(result.render_seconds, 1) << " s, total " << F(result.seconds, 1)
     << " s.\n";
  return {root.dump(2), md.str()};
}

}  // namespace waymark::experiments
