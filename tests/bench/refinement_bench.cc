// SPDX-License-Identifier: GPL-3.0-or-later
// The precise end of object detection (thesis 4.3.1): subpixel edge images and the pose
// refinement, mono and joint stereo, on the demo part rendered by the simulator (the CAD model
// drawn, sensor noise). The target for a whole stereo detection with refinement is <= 300 ms on
// 2 cores at 2560 x 2048; BM_StereoEdgesAndRefinement is the refinement's share (both edge
// images of the regions the start pose projects to + RefinePoseStereo from a start 1 mm and 1°
// off). Baseline in the same run: OpenCV's
// Canny (pixel edges only, no subpixel positions) on the same image. Run the binary directly for
// real figures:
//   build/default/tests/bench/refinement_bench --benchmark_filter=/2560

#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "engine/detection/pose_refinement.h"
#include "engine/detection/refinement_test_scene.h"

namespace {

using namespace waymark;
using namespace waymark::detection;

const testing::TestScene& Scene(int width) {
  static std::map<int, std::unique_ptr<testing::TestScene>> scenes;
  auto& scene = scenes[width];
  if (!scene) {
    testing::TestSceneOptions o;
    o.width_px = width;
    o.height_px = width * 2048 / 2560;
    o.noise = true;
    scene = std::make_unique<testing::TestScene>(testing::MakeTestScene(o));
  }
  return *scene;
}

const ContourProjector& Projector() {
  static const ContourProjector projector(cad::MakeDemoPart(cad::DemoCadPartOptions()));
  return projector;
}

// 1 mm along a fixed direction and 1° about a fixed axis through the part's origin.
Pose Start(const Pose& truth) {
  const Eigen::Vector3d origin = truth.translation();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d(0.3, 0.8, -0.5).normalized())
                   .toRotationMatrix();
  t.translation() =
      origin - t.linear() * origin + 1e-3 * Eigen::Vector3d(0.6, -0.5, 0.62).normalized();
  return Pose(t * truth.isometry());
}

void Report(benchmark::State& state, const RefinedPose& r, const Pose& truth) {
  const PoseDifference d = Difference(truth, r.camera_from_object);
  state.counters["error_mm"] = d.translation_m * 1e3;
  state.counters["error_deg"] = d.rotation_rad * 180.0 / M_PI;
  state.counters["support"] = r.edge_support;
  state.counters["iterations"] = r.iterations;
  state.counters["converged"] = r.converged ? 1.0 : 0.0;
}

void BM_EdgeImage(benchmark::State& state) {
  const auto& scene = Scene(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const EdgeImage edges(scene.left);
    benchmark::DoNotOptimize(edges.points().data());
  }
}

void BM_OpenCvCanny(benchmark::State& state) {
  const auto& scene = Scene(static_cast<int>(state.range(0)));
  const cv::Mat image(scene.left.height, scene.left.width, CV_8U,
                      const_cast<std::uint8_t*>(scene.left.pixels.data()));
  cv::Mat blurred, edges;
  for (auto _ : state) {
    cv::GaussianBlur(image, blurred, cv::Size(0, 0), 1.0);
    cv::Canny(blurred, edges, 40.0, 96.0);
    benchmark::DoNotOptimize(edges.data);
  }
}

void BM_ContourSamples(benchmark::State& state) {
  const auto& scene = Scene(static_cast<int>(state.range(0)));
  std::size_t n = 0;
  for (auto _ : state) {
    n = Projector().Samples(scene.left_camera, scene.left_from_object, 2.0).size();
    benchmark::DoNotOptimize(n);
  }
  state.counters["samples"] = static_cast<double>(n);
}

void BM_RefinePose(benchmark::State& state) {
  const auto& scene = Scene(static_cast<int>(state.range(0)));
  const EdgeImage edges(scene.left);
  RefinedPose r;
  for (auto _ : state) {
    r = RefinePose(Projector(), scene.left_camera, edges, Start(scene.left_from_object));
    benchmark::DoNotOptimize(r.residual_px);
  }
  Report(state, r, scene.left_from_object);
}

void BM_RefinePoseStereo(benchmark::State& state) {
  const auto& scene = Scene(static_cast<int>(state.range(0)));
  const EdgeImage left(scene.left);
  const EdgeImage right(scene.right);
  RefinedPose r;
  for (auto _ : state) {
    r = RefinePoseStereo(Projector(), scene.rig, left, right, Start(scene.left_from_object));
    benchmark::DoNotOptimize(r.residual_px);
  }
  Report(state, r, scene.left_from_object);
}

void BM_EdgeImageRegion(benchmark::State& state) {
  const auto& scene = Scene(static_cast<int>(state.range(0)));
  const Pose start = Start(scene.left_from_object);
  PixelRegion region;
  for (auto _ : state) {
    region = RefinementRegion(Projector(), scene.left_camera, start);
    const EdgeImage edges(scene.left, region);
    benchmark::DoNotOptimize(edges.points().data());
  }
  state.counters["region_px"] = static_cast<double>(region.width) * region.height;
}

// What a stereo detection spends after the search: the edge images of the regions the start
// pose projects to, and the joint refinement.
void BM_StereoEdgesAndRefinement(benchmark::State& state) {
  const auto& scene = Scene(static_cast<int>(state.range(0)));
  RefinedPose r;
  for (auto _ : state) {
    const Pose start = Start(scene.left_from_object);
    const EdgeImage left(scene.left, RefinementRegion(Projector(), scene.left_camera, start));
    const EdgeImage right(scene.right, RefinementRegion(Projector(), scene.right_camera,
                                                        scene.rig.right_from_left() * start));
    r = RefinePoseStereo(Projector(), scene.rig, left, right, Start(scene.left_from_object));
    benchmark::DoNotOptimize(r.residual_px);
  }
  Report(state, r, scene.left_from_object);
}

}  // namespace

BENCHMARK(BM_EdgeImage)->Arg(640)->Arg(2560)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EdgeImageRegion)->Arg(640)->Arg(2560)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OpenCvCanny)->Arg(640)->Arg(2560)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ContourSamples)->Arg(640)->Arg(2560)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RefinePose)->Arg(640)->Arg(2560)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RefinePoseStereo)->Arg(640)->Arg(2560)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StereoEdgesAndRefinement)
    ->Arg(640)
    ->Arg(2560)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();
