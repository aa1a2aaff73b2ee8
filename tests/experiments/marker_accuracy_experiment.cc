// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/marker_accuracy_experiment.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::experiments {
namespace {

using markers::FrameMethod;
using markers::MarkerType;
using PlatePoses = std::vector<std::optional<Pose>>;  // per plate marker

// --- thesis reference values (section 5.5, Tables 17–24 and 55) ---------------------------
struct ThesisRow {
  std::array<double, 6> rep_range;
  std::array<double, 6> rep_tol;
  std::array<double, 3> plane_range;
  std::array<double, 3> plane_tol;
  double distance_tol;  // "tol (± x mm)" of the distance evaluation
  double max_mean_dev;  // |170 - mean| used in Eq. 108/112/116/120
  double tol_xy_w;
  double tol_xy_b;
  double tol_w;  // Table 55
  double tol_b;
  const char* source;
};

std::optional<ThesisRow> ThesisReference(MarkerType type) {
  switch (type) {
    case MarkerType::kArtmMono:
      return ThesisRow{{0.04, 0.06, 0.37, 0.34, 0.31, 0.04},
                       {0.04, 0.06, 0.36, 0.32, 0.3, 0.05},
                       {2.4, 1.7, 1.4},
                       {2.3, 1.8, 1.5},
                       3.6,
                       0.6,
                       1.3,
                       0.9,
                       2.6,
                       2.5,
                       "Table 17, Figure 99, Eq. 108-111, Table 55"};
    case MarkerType::kArtmBinocular:
      return ThesisRow{{0.01, 0.01, 0.06, 0.2, 0.2, 0.05},
                       {0.02, 0.02, 0.06, 0.2, 0.2, 0.06},
                       {0.37, 0.65, 0.73},
                       {0.37, 0.57, 0.68},
                       0.33,
                       0.02,
                       0.14,
                       0.08,
                       0.40,
                       0.38,
                       "Table 18, Figure 102, Eq. 112-115, Table 55"};
    case MarkerType::kQrcm:
      return ThesisRow{{0.004, 0.007, 0.02, 0.023, 0.031, 0.007},
                       {0.005, 0.01, 0.02, 0.025, 0.035, 0.01},
                       {0.48, 0.55, 0.74},
                       {0.37, 0.57, 0.6},
                       0.33,
                       0.10,
                       0.18,
                       0.08,
                       0.41,
                       0.38,
                       "Table 19, Figure 106, Eq. 116-119, Table 55"};
    case MarkerType::kFpm:
      return ThesisRow{{0.01, 0.02, 0.06, 0.16, 0.20, 0.06},
                       {0.015, 0.03, 0.06, 0.13, 0.1, 0.04},
                       {0.27, 0.37, 0.44},
                       {0.25, 0.38, 0.42},
                       0.17,
                       0.02,
                       0.10,
                       0.04,
                       0.27,
                       0.25,
                       "Table 20, Figure 110, Eq. 120-123, Table 55"};
    default:
      return std::nullopt;  // AprilTag and ArUco were not part of the thesis
  }
}

struct ThesisHeight {
  double height_mm;
  std::array<double, 6> rep_tol;      // Table 21
  std::array<double, 3> plane_tol;    // Table 22
  std::array<double, 3> plane_range;  // Table 23
  double subpixel_px;                 // Table 24
};

// 5.5.5 was measured with the FPM only.
const std::vector<ThesisHeight>& ThesisHeights() {
  static const std::vector<ThesisHeight> rows = {
      {300, {0.013, 0.01, 0.03, 0.12, 0.13, 0.05}, {0.34, 0.43, 0.42}, {0.35, 0.37, 0.44}, 0.55},
      {450, {0.015, 0.03, 0.03, 0.13, 0.1, 0.04}, {0.25, 0.38, 0.42}, {0.27, 0.37, 0.44}, 0.19},
      {600, {0.015, 0.02, 0.06, 0.16, 0.19, 0.05}, {0.41, 0.51, 0.53}, {0.43, 0.66, 0.56}, 0.17}};
  return rows;
}

// --- helpers ------------------------------------------------------------------------------
const char* MethodName(FrameMethod method) {
  return method == FrameMethod::kRigidFit ? "rigid-fit" : "thesis-frame";
}

// One way of measuring: a rig (estimated or true) and a frame construction.
struct Variant {
  RigSource source = RigSource::kEstimated;
  const StereoRig* rig = nullptr;
  FrameMethod method = FrameMethod::kRigidFit;  // unused for the monocular kit
};

struct Detector {
  const MarkerKit* kit;
  std::vector<Variant> variants;

  // Poses per variant and plate marker.
  std::vector<PlatePoses> Run(const FramePair& frames) const {
    const auto index_of = [&](int id) -> int {
      for (std::size_t k = 0; k < kit->plate_ids.size(); ++k) {
        if (kit->plate_ids[k] == id) return static_cast<int>(k);
      }
      return -1;
    };
    std::vector<PlatePoses> out;
    const auto collect = [&](const std::vector<markers::MarkerPose3d>& found) {
      PlatePoses poses(kit->plate_ids.size());
      for (const auto& m : found) {
        const int k = index_of(m.id);
        if (k >= 0) {
          poses[static_cast<std::size_t>(k)] = m.camera_from_marker.WithFrames({}, {});
        }
      }
      out.push_back(std::move(poses));
    };
    for (const Variant& v : variants) {
      if (!kit->binocular) {
        collect(markers::DetectMono(*kit->detector, frames.left, v.rig->left()));
        continue;
      }
      markers::StereoPoseOptions options;
      options.method = v.method;
      collect(markers::DetectStereo(*kit->detector, frames, *v.rig, options).markers);
    }
    return out;
  }
};

struct TruthAccumulator {
  std::vector<double> translation_mm;
  std::vector<double> rotation_deg;
  Eigen::Vector3d bias_sum = Eigen::Vector3d::Zero();

  void Add(const Pose& truth, const Pose& estimate) {
    const PoseDifference d = Difference(truth, estimate);
    translation_mm.push_back(MmFromM(d.translation_m));
    rotation_deg.push_back(DegFromRad(d.rotation_rad));
    bias_sum += MmFromM(1.0) * (estimate.translation() - truth.translation());
  }
  GroundTruthErrors Summary() const {
    GroundTruthErrors e;
    e.count = static_cast<int>(translation_mm.size());
    if (e.count == 0) return e;
    double sq = 0.0;
    for (const double t : translation_mm) sq += t * t;
    e.rms_translation_mm = std::sqrt(sq / e.count);
    const SampleStats t = Describe(translation_mm);
    const SampleStats r = Describe(rotation_deg);
    e.mean_translation_mm = t.mean;
    e.max_translation_mm = t.max;
    e.mean_rotation_deg = r.mean;
    e.max_rotation_deg = r.max;
    for (int i = 0; i < 3; ++i) e.mean_xyz_mm[static_cast<std::size_t>(i)] = bias_sum[i] / e.count;
    return e;
  }
};

// Everything measured at one height with one method, before the statistics.
struct HeightData {
  std::vector<PlatePoses> static_poses;  // per grab
  std::vector<Pose> static_truth;        // per marker
  std::vector<PlatePoses> placement_poses;
  std::vector<std::vector<Pose>> placement_truth;    // per placement, per marker
  std::vector<std::vector<bool>> placement_in_view;  // per placement, per marker
};

HeightResult Evaluate(const HeightData& data, const MarkerPlate& plate,
                      const MarkerAccuracyOptions& options, const StereoRig& rig, double height_mm,
                      bool all_four) {
  HeightResult r;
  r.height_mm = height_mm;
  r.all_four_required = all_four;
  // Repeatability (Tables 17–21).
  TruthAccumulator static_truth;
  for (std::size_t k = 0; k < plate.ids.size(); ++k) {
    std::vector<Vector6d> samples;
    for (const auto& grab : data.static_poses) {
      ++r.expected_static;
      if (!grab[k]) continue;
      ++r.detected_static;
      samples.push_back(PoseComponents(*grab[k], samples.empty() ? nullptr : &samples.front()));
      static_truth.Add(data.static_truth[k], *grab[k]);
    }
    r.repeatability_per_marker.push_back(SpreadOf(samples));
  }
  for (const Spread6& s : r.repeatability_per_marker) {
    for (std::size_t c = 0; c < 6; ++c) {
      r.repeatability.range[c] = std::max(r.repeatability.range[c], s.range[c]);
      r.repeatability.tol[c] = std::max(r.repeatability.tol[c], s.tol[c]);
    }
  }
  r.static_truth = static_truth.Summary();

  // Placements: distances, plane deviations, ground truth.
  r.placements = static_cast<int>(data.placement_poses.size());
  TruthAccumulator placement_truth;
  std::vector<Eigen::Vector3d> xyz, xya, xyb, true_xyz;
  const Vector6d* reference = nullptr;
  Vector6d first;
  std::vector<double> distance_errors;
  std::vector<std::vector<double>> distances(kPlatePairs.size());
  for (std::size_t p = 0; p < data.placement_poses.size(); ++p) {
    const PlatePoses& poses = data.placement_poses[p];
    for (std::size_t k = 0; k < poses.size(); ++k) {
      if (!data.placement_in_view[p][k]) continue;
      ++r.expected_placement_markers;
      if (!poses[k]) continue;
      ++r.detected_placement_markers;
      const Vector6d v = PoseComponents(*poses[k], reference);
      if (reference == nullptr) {
        first = v;
        reference = &first;
      }
      xyz.emplace_back(v[0], v[1], v[2]);
      xya.emplace_back(v[0], v[1], v[3]);
      xyb.emplace_back(v[0], v[1], v[4]);
      true_xyz.push_back(MmFromM(1.0) * data.placement_truth[p][k].translation());
      placement_truth.Add(data.placement_truth[p][k], *poses[k]);
    }
    for (std::size_t q = 0; q < kPlatePairs.size(); ++q) {
      const auto i = static_cast<std::size_t>(kPlatePairs[q][0]);
      const auto j = static_cast<std::size_t>(kPlatePairs[q][1]);
      if (!poses[i] || !poses[j]) continue;
      const double d = MmFromM((poses[i]->translation() - poses[j]->translation()).norm());
      distances[q].push_back(d);
      const double truth = MmFromM((plate.true_plate_from_marker[i].translation() -
                                    plate.true_plate_from_marker[j].translation())
                                       .norm());
      distance_errors.push_back(d - truth);
    }
  }
  r.placement_truth = placement_truth.Summary();
  static const std::array<const char*, 4> kPairNames = {"A/B", "F/G", "A/F", "B/G"};
  double pooled_sq = 0.0;
  int pooled_n = 0, pooled_groups = 0;
  for (std::size_t q = 0; q < kPlatePairs.size(); ++q) {
    if (distances[q].empty()) continue;
    DistanceRow row;
    row.pair = kPairNames[q];
    row.measured_mm = Describe(distances[q]);
    const auto i = static_cast<std::size_t>(kPlatePairs[q][0]);
    const auto j = static_cast<std::size_t>(kPlatePairs[q][1]);
    row.as_printed_mm = MmFromM((plate.true_plate_from_marker[i].translation() -
                                 plate.true_plate_from_marker[j].translation())
                                    .norm());
    row.mean_error_mm = row.measured_mm.mean - row.as_printed_mm;
    for (const double d : distances[q])
      pooled_sq += (d - row.measured_mm.mean) * (d - row.measured_mm.mean);
    pooled_n += static_cast<int>(distances[q].size());
    ++pooled_groups;
    r.max_abs_mean_deviation_mm = std::max(
        r.max_abs_mean_deviation_mm, std::abs(options.plate.spacing_mm - row.measured_mm.mean));
    r.distances.push_back(row);
  }
  if (pooled_n > pooled_groups) {
    r.distance_tol_mm = ThesisTol(std::sqrt(pooled_sq / (pooled_n - pooled_groups)));
    const double mtol_width = 2.0 * options.plate.tolerance_mm;
    r.tol_xy_w_mm = WorstCaseError(r.max_abs_mean_deviation_mm, mtol_width, r.distance_tol_mm);
    r.tol_xy_b_mm = BestCaseError(r.distance_tol_mm);
    r.tol_xy_w_strict_mm =
        WorstCaseError(r.max_abs_mean_deviation_mm, mtol_width, 2.0 * r.distance_tol_mm);
    r.tol_xy_b_strict_mm = BestCaseError(2.0 * r.distance_tol_mm);
  }
  if (!distance_errors.empty()) {
    double sq = 0.0;
    for (const double e : distance_errors) {
      sq += e * e;
      r.distance_truth_max_mm = std::max(r.distance_truth_max_mm, std::abs(e));
    }
    r.distance_truth_rms_mm = std::sqrt(sq / static_cast<double>(distance_errors.size()));
  }
  if (xyz.size() >= 3) {
    const std::array<const std::vector<Eigen::Vector3d>*, 3> sets = {&xyz, &xya, &xyb};
    for (std::size_t c = 0; c < 3; ++c) {
      const PlaneFit fit = FitPlane(*sets[c]);
      r.plane_range[c] = fit.deviation.range;
      r.plane_tol[c] = ThesisTol(fit.deviation.std_dev);
    }
    const PlaneFit true_fit = FitPlane(true_xyz);
    double sq = 0.0;
    for (const double d : true_fit.signed_distances) sq += d * d;
    r.true_plane_rms_mm = std::sqrt(sq / static_cast<double>(true_fit.signed_distances.size()));
    r.tol_w_mm = CombinedTolerance(r.tol_xy_w_mm, r.plane_tol[0]);
    r.tol_b_mm = CombinedTolerance(r.tol_xy_b_mm, r.plane_tol[0]);
    // Table 24 (Eq. 42): subPix = Δz B f / (2 CellSize z²); with f in pixels CellSize drops out.
    const double baseline_mm = MmFromM(rig.BaselineM());
    const double f_px = rig.left().intrinsics().fx;
    r.subpixel_px = r.plane_range[0] * baseline_mm * f_px / (2.0 * height_mm * height_mm);
  }
  return r;
}

}  // namespace

std::vector<std::string> MarkerAccuracyOptions::Validate() const {
  std::vector<std::string> problems;
  const auto check = [&](bool ok, const std::string& message) {
    if (!ok) problems.push_back(message);
  };
  check(static_detections >= 2 && static_detections <= 10000,
        "static_detections: must be in [2, 10000], got " + std::to_string(static_detections));
  check(placements >= 3 && placements <= 10000,
        "placements: must be in [3, 10000], got " + std::to_string(placements));
  check(!heights_mm.empty(), "heights_mm: needs at least one height");
  for (const double h : heights_mm) {
    check(std::isfinite(h) && h >= 150.0 && h <= 2000.0,
          "heights_mm: each must be in [150, 2000] mm, got " + std::to_string(h));
  }
  check(std::isfinite(max_yaw_deg) && max_yaw_deg >= 0.0 && max_yaw_deg <= 180.0,
        "max_yaw_deg: must be in [0, 180], got " + std::to_string(max_yaw_deg));
  check(std::isfinite(margin_px) && margin_px >= 0.0,
        "margin_px: must be >= 0, got " + std::to_string(margin_px));
  check(max_placement_tries >= placements,
        "max_placement_tries: must be >= placements, got " + std::to_string(max_placement_tries));
  check(plate.spacing_mm > 0.0,
        "plate.spacing_mm: must be > 0, got " + std::to_string(plate.spacing_mm));
  check(plate.tolerance_mm >= 0.0,
        "plate.tolerance_mm: must be >= 0, got " + std::to_string(plate.tolerance_mm));
  if (rigs != RigChoice::kTrue) {
    for (const auto& p : calibration.Validate()) problems.push_back("calibration." + p);
  }
  return problems;
}

std::optional<RigChoice> ParseRigChoice(std::string_view text) {
  if (text == "estimated") return RigChoice::kEstimated;
  if (text == "true") return RigChoice::kTrue;
  if (text == "both") return RigChoice::kBoth;
  return std::nullopt;
}

std::string_view RigSourceName(RigSource source) {
  return source == RigSource::kEstimated ? "estimated" : "true";
}

std::string_view RigSourceLabel(RigSource source) {
  return source == RigSource::kEstimated ? "estimated rig (calibrated from rendered views)"
                                         : "true rig (reference, not reachable in practice)";
}

namespace {

void ThrowIfBadOptions(const MarkerAccuracyOptions& options) {
  ThrowIfProblems("marker-accuracy options", options.Validate());
}

}  // namespace

MarkerAccuracyResult RunMarkerAccuracy(const sim::Scenario& scenario, const MarkerKit& kit,
                                       const MarkerAccuracyOptions& options,
                                       ProgressSink& progress) {
  ThrowIfBadOptions(options);
  std::optional<RenderedCalibration> calibration;
  double begin = 0.0;
  if (options.rigs != RigChoice::kTrue) {
    // The technician's first step: calibrate the pair from views of the calibration plate.
    begin = 0.3;
    SubProgress sub(progress, 0.0, begin);
    calibration = CalibrateRigFromRenders(scenario, options.calibration, sub);
  }
  SubProgress rest(progress, begin, 1.0);
  MarkerAccuracyResult result = RunMarkerAccuracyWithCalibration(
      scenario, kit, options, calibration ? &*calibration : nullptr, rest);
  if (calibration) result.seconds += calibration->seconds;
  return result;
}

MarkerAccuracyResult RunMarkerAccuracyWithCalibration(const sim::Scenario& scenario,
                                                      const MarkerKit& kit,
                                                      const MarkerAccuracyOptions& options,
                                                      const RenderedCalibration* calibration,
                                                      ProgressSink& progress) {
  ThrowIfBadOptions(options);
  const bool use_estimate = options.rigs != RigChoice::kTrue;
  const bool use_truth = options.rigs != RigChoice::kEstimated;
  if (use_estimate) {
    Require(calibration != nullptr, "marker-accuracy: an estimated rig needs a calibration");
    const StereoRig truth(scenario.rig.left.Model(), scenario.rig.right.Model(),
                          scenario.right_from_left());
    Require(calibration->rig.left().width() == truth.left().width() &&
                calibration->rig.left().height() == truth.left().height() &&
                Difference(calibration->true_rig.right_from_left(), truth.right_from_left())
                        .translation_m < 1e-12,
            "marker-accuracy: the calibration was made for another scenario or resolution");
  }
  const auto start = std::chrono::steady_clock::now();
  MarkerAccuracyResult result;
  result.type = kit.type;
  result.width_px = scenario.rig.left.width_px;
  result.height_px = scenario.rig.left.height_px;
  if (use_estimate) result.calibration = *calibration;
  const MarkerPlate plate =
      MakeMarkerPlate(kit, options.plate, MixSeed(options.seed, HashName("marker_plate")));
  Detector detector{&kit, {}};
  std::vector<RigSource> sources;
  if (use_estimate) sources.push_back(RigSource::kEstimated);
  if (use_truth) sources.push_back(RigSource::kTrue);
  const std::vector<FrameMethod> frame_methods =
      kit.binocular ? std::vector<FrameMethod>{FrameMethod::kRigidFit, FrameMethod::kThesisFrame}
                    : std::vector<FrameMethod>{FrameMethod::kPnp};
  for (const RigSource source : sources) {
    for (const FrameMethod method : frame_methods) {
      detector.variants.push_back({source, nullptr, method});
      MethodResult m;
      m.method = kit.binocular ? MethodName(method) : "mono-pnp";
      m.rig_source = source;
      result.methods.push_back(std::move(m));
    }
  }
  const std::vector<int> all = {0, 1, 2, 3};
  const double total = static_cast<double>(options.heights_mm.size()) *
                       (options.static_detections + options.placements);
  double done = 0.0;
  for (std::size_t hi = 0; hi < options.heights_mm.size(); ++hi) {
    const double height_mm = options.heights_mm[hi];
    PlateBench bench(scenario, plate, MFromMm(height_mm));
    for (std::size_t v = 0; v < detector.variants.size(); ++v) {
      Variant& variant = detector.variants[v];
      variant.rig = variant.source == RigSource::kEstimated ? &calibration->rig : &bench.rig();
      result.methods[v].rig = *variant.rig;
    }
    std::vector<HeightData> data(detector.variants.size());
    const std::uint64_t height_seed = MixSeed(options.seed, static_cast<std::uint64_t>(height_mm));

    // Static plate: centred when it fits, else marker A in the middle of the overlap.
    Pose static_pose = bench.WorldFromPlate(0.0, 0.0, 0.0);
    if (!bench.MarkersInView(static_pose, all, options.margin_px, kit.binocular)) {
      const double s = MFromMm(options.plate.spacing_mm) / 2.0;
      static_pose = bench.WorldFromPlate(s, -s, 0.0);
    }
    bench.SetPlatePose(static_pose);
    bench.Render();
    for (auto& d : data) {
      for (int k = 0; k < 4; ++k) d.static_truth.push_back(bench.TrueCameraFromMarker(k));
    }
    for (int g = 0; g < options.static_detections; ++g) {
      const FramePair frames = bench.Expose(MixSeed(height_seed, 1000000u + g));
      const auto poses = detector.Run(frames);
      for (std::size_t m = 0; m < poses.size(); ++m) data[m].static_poses.push_back(poses[m]);
      progress.Report(++done / total, "static detections");
    }

    // Random placements in the table plane.
    Random rng(MixSeed(height_seed, HashName("placements")));
    const double fx = bench.rig().left().intrinsics().fx;
    const double half_x = 0.5 * bench.rig().left().width() / fx * MFromMm(height_mm);
    const double half_y = 0.5 * bench.rig().left().height() / fx * MFromMm(height_mm);
    const double max_yaw = RadFromDeg(options.max_yaw_deg);
    const auto sample = [&] {
      const double x = rng.Uniform(-half_x, half_x);
      const double y = rng.Uniform(-half_y, half_y);
      return bench.WorldFromPlate(x, y, rng.Uniform(-max_yaw, max_yaw));
    };
    // Require all four markers where the plate fits (>= 5 % of random placements), else any
    // marker in view (300 mm: "possible only close to the sensor border", 5.5.5).
    int fits = 0;
    for (int t = 0; t < 2000; ++t) {
      fits += bench.MarkersInView(sample(), all, options.margin_px, kit.binocular) ? 1 : 0;
    }
    const bool all_four = fits >= 100;
    int tries = 0;
    int placed = 0;
    while (placed < options.placements && tries < options.max_placement_tries) {
      ++tries;
      const Pose world_from_plate = sample();
      std::vector<bool> in_view(4);
      int visible = 0;
      for (int k = 0; k < 4; ++k) {
        in_view[static_cast<std::size_t>(k)] =
            bench.MarkersInView(world_from_plate, {k}, options.margin_px, kit.binocular);
        visible += in_view[static_cast<std::size_t>(k)] ? 1 : 0;
      }
      if (all_four ? visible < 4 : visible < 1) continue;
      bench.SetPlatePose(world_from_plate);
      bench.Render();
      const auto poses = detector.Run(bench.Expose(MixSeed(height_seed, 2000000u + placed)));
      std::vector<Pose> truth;
      for (int k = 0; k < 4; ++k) truth.push_back(bench.TrueCameraFromMarker(k));
      for (std::size_t m = 0; m < poses.size(); ++m) {
        data[m].placement_poses.push_back(poses[m]);
        data[m].placement_truth.push_back(truth);
        data[m].placement_in_view.push_back(in_view);
      }
      ++placed;
      progress.Report(++done / total, "random placements");
    }
    for (std::size_t m = 0; m < data.size(); ++m) {
      result.methods[m].heights.push_back(
          Evaluate(data[m], plate, options, *detector.variants[m].rig, height_mm, all_four));
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

// --- output ---------------------------------------------------------------------------------
namespace {

nlohmann::json ToJson(const std::array<double, 6>& a) {
  return {a[0], a[1], a[2], a[3], a[4], a[5]};
}
nlohmann::json ToJson(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

nlohmann::json ToJson(const GroundTruthErrors& e) {
  return {{"count", e.count},
          {"mean_translation_mm", e.mean_translation_mm},
          {"rms_translation_mm", e.rms_translation_mm},
          {"max_translation_mm", e.max_translation_mm},
          {"mean_rotation_deg", e.mean_rotation_deg},
          {"max_rotation_deg", e.max_rotation_deg},
          {"mean_xyz_error_mm", {e.mean_xyz_mm[0], e.mean_xyz_mm[1], e.mean_xyz_mm[2]}}};
}

nlohmann::json ToJson(const HeightResult& h) {
  nlohmann::json distances = nlohmann::json::array();
  for (const auto& d : h.distances) {
    distances.push_back({{"pair", d.pair},
                         {"count", d.measured_mm.count},
                         {"mean_mm", d.measured_mm.mean},
                         {"min_mm", d.measured_mm.min},
                         {"max_mm", d.measured_mm.max},
                         {"std_mm", d.measured_mm.std_dev},
                         {"as_printed_mm", d.as_printed_mm},
                         {"mean_error_vs_printed_mm", d.mean_error_mm}});
  }
  nlohmann::json per_marker = nlohmann::json::array();
  for (const auto& s : h.repeatability_per_marker) {
    per_marker.push_back({{"range_rep", ToJson(s.range)}, {"tol_rep", ToJson(s.tol)}});
  }
  return {{"height_mm", h.height_mm},
          {"static",
           {{"expected", h.expected_static},
            {"detected", h.detected_static},
            {"range_rep_xyz_mm_abg_deg", ToJson(h.repeatability.range)},
            {"tol_rep_xyz_mm_abg_deg", ToJson(h.repeatability.tol)},
            {"per_marker", per_marker},
            {"truth_error", ToJson(h.static_truth)}}},
          {"placements",
           {{"count", h.placements},
            {"all_four_required", h.all_four_required},
            {"expected_markers", h.expected_placement_markers},
            {"detected_markers", h.detected_placement_markers},
            {"distances", distances},
            {"distance_tol_mm", h.distance_tol_mm},
            {"max_abs_mean_deviation_mm", h.max_abs_mean_deviation_mm},
            {"tol_xy_w_mm", h.tol_xy_w_mm},
            {"tol_xy_b_mm", h.tol_xy_b_mm},
            {"tol_xy_w_strict_eq98_mm", h.tol_xy_w_strict_mm},
            {"tol_xy_b_strict_eq99_mm", h.tol_xy_b_strict_mm},
            {"plane_range_z_mm_a_b_deg", ToJson(h.plane_range)},
            {"plane_tol_z_mm_a_b_deg", ToJson(h.plane_tol)},
            {"tol_w_mm", h.tol_w_mm},
            {"tol_b_mm", h.tol_b_mm},
            {"subpixel_px", h.subpixel_px},
            {"truth_error", ToJson(h.placement_truth)},
            {"distance_vs_printed_rms_mm", h.distance_truth_rms_mm},
            {"distance_vs_printed_max_mm", h.distance_truth_max_mm},
            {"true_points_off_plane_rms_mm", h.true_plane_rms_mm}}}};
}

std::string RowTitle(const MethodResult& m) {
  return std::string(RigSourceLabel(m.rig_source)) + ", frame " + m.method;
}

std::string Fmt(double v, int digits = 3) {
  char b[64];
  std::snprintf(b, sizeof(b), "%.*f", digits, v);
  return b;
}

std::string Row(const std::string& label, const std::vector<double>& values, int digits = 3) {
  std::string s = "| " + label + " |";
  for (const double v : values) s += " " + Fmt(v, digits) + " |";
  return s + "\n";
}

std::vector<double> V(const std::array<double, 6>& a) { return {a.begin(), a.end()}; }
std::vector<double> V(const std::array<double, 3>& a) { return {a.begin(), a.end()}; }

const HeightResult* AtHeight(const MethodResult& m, double height_mm) {
  for (const auto& h : m.heights) {
    if (std::abs(h.height_mm - height_mm) < 1e-6) return &h;
  }
  return nullptr;
}

}  // namespace

ExperimentReport FormatMarkerAccuracy(const MarkerAccuracyResult& result,
                                      const MarkerAccuracyOptions& options) {
  const std::string type_name(markers::MarkerTypeName(result.type));
  const auto thesis = ThesisReference(result.type);
  nlohmann::json methods = nlohmann::json::array();
  for (const auto& m : result.methods) {
    nlohmann::json heights = nlohmann::json::array();
    for (const auto& h : m.heights) heights.push_back(ToJson(h));
    methods.push_back({{"method", m.method},
                       {"rig", RigSourceName(m.rig_source)},
                       {"rig_label", RigSourceLabel(m.rig_source)},
                       {"rig_baseline_mm", MmFromM(m.rig.BaselineM())},
                       {"heights", heights}});
  }
  nlohmann::json thesis_json = nullptr;
  if (thesis) {
    thesis_json = {{"source", thesis->source},
                   {"height_mm", 450},
                   {"range_rep_xyz_mm_abg_deg", ToJson(thesis->rep_range)},
                   {"tol_rep_xyz_mm_abg_deg", ToJson(thesis->rep_tol)},
                   {"plane_range_z_mm_a_b_deg", ToJson(thesis->plane_range)},
                   {"plane_tol_z_mm_a_b_deg", ToJson(thesis->plane_tol)},
                   {"distance_tol_mm", thesis->distance_tol},
                   {"max_abs_mean_deviation_mm", thesis->max_mean_dev},
                   {"tol_xy_w_mm", thesis->tol_xy_w},
                   {"tol_xy_b_mm", thesis->tol_xy_b},
                   {"tol_w_mm", thesis->tol_w},
                   {"tol_b_mm", thesis->tol_b}};
    if (result.type == MarkerType::kFpm) {
      nlohmann::json rows = nlohmann::json::array();
      for (const auto& t : ThesisHeights()) {
        rows.push_back({{"height_mm", t.height_mm},
                        {"tol_rep_xyz_mm_abg_deg", ToJson(t.rep_tol)},
                        {"plane_tol_z_mm_a_b_deg", ToJson(t.plane_tol)},
                        {"plane_range_z_mm_a_b_deg", ToJson(t.plane_range)},
                        {"subpixel_px", t.subpixel_px}});
      }
      thesis_json["height_study"] = rows;
      thesis_json["height_study_source"] = "Tables 21-24";
    }
  }
  const nlohmann::json root = {
      {"experiment", "marker-accuracy"},
      {"thesis_section", "5.5"},
      {"type", type_name},
      {"resolution_px", {result.width_px, result.height_px}},
      {"seed", options.seed},
      {"static_detections", options.static_detections},
      {"placements", options.placements},
      {"max_yaw_deg", options.max_yaw_deg},
      {"plate",
       {{"spacing_mm", options.plate.spacing_mm}, {"tolerance_mm", options.plate.tolerance_mm}}},
      {"notes",
       "tol = 5.01 sigma (statistics.h). tol_rep: worst of the four markers per component. "
       "tol_xy_w/b follow Eq. 108-123 as printed (tol's ± value used where Eq. 98 has the full "
       "width); *_strict_* use the full width. methods[] with rig 'estimated' measured with "
       "the stereo rig calibrated from rendered plate views (the result, as the thesis "
       "measured: calibration error included); rig 'true' with the simulator's true rig on the "
       "same images (a reference, not reachable in practice)."},
      {"seconds", result.seconds},
      {"rigs", options.rigs == RigChoice::kBoth        ? "both"
               : options.rigs == RigChoice::kEstimated ? "estimated"
                                                       : "true"},
      {"calibration", result.calibration
                          ? nlohmann::json::parse(RenderedCalibrationJson(*result.calibration))
                          : nlohmann::json(nullptr)},
      {"methods", methods},
      {"thesis", thesis_json}};

  std::ostringstream md;
  md << "## marker-accuracy " << type_name << " (thesis 5.5), " << result.width_px << "x"
     << result.height_px << ", " << options.static_detections << " static grabs, "
     << options.placements << " placements, seed " << options.seed << "\n\n";
  if (result.calibration) {
    const RenderedCalibration& c = *result.calibration;
    md << "Stereo rig calibrated from " << c.views_rendered << " rendered plate views ("
       << c.views_detected << " detected in both images, " << c.views_used << " used): RMS "
       << Fmt(c.rms_px, 4) << " px, mean error left / right " << Fmt(c.mean_error_left_px, 4)
       << " / " << Fmt(c.mean_error_right_px, 4) << " px (Table 7), rectification error "
       << Fmt(c.rectification_error_px, 4) << " px (Eq. 39). Against the truth: baseline "
       << Fmt(c.baseline_error_mm, 4) << " mm, right_from_left "
       << Fmt(c.right_from_left_translation_error_mm, 4) << " mm / "
       << Fmt(c.right_from_left_rotation_error_deg, 5) << " deg, fx left / right "
       << Fmt(c.fx_left_error_px, 3) << " / " << Fmt(c.fx_right_error_px, 3) << " px.\n\n";
  } else {
    md << "Measured with the true rig only (--rig true): no calibration error included.\n\n";
  }
  md << "Summary at every height (the first row is the result; true-rig rows are a reference, "
        "not reachable in practice)\n\n"
     << "| rig | frame | height | tol_rep Z | distance tol ± | max abs(170-mean) | tol_XY_w | "
        "tol_Z | tol_w (Table 55) | true pose err mean / max [mm] | distance vs printed rms "
        "[mm] |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const MethodResult& m : result.methods) {
    for (const HeightResult& h : m.heights) {
      md << "| " << RigSourceLabel(m.rig_source) << " | " << m.method << " | "
         << Fmt(h.height_mm, 0) << " | " << Fmt(h.repeatability.tol[2]) << " | "
         << Fmt(h.distance_tol_mm) << " | " << Fmt(h.max_abs_mean_deviation_mm) << " | "
         << Fmt(h.tol_xy_w_mm) << " | " << Fmt(h.plane_tol[0]) << " | " << Fmt(h.tol_w_mm) << " | "
         << Fmt(h.placement_truth.mean_translation_mm) << " / "
         << Fmt(h.placement_truth.max_translation_mm) << " | " << Fmt(h.distance_truth_rms_mm)
         << " |\n";
    }
  }
  if (thesis) {
    md << "| thesis (" << thesis->source << ") | | 450 | " << Fmt(thesis->rep_tol[2], 2) << " | "
       << Fmt(thesis->distance_tol, 2) << " | " << Fmt(thesis->max_mean_dev, 2) << " | "
       << Fmt(thesis->tol_xy_w, 2) << " | " << Fmt(thesis->plane_tol[0], 2) << " | "
       << Fmt(thesis->tol_w, 2) << " | | |\n";
  }
  md << "\n";
  for (std::size_t mi = 0; mi < result.methods.size(); ++mi) {
    const MethodResult& m = result.methods[mi];
    md << "### " << RowTitle(m) << (mi == 0 ? " (default)" : "") << "\n\n";
    const HeightResult* ref = AtHeight(m, options.reference_height_mm);
    if (ref != nullptr) {
      md << "Repeatability at " << Fmt(ref->height_mm, 0) << " mm (Tables 17-20), "
         << ref->detected_static << "/" << ref->expected_static << " detections\n\n"
         << "| | X [mm] | Y [mm] | Z [mm] | α [°] | β [°] | γ [°] "
            "|\n|---|---|---|---|---|---|---|\n"
         << Row("range_rep", V(ref->repeatability.range), 4)
         << Row("tol_rep ±", V(ref->repeatability.tol), 4);
      if (thesis) {
        md << Row("thesis range_rep", V(thesis->rep_range), 3)
           << Row("thesis tol_rep ±", V(thesis->rep_tol), 3);
      }
      md << "\nDistances over " << ref->placements << " placements ("
         << ref->detected_placement_markers << "/" << ref->expected_placement_markers
         << " markers found), nominal " << Fmt(options.plate.spacing_mm, 1) << " mm\n\n"
         << "| pair | n | mean | min | max | as printed | mean - printed "
            "|\n|---|---|---|---|---|---|---|\n";
      for (const auto& d : ref->distances) {
        md << "| " << d.pair << " | " << d.measured_mm.count << " | " << Fmt(d.measured_mm.mean)
           << " | " << Fmt(d.measured_mm.min) << " | " << Fmt(d.measured_mm.max) << " | "
           << Fmt(d.as_printed_mm) << " | " << Fmt(d.mean_error_mm) << " |\n";
      }
      md << "\n| | tol ± | max abs(170-mean) | tol_XY_w | tol_XY_b | tol_Z | tol_w (Table 55) | "
            "tol_b |\n"
            "|---|---|---|---|---|---|---|---|\n"
         << Row("sim", {ref->distance_tol_mm, ref->max_abs_mean_deviation_mm, ref->tol_xy_w_mm,
                        ref->tol_xy_b_mm, ref->plane_tol[0], ref->tol_w_mm, ref->tol_b_mm});
      if (thesis) {
        md << Row("thesis",
                  {thesis->distance_tol, thesis->max_mean_dev, thesis->tol_xy_w, thesis->tol_xy_b,
                   thesis->plane_tol[0], thesis->tol_w, thesis->tol_b},
                  2);
      }
      md << "\n(Eq. 98 read with the full width 2·tol: tol_XY_w " << Fmt(ref->tol_xy_w_strict_mm)
         << ", tol_XY_b " << Fmt(ref->tol_xy_b_strict_mm) << " mm.)\n\n"
         << "Plane deviation (Figures 99-110)\n\n| | Z [mm] | α [°] | β [°] |\n|---|---|---|---|\n"
         << Row("range", V(ref->plane_range)) << Row("tol ±", V(ref->plane_tol));
      if (thesis) {
        md << Row("thesis range", V(thesis->plane_range), 2)
           << Row("thesis tol ±", V(thesis->plane_tol), 2);
      }
      md << "\n";
    }
    md << "Height study (Tables 21-24)\n\n"
       << "| height | tol_rep X | Y | Z | α | β | γ | tol_Z | tol_α | tol_β | range Z | α | β | "
          "subPix [px] | source |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& h : m.heights) {
      std::vector<double> v = V(h.repeatability.tol);
      for (const double x : h.plane_tol) v.push_back(x);
      for (const double x : h.plane_range) v.push_back(x);
      v.push_back(h.subpixel_px);
      std::string row = Row(Fmt(h.height_mm, 0), v);
      row.insert(row.size() - 1, " sim |");
      md << row;
      if (result.type == MarkerType::kFpm) {
        for (const auto& t : ThesisHeights()) {
          if (std::abs(t.height_mm - h.height_mm) > 1e-6) continue;
          std::vector<double> tv = V(t.rep_tol);
          for (const double x : t.plane_tol) tv.push_back(x);
          for (const double x : t.plane_range) tv.push_back(x);
          tv.push_back(t.subpixel_px);
          std::string trow = Row(Fmt(t.height_mm, 0), tv);
          trow.insert(trow.size() - 1, " thesis |");
          md << trow;
        }
      }
    }
    md << "\nGround truth (not measurable in the thesis)\n\n"
       << "| height | static n | static mean / max err [mm] | static mean err [°] | placement n | "
          "placement mean / rms / max [mm] | max [°] | distance vs printed rms / max [mm] | "
          "all four |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& h : m.heights) {
      md << "| " << Fmt(h.height_mm, 0) << " | " << h.static_truth.count << " | "
         << Fmt(h.static_truth.mean_translation_mm) << " / "
         << Fmt(h.static_truth.max_translation_mm) << " | " << Fmt(h.static_truth.mean_rotation_deg)
         << " | " << h.placement_truth.count << " | " << Fmt(h.placement_truth.mean_translation_mm)
         << " / " << Fmt(h.placement_truth.rms_translation_mm) << " / "
         << Fmt(h.placement_truth.max_translation_mm) << " | "
         << Fmt(h.placement_truth.max_rotation_deg) << " | " << Fmt(h.distance_truth_rms_mm)
         << " / " << Fmt(h.distance_truth_max_mm) << " | " << (h.all_four_required ? "yes" : "no")
         << " |\n";
    }
    md << "\n";
  }
  md << "Run time " << Fmt(result.seconds, 1) << " s.\n";
  return {root.dump(2) + "\n", md.str()};
}

}  // namespace waymark::experiments
