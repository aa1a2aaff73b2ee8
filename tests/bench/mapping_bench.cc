// SPDX-License-Identifier: GPL-3.0-or-later
// The object pose from a marker map given the marker detections (issue 14 target: <= 1 ms):
// LocateObject (Eq. 53 as an information-weighted SE(3) mean with the consistency check) on
// 2, 4 and 8 FPM markers of a map built from synthetic views (engine/mapping's test scene),
// against the baseline of the thesis's plain Eq. 53 (an unweighted SE(3) mean of the markers'
// object poses, no uncertainty, no check). CheckMap over 5 grabs of 4 markers is timed too.

#include <benchmark/benchmark.h>

#include "engine/geometry/pose_stats.h"
#include "engine/mapping/map_build.h"
#include "engine/mapping/map_use.h"
#include "engine/mapping/mapping_test_util.h"

namespace {

using waymark::mapping::testing::ObjectNoise;
using waymark::mapping::testing::SyntheticScene;

struct Fixture {
  explicit Fixture(int markers) : scene(Ids(markers), 3) {
    const auto result = waymark::mapping::BuildMap(scene.M2oInput(10, 5, ObjectNoise{}));
    if (!result.IsUsable()) throw std::runtime_error(result.message);
    map = result.map;
    const waymark::Pose view = SyntheticScene::ViewPose(2, 9);
    for (int k = 0; k < 64; ++k) sightings.push_back(scene.SeeMarkers(view).markers);
    for (int k = 0; k < 5; ++k) grabs.push_back(scene.SeeMarkers(view));
  }
  static std::vector<int> Ids(int n) {
    std::vector<int> ids;
    for (int i = 0; i < n; ++i) ids.push_back(5 + i);
    return ids;
  }
  SyntheticScene scene;
  waymark::mapping::MarkerMap map;
  std::vector<std::vector<waymark::markers::MarkerPose3d>> sightings;
  std::vector<waymark::markers::StereoDetections> grabs;
};

void BM_LocateObject(benchmark::State& state) {
  const Fixture f(static_cast<int>(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) {
    const auto r = waymark::mapping::LocateObject(f.map, f.scene.rig(), f.sightings[i++ & 63]);
    if (!r.located()) state.SkipWithError(r.message.c_str());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_LocateObject)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMicrosecond);

void BM_PlainEq53Baseline(benchmark::State& state) {
  const Fixture f(static_cast<int>(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) {
    std::vector<waymark::Pose> poses;
    for (const auto& m : f.sightings[i++ & 63]) {
      const auto* relation = f.map.Find({m.type, m.id});
      poses.push_back(m.camera_from_marker * relation->marker_from_object);
    }
    benchmark::DoNotOptimize(waymark::MeanPose(poses));
  }
}
BENCHMARK(BM_PlainEq53Baseline)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMicrosecond);

void BM_CheckMap(benchmark::State& state) {
  const Fixture f(4);
  for (auto _ : state) {
    benchmark::DoNotOptimize(waymark::mapping::CheckMap(f.map, f.scene.rig(), f.grabs));
  }
}
BENCHMARK(BM_CheckMap)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
