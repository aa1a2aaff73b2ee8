// SPDX-License-Identifier: GPL-3.0-or-later
// FindShapeModel (SBM search, thesis 4.3.1) at the full 2560 x 2048 sensor on the rendered demo
// cell, with the demo part's pose range (DemoPartPoseRange: 0.42–0.50 m, latitude 60–90°, any
// longitude and roll): the whole image, and with a prior (the true pose off by 3 mm / 2°,
// range 10 mm / 10°) as the map and the servo loop give. Unrefined search (the refinement has
// its own cost). Targets on 2 cores: whole image <= 1.5 s, with a prior <= 150 ms.
// Measured 2026-12-17 (2-core VM, load average 12–20 from other builds, so wall times are
// inflated; CPU is the benchmark thread's, the search runs on 2 threads): model 4685 views,
// 64 roots, built in 302 s; whole image 20.3 s wall / 3.4 s CPU (target 1.5 s: NOT met), with a
// prior 140 ms wall / 44 ms CPU (target 150 ms); both find the part, unrefined error 2.6 mm, 2.0°.
// The model is cached in $WAYMARK_MODEL_CACHE (default /tmp/waymark-bench-models) so it is
// built once. Run by hand:
//   build/release/tests/bench/shape_search_bench
// The smoke test (ctest -L bench) runs it at 640 x 512.

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <cstring>
#include <memory>

#include "engine/cad/mesh.h"
#include "engine/detection/shape_search.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace {

using namespace waymark;
using namespace waymark::detection;

int g_width = 2560;

struct Fixture {
  cad::Mesh mesh;
  std::unique_ptr<ContourProjector> projector;
  ShapeModel model;
  CameraModel camera;
  Image8 image;
  Pose truth;
};

const Fixture& Get() {
  static const std::unique_ptr<Fixture> fixture = [] {
    auto f = std::make_unique<Fixture>();
    sim::Scenario s = sim::DefaultScenario();
    if (g_width != 2560) sim::SetResolution(s, g_width, g_width * 2048 / 2560);
    f->mesh = cad::MakeDemoPart(cad::DemoCadPartOptions());
    f->projector = std::make_unique<ContourProjector>(f->mesh);
    f->camera = s.rig.left.Model();
    const CameraModel model_camera(f->camera.width(), f->camera.height(), f->camera.intrinsics());
    ShapeModelOptions o;
    o.range = DemoPartPoseRange();
    const char* cache = std::getenv("WAYMARK_MODEL_CACHE");
    f->model = LoadOrCreateShapeModel(cache ? cache : "/tmp/waymark-bench-models", f->mesh,
                                      "demo-cad-bench", model_camera, o);
    const sim::Scene scene = sim::BuildScene(s);
    const sim::Renderer renderer(scene, s.render);
    f->image = sim::ExposeImage(
        renderer.RenderOptics(f->camera, s.rig.left, s.world_from_camera_view), s.noise,
        s.exposure.exposure_us, s.exposure.gain_db, s.exposure.electrons_per_us, s.seed);
    f->truth = s.world_from_camera_view.inverse() * s.workstation.parts.at(0).world_from_object;
    return f;
  }();
  return *fixture;
}

void Report(benchmark::State& state, const Fixture& f, const std::vector<ObjectMatch>& m) {
  state.counters["found"] = static_cast<double>(m.size());
  state.counters["views"] = static_cast<double>(f.model.views.size());
  state.counters["roots"] = static_cast<double>(f.model.roots.size());
  if (!f.model.roots.empty()) {
    const auto& levels = f.model.views[f.model.roots[0]].levels;
    int top = 0;
    for (int l = 0; l < static_cast<int>(levels.size()); ++l) {
      if (!levels[l].empty()) top = l;
    }
    state.counters["top_level"] = top;
    state.counters["root0_top_points"] = static_cast<double>(levels[top].size());
  }
  state.counters["model_build_s"] = f.model.build_seconds;
  if (!m.empty()) {
    const PoseDifference d = Difference(f.truth, m[0].camera_from_object);
    state.counters["score"] = m[0].score;
    state.counters["err_mm"] = d.translation_m * 1e3;
    state.counters["err_deg"] = d.rotation_rad * 180.0 / 3.14159265358979;
  }
}

void WholeImage(benchmark::State& state) {
  const Fixture& f = Get();
  SearchOptions o;
  o.refine = false;
  std::vector<ObjectMatch> m;
  for (auto _ : state) {
    m = FindShapeModel(f.model, *f.projector, f.image, f.camera, o);
    benchmark::DoNotOptimize(m.data());
  }
  Report(state, f, m);
}

void WithPrior(benchmark::State& state) {
  const Fixture& f = Get();
  SearchOptions o;
  o.refine = false;
  Vector6d off;
  off << 2.0, -2.0, 1.0, 1.0, -1.0, 1.0;
  o.prior = PosePrior{f.truth * Pose::FromXyzMmEulerDeg(off), 0.010, 10.0};
  std::vector<ObjectMatch> m;
  for (auto _ : state) {
    m = FindShapeModel(f.model, *f.projector, f.image, f.camera, o);
    benchmark::DoNotOptimize(m.data());
  }
  Report(state, f, m);
}

BENCHMARK(WholeImage)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(WithPrior)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  // --width N: sensor columns (rows follow the 2560 x 2048 aspect); default the full sensor.
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--width") == 0) g_width = std::atoi(argv[i + 1]);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
