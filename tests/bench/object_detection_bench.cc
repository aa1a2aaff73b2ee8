// SPDX-License-Identifier: GPL-3.0-or-later
// Speed of the object detection (issue 13 targets on 2 cores, 2560 x 2048: a stereo detection
// with refinement <= 300 ms, a whole-image search <= 1.5 s, a search with a prior <= 150 ms,
// model creation <= 60 s) against OpenCV's LINE-2D (cv::linemod, tests/experiments/
// line2d_baseline.h) on the same image, in the same run. The demo part lies on the measurement
// plate of the object-accuracy experiment (PartBench), rendered once per width; only detection is
// timed:
//   Detect/<method>/<width>:      ObjectDetector::Detect on the stereo pair (whole image);
//   DetectPrior/<method>/<width>: the same with a prior (the true pose, ±10 mm, ±5°);
//   Line2d/<width>:              LINE-2D on the left image (templates over the same pose range).
// The shape models and LINE-2D templates are built with the true rig (speed only); their build
// times are printed once. Counter "found" is 1 when a pose came back, "error_mm" its true
// error. At the end the ratio LINE-2D / ours is printed per method. Run the binary directly:
//   build/default/tests/bench/object_detection_bench --benchmark_filter=/2560

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "engine/cad/cad_model.h"
#include "engine/core/units.h"
#include "engine/detection/stereo_detection.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/line2d_baseline.h"
#include "tests/experiments/object_accuracy_experiment.h"

namespace {

using namespace waymark;
using namespace waymark::experiments;
using detection::StereoMethod;

struct Prepared {
  std::unique_ptr<PartBench> bench;
  FramePair frames;
  Pose truth;
  std::unique_ptr<detection::ObjectDetector> detector;
  std::unique_ptr<Line2dDetector> line2d;
};

std::map<std::string, double> g_mean_seconds;  // benchmark name -> mean seconds per detection

Prepared& Prepare(int width) {
  static std::map<int, std::unique_ptr<Prepared>> cache;
  auto& slot = cache[width];
  if (!slot) {
    slot = std::make_unique<Prepared>();
    sim::Scenario scenario = sim::DefaultScenario();
    if (width != scenario.rig.left.width_px) sim::SetResolution(scenario, width, width * 4 / 5);
    slot->bench = std::make_unique<PartBench>(scenario, PartBenchOptions{});
    const double yaw =
        RadFromDeg(slot->bench->ViewAngles(slot->bench->WorldFromPart(0, 0, 0), false)[1]);
    slot->bench->SetPartPose(slot->bench->WorldFromPart(0.01, -0.005, yaw + 0.2));
    slot->bench->Render();
    slot->frames = slot->bench->Expose(1);
    slot->truth = slot->bench->TrueLeftFromPart();
    const cad::CadModel model = cad::ModelFromMesh(slot->bench->cad_mesh(), "demo_part");
    const StereoRig& rig = slot->bench->true_rig();
    detection::ShapeModelOptions options;
    options.range = ObjectAccuracyOptions{}.pose_range;
    const auto start = std::chrono::steady_clock::now();
    auto left = detection::CreateShapeModel(model.mesh, model.fingerprint, rig.left(), options);
    auto right = detection::CreateShapeModel(model.mesh, model.fingerprint, rig.right(), options);
    const double model_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("width %d: shape models (both cameras) %.2f s, %zu + %zu views\n", width, model_s,
                left.views.size(), right.views.size());
    slot->detector =
        std::make_unique<detection::ObjectDetector>(model, std::move(left), std::move(right), rig);
    slot->line2d = std::make_unique<Line2dDetector>(slot->bench->cad_mesh(), rig.left(),
                                                    options.range, scenario);
    std::printf("width %d: LINE-2D %d templates in %.2f s\n", width, slot->line2d->templates(),
                slot->line2d->training_seconds());
  }
  return *slot;
}

// Keyed "<what>/<width>" (this Google Benchmark has no State::name()).
void Record(benchmark::State& state, const std::string& what, double total_s) {
  if (state.iterations() > 0) {
    g_mean_seconds[what + "/" + std::to_string(state.range(0))] =
        total_s / static_cast<double>(state.iterations());
  }
}

void Detect(benchmark::State& state, StereoMethod method, bool prior) {
  const std::string what =
      std::string("Detect ") + detection::ToString(method) + (prior ? " with prior" : "");
  Prepared& p = Prepare(static_cast<int>(state.range(0)));
  detection::StereoDetectionOptions options;
  options.method = method;
  if (prior) options.prior = detection::PosePrior{p.truth, 0.01, 5.0};
  std::optional<detection::StereoObjectDetection> found;
  double total = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    found = p.detector->Detect(p.frames, options);
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    benchmark::DoNotOptimize(found);
  }
  Record(state, what, total);
  state.counters["found"] = found ? 1.0 : 0.0;
  if (found) {
    state.counters["error_mm"] =
        MmFromM(Difference(p.truth, found->camera_from_object).translation_m);
  }
}

void Line2d(benchmark::State& state) {
  Prepared& p = Prepare(static_cast<int>(state.range(0)));
  std::optional<Line2dMatch> found;
  double total = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    found = p.line2d->Detect(p.frames.left);
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    benchmark::DoNotOptimize(found);
  }
  Record(state, "LINE-2D", total);
  state.counters["found"] = found ? 1.0 : 0.0;
  if (found) {
    state.counters["error_mm"] =
        MmFromM(Difference(p.truth, found->camera_from_object).translation_m);
  }
}

void Sizes(benchmark::internal::Benchmark* b) {
  b->Arg(640)->Arg(2560)->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK_CAPTURE(Detect, sbm, StereoMethod::kSbm, false)->Apply(Sizes);
BENCHMARK_CAPTURE(Detect, sbm_sot, StereoMethod::kSot, false)->Apply(Sizes);
BENCHMARK_CAPTURE(Detect, sbm_ect, StereoMethod::kEct, false)->Apply(Sizes);
BENCHMARK_CAPTURE(Detect, joint, StereoMethod::kJoint, false)->Apply(Sizes);
BENCHMARK_CAPTURE(Detect, joint_prior, StereoMethod::kJoint, true)->Apply(Sizes);
BENCHMARK(Line2d)->Apply(Sizes);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  // LINE-2D time / ours per width (> 1: ours is faster).
  for (const int width : {640, 2560}) {
    const std::string suffix = "/" + std::to_string(width);
    const auto line = g_mean_seconds.find("LINE-2D" + suffix);
    if (line == g_mean_seconds.end()) continue;
    for (const auto& [name, seconds] : g_mean_seconds) {
      if (name.rfind("Detect", 0) != 0 || name.size() < suffix.size() ||
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
        continue;
      }
      std::printf("ratio LINE-2D / %s: %.2f (%.1f ms vs %.1f ms)\n", name.c_str(),
                  line->second / seconds, 1e3 * line->second, 1e3 * seconds);
    }
  }
  return 0;
}
