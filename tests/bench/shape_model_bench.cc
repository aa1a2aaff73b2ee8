// SPDX-License-Identifier: GPL-3.0-or-later
// SBM model creation (thesis 4.3.1) for the demo part over the demo workstation's pose range
// (DemoPartPoseRange: 0.42–0.50 m, within 30° of +z, any roll), timed, with the model's size:
// views per hierarchy level, points per view and level, file size and load time. A timing
// program rather than a Google Benchmark: one model build is the unit of work.
//
//   shape_model_bench [--width 2560 --height 2048 --focal 2500] [--step 8] [--levels 4]
//
// The defaults are the demo camera (12.5 mm lens, 5 µm pixels); the target is <= 60 s on 2
// cores. The ctest smoke run uses a quarter-size camera. Exit status 1 when the build fails.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>
#include <thread>

#include "engine/cad/mesh.h"
#include "engine/detection/shape_model.h"

namespace {
using namespace waymark;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

}  // namespace

int main(int argc, char** argv) {
  int width = 2560, height = 2048, levels = 4;
  double focal = 2500.0, step = -1.0, distance_step = -1.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    const char* value = argv[i + 1];
    if (flag == "--width")
      width = std::atoi(value);
    else if (flag == "--height")
      height = std::atoi(value);
    else if (flag == "--focal")
      focal = std::atof(value);
    else if (flag == "--step")
      step = std::atof(value);
    else if (flag == "--distance-step")
      distance_step = std::atof(value);
    else if (flag == "--levels")
      levels = std::atoi(value);
    else {
      std::fprintf(stderr, "unknown option %s\n", flag.c_str());
      return 2;
    }
  }
  const CameraModel camera(width, height,
                           Intrinsics{focal, focal, 0.5 * (width - 1), 0.5 * (height - 1), 0.0});
  const cad::Mesh part = cad::MakeDemoPart(cad::DemoCadPartOptions());
  detection::ShapeModelOptions options;
  options.range = detection::DemoPartPoseRange();
  options.pyramid_levels = levels;
  if (step > 0) options.view_step_px = step;
  if (distance_step > 0) options.distance_step_px = distance_step;
  try {
    const std::clock_t cpu_start = std::clock();
    const auto start = Clock::now();
    const detection::ShapeModel model =
        detection::CreateShapeModel(part, "demo-cad", camera, options);
    const double build_s = Seconds(start);
    const double cpu_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    std::printf(
        "camera %d x %d, f %.0f px; demo part, pose range lon -180..180, lat 60..90, "
        "0.42..0.50 m; view_step %.1f px, distance_step %.1f px, %d levels\n",
        width, height, focal, options.view_step_px, options.distance_step_px, levels);
    // The wall time depends on what else runs; the CPU time over the thread count is the wall
    // time on otherwise idle cores.
    std::printf("build: %.2f s wall, %.2f s CPU (%u threads; %.1f s on idle cores)\n", build_s,
                cpu_s, std::thread::hardware_concurrency(),
                cpu_s / std::max(1u, std::thread::hardware_concurrency()));
    int top = 0;
    for (const auto& v : model.views) top = std::max(top, v.hierarchy_level);
    for (int h = 0; h <= top; ++h) {
      int count = 0;
      for (const auto& v : model.views) count += v.hierarchy_level == h ? 1 : 0;
      std::printf("hierarchy level %d: %d views\n", h, count);
    }
    std::printf("roots: %zu\n", model.roots.size());
    for (int l = 0; l < levels; ++l) {
      double sum = 0.0;
      int n = 0;
      std::size_t lo = 1u << 30, hi = 0;
      for (const auto& v : model.views) {
        if (v.hierarchy_level != 0 || v.levels[l].empty()) continue;
        sum += v.levels[l].size();
        lo = std::min(lo, v.levels[l].size());
        hi = std::max(hi, v.levels[l].size());
        ++n;
      }
      if (n > 0)
        std::printf("pyramid level %d: %.0f points per leaf view (min %zu, max %zu)\n", l, sum / n,
                    lo, hi);
    }
    std::printf("points in total: %zu\n", model.PointCount());
    const auto path = std::filesystem::temp_directory_path() /
                      ("shape_model_bench_" + std::to_string(::getpid()) + ".wsm");
    const auto save_start = Clock::now();
    detection::SaveShapeModel(model, path);
    const double save_s = Seconds(save_start);
    const auto load_start = Clock::now();
    const detection::ShapeModel loaded = detection::LoadShapeModel(path);
    const double load_s = Seconds(load_start);
    std::printf("file: %.1f MB, save %.2f s, load %.2f s\n", std::filesystem::file_size(path) / 1e6,
                save_s, load_s);
    std::filesystem::remove(path);
    if (loaded.views.size() != model.views.size()) return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "shape model build failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
