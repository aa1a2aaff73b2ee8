// SPDX-License-Identifier: GPL-3.0-or-later
// Rendering a stereo pair of the demo cell (sensor size as the argument; 2560 = the thesis's
// full 2560 x 2048 pair, goal <= 1.5 s on a 2-core machine) against the naive baseline: the same
// tracer with a fixed 4 x 4 supersampling of every pixel (no corner sharing, no adaptivity).
// Both include defocus and the noisy 8-bit exposure. Run the binary directly for real figures:
//   build/release/tests/bench/render_bench --benchmark_filter=/2560

#include <benchmark/benchmark.h>

#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace {

using waymark::Pose;
using namespace waymark::sim;

struct DemoCell {
  Scenario scenario;
  Scene scene;
  Pose world_from_left;
  Pose world_from_right;
};

DemoCell MakeCell(int width) {
  DemoCell cell;
  cell.scenario = DefaultScenario();
  if (width != cell.scenario.rig.left.width_px) {
    SetResolution(cell.scenario, width, width * 2048 / 2560);
  }
  cell.scene = BuildScene(cell.scenario);
  cell.world_from_left = cell.scenario.world_from_camera_view;
  cell.world_from_right = cell.world_from_left * cell.scenario.rig.left_from_right;
  return cell;
}

template <bool kAdaptive>
void RenderPair(benchmark::State& state) {
  const DemoCell cell = MakeCell(static_cast<int>(state.range(0)));
  const Scenario& s = cell.scenario;
  const Renderer renderer(cell.scene, s.render);
  const waymark::CameraModel left = s.rig.left.Model();
  const waymark::CameraModel right = s.rig.right.Model();
  RenderStats stats;
  std::uint64_t frame = 0;
  for (auto _ : state) {
    const auto render = [&](const waymark::CameraModel& camera, const CameraOptions& optics,
                            const Pose& pose) {
      RadianceImage image = kAdaptive ? renderer.RenderRadiance(camera, pose, &stats)
                                      : renderer.RenderRadianceFixed(camera, pose, 4);
      image = renderer.ApplyDefocus(std::move(image), optics);
      return ExposeImage(image, s.noise, s.exposure.exposure_us, s.exposure.gain_db,
                         s.exposure.electrons_per_us, ++frame);
    };
    const waymark::Image8 a = render(left, s.rig.left, cell.world_from_left);
    const waymark::Image8 b = render(right, s.rig.right, cell.world_from_right);
    benchmark::DoNotOptimize(a.pixels.data());
    benchmark::DoNotOptimize(b.pixels.data());
  }
  if (kAdaptive && stats.pixels > 0) {
    state.counters["rays_per_pixel"] =
        static_cast<double>(stats.samples) / static_cast<double>(stats.pixels);
    state.counters["refined_pct"] =
        100.0 * static_cast<double>(stats.refined_pixels) / static_cast<double>(stats.pixels);
  }
  state.counters["threads"] = renderer.threads();
}

void BM_RenderStereoPairAdaptive(benchmark::State& state) { RenderPair<true>(state); }
void BM_RenderStereoPairFixed16Baseline(benchmark::State& state) { RenderPair<false>(state); }

BENCHMARK(BM_RenderStereoPairAdaptive)
    ->Arg(320)
    ->Arg(2560)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_RenderStereoPairFixed16Baseline)
    ->Arg(320)
    ->Arg(2560)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
