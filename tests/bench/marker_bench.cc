// SPDX-License-Identifier: GPL-3.0-or-later
// Speed of the marker detectors (issue 5 target: four FPMs in a 2560 x 2048 stereo pair in
// <= 40 ms on this machine; thesis 0.7 s), against the AprilTag 3 and OpenCV ArUco baselines in
// the same run. For each available type the thesis's measurement plate (four markers at 170 mm)
// is rendered once, centred 450 mm below the pair; only detection is timed:
//   DetectPair/<type>/<width>: MarkerDetector::Detect on the left and the right raw image;
//   StereoPose/<type>/<width>: DetectStereo (both detections + matching, triangulation, fit).
// Counter "markers" is the number of plate markers found (4 expected). Run the binary directly
// for real figures:
//   build/default/tests/bench/marker_bench --benchmark_filter=/2560

#include <benchmark/benchmark.h>

#include <algorithm>
#include <map>
#include <memory>
#include <string>

#include "engine/markers/stereo_pose.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/marker_kits.h"
#include "tests/experiments/marker_plate.h"

namespace {

using namespace waymark;
using namespace waymark::experiments;

// Set when a benchmark found fewer than the four plate markers: the run then exits with 1, so the
// ctest smoke run fails when a detector stops finding its markers.
bool g_missed_markers = false;

// The timing stays valid (it is the time to look at the whole pair), so it is reported anyway.
void CheckFound(benchmark::State& state, std::size_t found) {
  state.counters["markers"] = static_cast<double>(found);
  if (found < 4) {
    g_missed_markers = true;
    state.SetLabel("found " + std::to_string(found) + " of 4 plate markers");
  }
}

struct Prepared {
  MarkerKit kit;
  std::unique_ptr<PlateBench> bench;
  FramePair frames;
};

// Rendered once per (type, width); kept for every benchmark of that pair.
Prepared& Prepare(markers::MarkerType type, int width) {
  static std::map<std::pair<int, int>, std::unique_ptr<Prepared>> cache;
  auto& slot = cache[{static_cast<int>(type), width}];
  if (!slot) {
    slot = std::make_unique<Prepared>();
    slot->kit = *MakeMarkerKit(type, width);
    sim::Scenario scenario = sim::DefaultScenario();
    if (width != scenario.rig.left.width_px)
      sim::SetResolution(scenario, width, width * 2048 / 2560);
    const MarkerPlate plate = MakeMarkerPlate(slot->kit, MarkerPlateOptions{}, 7);
    slot->bench = std::make_unique<PlateBench>(scenario, plate, 0.45);
    slot->bench->SetPlatePose(slot->bench->WorldFromPlate(0.0, 0.0, 0.1));
    slot->bench->Render();
    slot->frames = slot->bench->Expose(1);
  }
  return *slot;
}

void DetectPair(benchmark::State& state, markers::MarkerType type, int width) {
  Prepared& p = Prepare(type, width);
  const auto& rig = p.bench->rig();
  std::size_t found = 0;
  for (auto _ : state) {
    const auto left = p.kit.detector->Detect(p.frames.left, rig.left());
    const auto right = p.kit.detector->Detect(p.frames.right, rig.right());
    found = std::min(left.markers.size(), right.markers.size());
    benchmark::DoNotOptimize(found);
  }
  CheckFound(state, found);
}

void StereoPose(benchmark::State& state, markers::MarkerType type, int width) {
  Prepared& p = Prepare(type, width);
  std::size_t found = 0;
  for (auto _ : state) {
    const auto result = markers::DetectStereo(*p.kit.detector, p.frames, p.bench->rig());
    found = result.markers.size();
    benchmark::DoNotOptimize(found);
  }
  CheckFound(state, found);
}

}  // namespace

int main(int argc, char** argv) {
  for (const auto type : AvailableMarkerTypes()) {
    if (type == markers::MarkerType::kArtmMono) continue;  // monocular: no stereo pair to time
    const std::string name(markers::MarkerTypeName(type));
    for (const int width : {1280, 2560}) {
      benchmark::RegisterBenchmark(("DetectPair/" + name + "/" + std::to_string(width)).c_str(),
                                   DetectPair, type, width)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
      benchmark::RegisterBenchmark(("StereoPose/" + name + "/" + std::to_string(width)).c_str(),
                                   StereoPose, type, width)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return g_missed_markers ? 1 : 0;
}
