// SPDX-License-Identifier: GPL-3.0-or-later
// The object-accuracy experiment's bench (PartBench) at 640 x 512 with the demo part's pose
// range: the search finds the part at random placements on the measurement plate.
//
// DISABLED_RecallDiagnostic prints, per placement, what the whole-image search and a search
// with a tight prior at the truth find (score, error) in both images, and the view angles
// against the pose range; run by hand:
//   build/default/tests/experiments/object_experiments_test --gtest_also_run_disabled_tests
//       --gtest_filter='*RecallDiagnostic*'
#include "tests/experiments/object_accuracy_experiment.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "engine/cad/cad_model.h"
#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/detection/shape_search.h"

namespace waymark::experiments {
namespace {

struct Fixture {
  sim::Scenario scenario;
  std::unique_ptr<PartBench> bench;
  cad::CadModel cad;
  std::unique_ptr<detection::ContourProjector> projector;
  detection::ShapeModel left, right;
  std::unique_ptr<detection::ObjectDetector> detector;  // true rig
};

const Fixture& Get() {
  static const std::unique_ptr<Fixture> f = [] {
    auto x = std::make_unique<Fixture>();
    x->scenario = ScenarioAtResolution(sim::DefaultScenario(), 4);
    x->bench = std::make_unique<PartBench>(x->scenario, PartBenchOptions{});
    x->cad = cad::ModelFromMesh(x->bench->cad_mesh(), "demo_part");
    x->projector = std::make_unique<detection::ContourProjector>(x->cad.mesh);
    detection::ShapeModelOptions o;
    o.range = detection::DemoPartPoseRange();
    if (const char* step = std::getenv("VIEW_STEP")) o.view_step_px = std::atof(step);
    if (const char* step = std::getenv("DISTANCE_STEP")) o.distance_step_px = std::atof(step);
    const char* env = std::getenv("WAYMARK_MODEL_CACHE");
    const std::filesystem::path cache = env ? env : "/tmp/waymark-test-models";
    x->left = detection::LoadOrCreateShapeModel(cache, x->cad.mesh, x->cad.fingerprint,
                                                x->bench->true_rig().left(), o);
    x->right = detection::LoadOrCreateShapeModel(cache, x->cad.mesh, x->cad.fingerprint,
                                                 x->bench->true_rig().right(), o);
    x->detector = std::make_unique<detection::ObjectDetector>(x->cad, x->left, x->right,
                                                              x->bench->true_rig());
    return x;
  }();
  return *f;
}

// Placements as the experiment draws them (in view of both cameras, inside the pose range).
std::vector<Pose> Placements(const Fixture& f, int count, std::uint64_t seed) {
  Random rng(seed);
  const detection::PoseRange range = detection::DemoPartPoseRange();
  const auto in_range = [&](const Eigen::Vector3d& v) {
    return v[0] >= range.latitude_min_deg + 1.0 && v[2] >= range.distance_min_m &&
           v[2] <= range.distance_max_m;
  };
  const double px = MFromMm(PartBenchOptions{}.plate_size_x_mm) / 2.0 - 0.05;
  const double py = MFromMm(PartBenchOptions{}.plate_size_y_mm) / 2.0 - 0.035;
  std::vector<Pose> out;
  for (int tries = 0; static_cast<int>(out.size()) < count && tries < 100000; ++tries) {
    const Pose pose =
        f.bench->WorldFromPart(rng.Uniform(-px, px), rng.Uniform(-py, py), rng.Uniform(-kPi, kPi));
    if (!f.bench->PartInView(pose) || !in_range(f.bench->ViewAngles(pose, false)) ||
        !in_range(f.bench->ViewAngles(pose, true))) {
      continue;
    }
    out.push_back(pose);
  }
  return out;
}

std::string Line(const char* what, const std::vector<detection::ObjectMatch>& m,
                 const Pose& truth) {
  char text[200];
  if (m.empty()) {
    std::snprintf(text, sizeof text, "%s: none", what);
  } else {
    const PoseDifference d = Difference(truth, m[0].camera_from_object);
    std::snprintf(text, sizeof text, "%s: score %.3f view %d err %.1f mm %.1f deg", what,
                  m[0].score, m[0].view, MmFromM(d.translation_m), DegFromRad(d.rotation_rad));
  }
  return text;
}

// The recall fix: four random placements of the part on the plate (the experiment's pose range
// and bench, 640 x 512). Before it (3 branches per candidate in the view-tree descent, views 6°
// apart at this size, a prior's views chosen by their sampled distance) the whole-image search
// lost the part in 1 of these 8 images and a prior search at the truth (3 mm / 3°) in 3; of 10
// placements, 2 left and 5 right images. Found means within the unrefined match's sampling:
// 10 mm (the mono depth: 2 % of 0.45 m) and 10°.
TEST(ObjectExperimentBench, SearchFindsThePartAtRandomPlacements) {
  const Fixture& f = Get();
  PartBench& bench = *f.bench;
  int k = 0;
  for (const Pose& pose : Placements(f, 4, 7)) {
    bench.SetPartPose(pose);
    bench.Render();
    const FramePair frames = bench.Expose(100 + k);
    const Pose truth = bench.TrueLeftFromPart();
    const Pose truth_right = bench.true_rig().right_from_left() * truth;
    detection::SearchOptions o;
    o.refine = false;
    const auto expect_found = [&](const std::vector<detection::ObjectMatch>& m, const Pose& t,
                                  const char* what) {
      ASSERT_FALSE(m.empty()) << what << ", placement " << k;
      const PoseDifference d = Difference(t, m[0].camera_from_object);
      EXPECT_LT(MmFromM(d.translation_m), 10.0) << what << ", placement " << k;
      EXPECT_LT(DegFromRad(d.rotation_rad), 10.0) << what << ", placement " << k;
    };
    expect_found(
        detection::FindShapeModel(f.left, *f.projector, frames.left, bench.true_rig().left(), o),
        truth, "left, whole image");
    expect_found(
        detection::FindShapeModel(f.right, *f.projector, frames.right, bench.true_rig().right(), o),
        truth_right, "right, whole image");
    o.prior = detection::PosePrior{truth, 0.005, 5.0};
    expect_found(
        detection::FindShapeModel(f.left, *f.projector, frames.left, bench.true_rig().left(), o),
        truth, "left, prior");
    ++k;
  }
  EXPECT_EQ(k, 4);
}

TEST(ObjectExperimentBench, DISABLED_RecallDiagnostic) {
  const Fixture& f = Get();
  PartBench& bench = *f.bench;
  const int count = std::getenv("PLACEMENTS") ? std::atoi(std::getenv("PLACEMENTS")) : 10;
  std::printf("model: %zu views, %zu roots, built in %.1f s\n", f.left.views.size(),
              f.left.roots.size(), f.left.build_seconds);
  int k = 0;
  for (const Pose& pose : Placements(f, count, 7)) {
    bench.SetPartPose(pose);
    bench.Render();
    const FramePair frames = bench.Expose(100 + k);
    const Pose truth = bench.TrueLeftFromPart();
    const Pose truth_right = bench.true_rig().right_from_left() * truth;
    const Eigen::Vector3d vl = bench.ViewAngles(pose, false), vr = bench.ViewAngles(pose, true);
    std::printf("placement %d: lat %.1f lon %.1f d %.3f | right lat %.1f lon %.1f d %.3f\n", k,
                vl[0], vl[1], vl[2], vr[0], vr[1], vr[2]);
    detection::SearchOptions o;
    o.refine = false;
    const auto whole_l =
        detection::FindShapeModel(f.left, *f.projector, frames.left, bench.true_rig().left(), o);
    const auto whole_r =
        detection::FindShapeModel(f.right, *f.projector, frames.right, bench.true_rig().right(), o);
    detection::SearchOptions p = o;
    p.min_score = 0.3;
    p.prior = detection::PosePrior{truth, 0.003, 3.0};
    const auto prior_l =
        detection::FindShapeModel(f.left, *f.projector, frames.left, bench.true_rig().left(), p);
    p.prior = detection::PosePrior{truth_right, 0.003, 3.0};
    const auto prior_r =
        detection::FindShapeModel(f.right, *f.projector, frames.right, bench.true_rig().right(), p);
    std::printf("  %s | %s\n  %s | %s\n", Line("whole L", whole_l, truth).c_str(),
                Line("whole R", whole_r, truth_right).c_str(),
                Line("prior L", prior_l, truth).c_str(),
                Line("prior R", prior_r, truth_right).c_str());
    ++k;
  }
}

void PrintEvidence(const detection::DetectionAttempt& a) {
  for (const detection::CandidateEvidence& e : a.candidates) {
    std::printf(
        "    cand score %.3f at (%.0f,%.0f): supL %.2f rscore %.3f lr %.2f px %.1f deg depth %.3f "
        "supR %.2f%s\n",
        e.score, e.position_px.x(), e.position_px.y(), e.support_left, e.right_score,
        e.left_right_px, e.left_right_deg, e.depth_ratio, e.support_right,
        e.accepted ? " ACCEPTED" : "");
  }
  for (const detection::DetectionFlag& r : a.rejections) {
    std::printf("    rejected: %s %.2f (limit %.2f)\n", r.rule.c_str(), r.value, r.limit);
  }
}

// Held-out evidence for the verification's thresholds (seeds not used by the experiment):
// candidates on part-free clutter scenes and at placements of the part, with all limits open.
TEST(ObjectExperimentBench, DISABLED_VerificationEvidence) {
  const Fixture& f = Get();
  detection::StereoDetectionOptions o;
  o.method = detection::StereoMethod::kSot;
  o.verify.min_support = 0.0;
  o.verify.min_right_support = 0.0;
  o.verify.max_left_right_px = 1e6;
  o.verify.max_left_right_deg = 1e6;
  o.verify.max_depth_ratio = 1e6;
  o.verify.candidates = 5;
  // A lower search threshold than the default gives false candidates on clutter to look at.
  if (const char* m = std::getenv("MIN_SCORE")) o.search.min_score = std::atof(m);
  const int scenes = std::getenv("SCENES") ? std::atoi(std::getenv("SCENES")) : 10;
  const int count = std::getenv("PLACEMENTS") ? std::atoi(std::getenv("PLACEMENTS")) : 10;
  PartBench& bench = *f.bench;
  int k = 0;
  for (const Pose& pose : Placements(f, count, 11)) {
    bench.SetPartPose(pose);
    bench.Render();
    const Pose truth = bench.TrueLeftFromPart();
    const detection::DetectionAttempt a = f.detector->Attempt(bench.Expose(300 + k), o);
    const auto p = f.bench->true_rig().left().Project(truth * f.left.reference_object_m);
    std::printf("placement %d: truth at (%.0f,%.0f) %s\n", k, p->x(), p->y(),
                a.detection ? "detected" : "none");
    if (a.detection) {
      const PoseDifference d = Difference(truth, a.detection->camera_from_object);
      std::printf("    err %.2f mm %.2f deg\n", MmFromM(d.translation_m),
                  DegFromRad(d.rotation_rad));
    }
    PrintEvidence(a);
    ++k;
  }
  sim::Scenario s = f.scenario;
  PartBench clutter(s, PartBenchOptions{});
  clutter.RemovePart();
  for (int i = 0; i < scenes; ++i) {
    clutter.ClearExtraPlanes();
    AddClutter(clutter, MixSeed(77, 4000000u + i));
    clutter.Render();
    const detection::DetectionAttempt a = f.detector->Attempt(clutter.Expose(900 + i), o);
    std::printf("clutter %d: %s\n", i, a.detection ? "DETECTED" : "none");
    PrintEvidence(a);
  }
}

}  // namespace
}  // namespace waymark::experiments
