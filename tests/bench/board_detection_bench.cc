// SPDX-License-Identifier: GPL-3.0-or-later
// Chessboard detection: ours (DetectChessboard: the classic detector first, the SB one where it
// fails, cornerSubPix, orientation) against OpenCV's classic pipeline (findChessboardCorners +
// cornerSubPix), and against our former pipeline (findChessboardCornersSB + cornerSubPix), timed
// in the same run on the same simulator-rendered VGA images (640 x 480, 9 x 6 squares of 20 mm,
// 0.35-0.5 m away, tilted up to 35° about each of two axes and turned any way, the whole board in
// the image, sensor noise and defocus: the views of a calibration capture), each scored
// against the ground truth: the renderer's as-built corners projected through the true camera.
//
//   board_detection_bench [--views=30] [--benchmark_min_time=2]
//   BOARD_BENCH_DUMP=DIR board_detection_bench ...   also writes the views to DIR/view_N.pgm
//
// Per benchmark: the time of one iteration (every view once), the corner RMS and largest error
// against the truth (px) over all views, the views found; at the end the ms per image. At the end
// the ratio of each of ours to OpenCV's time. The ctest smoke run uses 6 views and a short minimum
// time. Exit status 1 when ours finds fewer views than OpenCV's classic pipeline.
//
// Fairness notes. OpenCV's classic call uses the flags of its calibration sample
// (ADAPTIVE_THRESH | NORMALIZE_IMAGE | FAST_CHECK) and cornerSubPix with a half window of 4 px, the
// largest our refinement uses (the sample's 11 px reaches the neighbouring corners on these
// ~25 px squares and would only spoil its accuracy). OpenCV's corners are given their board ids
// by the nearest true projection (a discrete labelling by the harness, after the timed call).

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "engine/calibration/board_detection.h"
#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"
#include "engine/pattern/boards.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace {

using namespace waymark;
using namespace waymark::calibration;

int g_views = 30;
std::map<std::string, int> g_found;  // views found, per benchmark

struct View {
  Image8 image;
  std::vector<Eigen::Vector2d> truth;  // per corner id, px
};

sim::CameraOptions VgaCamera() {
  sim::CameraOptions optics;
  optics.width_px = 640;
  optics.height_px = 480;
  optics.pixel_size_um = 20.0;  // fx = 625 px with the 12.5 mm lens
  optics.distortion = Distortion{-0.12, 0.09, -0.01, 2e-4, -1e-4};
  return optics;
}

const ChessboardPlate& Plate() {
  static const ChessboardPlate plate;  // 9 x 6 squares of 20 mm
  return plate;
}

// The views, rendered once (seeded: the same images in every run).
const std::vector<View>& Views() {
  static const std::vector<View> views = [] {
    int attempts = 0;
    const pattern::PlanarPattern board = pattern::MakeChessboard(pattern::ChessboardOptions{}, 1);
    sim::Scene scene;
    scene.planes.push_back({"board", Pose::Identity(), board});
    scene.planes.push_back({"table",
                            Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.002)),
                            pattern::MakeUniformPlane("table", 1500, 1500, 0.35)});
    scene.lights.push_back(sim::LightOptions{});
    const sim::CameraOptions optics = VgaCamera();
    const CameraModel camera = optics.Model();
    sim::RenderOptions render;
    render.defocus = true;
    const sim::Renderer renderer(scene, render);
    sim::NoiseOptions sensor;
    Random rng(12);
    std::vector<View> out;
    while (static_cast<int>(out.size()) < g_views) {
      if (++attempts > 1000 * g_views) {
        std::fprintf(stderr, "no pose shows the whole board; the view generator is broken\n");
        std::exit(1);
      }
      const double distance = rng.Uniform(0.35, 0.5);
      const Eigen::Matrix3d plate_from_camera_r =
          RotationFromEuler({RadFromDeg(rng.Uniform(-35.0, 35.0)),
                             RadFromDeg(rng.Uniform(-35.0, 35.0)),
                             RadFromDeg(rng.Uniform(0.0, 360.0))}) *
          Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
      // The board centre in the camera frame, the camera looking along its z axis.
      const Eigen::Vector3d plate_in_camera(rng.Uniform(-0.3, 0.3) * distance,
                                            rng.Uniform(-0.2, 0.2) * distance, distance);
      const Pose world_from_camera(plate_from_camera_r, plate_from_camera_r * -plate_in_camera);
      const Pose camera_from_plate = world_from_camera.inverse();
      View view;
      bool inside = true;
      for (int r = 0; r + 1 < Plate().squares_y; ++r) {
        for (int c = 0; c + 1 < Plate().squares_x; ++c) {
          const auto f =
              board.FindFeaturePoint("corner_" + std::to_string(r) + "_" + std::to_string(c));
          const auto p =
              camera.Project(camera_from_plate * Eigen::Vector3d(f->truth.x(), f->truth.y(), 0));
          inside = inside && p && p->x() > 30 && p->y() > 30 && p->x() < optics.width_px - 30 &&
                   p->y() < optics.height_px - 30;
          view.truth.push_back(p ? *p : Eigen::Vector2d::Zero());
        }
      }
      // The board's outline (squares and light margin) in the image too.
      const pattern::ChessboardOptions o;
      const double hx = MFromMm(0.5 * o.squares_x * o.square_mm + o.margin_mm);
      const double hy = MFromMm(0.5 * o.squares_y * o.square_mm + o.margin_mm);
      for (const Eigen::Vector3d& q : {Eigen::Vector3d(-hx, -hy, 0), Eigen::Vector3d(hx, -hy, 0),
                                       Eigen::Vector3d(hx, hy, 0), Eigen::Vector3d(-hx, hy, 0)}) {
        const auto p = camera.Project(camera_from_plate * q);
        inside = inside && p && p->x() > 5 && p->y() > 5 && p->x() < optics.width_px - 5 &&
                 p->y() < optics.height_px - 5;
      }
      if (!inside) continue;  // the whole board with its margin in the image
      const sim::RadianceImage radiance = renderer.RenderOptics(camera, optics, world_from_camera);
      view.image = sim::ExposeImage(radiance, sensor, 5000.0, 0.0, 1.5, 100 + out.size());
      if (std::getenv("BOARD_BENCH_DUMP") != nullptr) {
        const std::string file = std::string(std::getenv("BOARD_BENCH_DUMP")) + "/view_" +
                                 std::to_string(out.size()) + ".pgm";
        if (FILE* f = std::fopen(file.c_str(), "wb")) {
          std::fprintf(f, "P5 %d %d 255\n", view.image.width, view.image.height);
          std::fwrite(view.image.pixels.data(), 1, view.image.pixels.size(), f);
          std::fclose(f);
        }
      }
      out.push_back(std::move(view));
    }
    return out;
  }();
  return views;
}

cv::Mat Wrap(const Image8& image) {
  return cv::Mat(image.height, image.width, CV_8UC1,
                 const_cast<std::uint8_t*>(image.pixels.data()));
}

// Corners of one view, by id (empty: not found).
using Detector = std::vector<Eigen::Vector2d> (*)(const View&);

std::vector<Eigen::Vector2d> Ours(const View& view, const BoardDetectionOptions& options) {
  const BoardDetection d = DetectChessboard(view.image, Plate(), options);
  if (!d.found || d.observation.point_ids.size() != view.truth.size()) return {};
  std::vector<Eigen::Vector2d> by_id(view.truth.size());
  for (std::size_t i = 0; i < d.observation.point_ids.size(); ++i) {
    by_id[static_cast<std::size_t>(d.observation.point_ids[i])] = d.observation.pixels[i];
  }
  return by_id;
}

std::vector<Eigen::Vector2d> OursDefault(const View& view) { return Ours(view, {}); }

std::vector<Eigen::Vector2d> OursSbOnly(const View& view) {
  BoardDetectionOptions sb;
  sb.classic_first = false;
  return Ours(view, sb);
}

std::vector<cv::Point2f> OpenCvClassic(const View& view) {
  const cv::Mat grey = Wrap(view.image);
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(Plate().squares_x - 1, Plate().squares_y - 1);
  if (!cv::findChessboardCorners(
          grey, pattern, corners,
          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK)) {
    return {};
  }
  cv::cornerSubPix(grey, corners, cv::Size(4, 4), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-3));
  return corners;
}

// OpenCV's corners by the id of the nearest true corner (harness labelling).
std::vector<Eigen::Vector2d> OpenCvLabelled(const View& view) {
  const std::vector<cv::Point2f> corners = OpenCvClassic(view);
  if (corners.size() != view.truth.size()) return {};
  std::vector<Eigen::Vector2d> by_id(view.truth.size());
  std::vector<bool> taken(view.truth.size(), false);
  for (const cv::Point2f& c : corners) {
    std::size_t best = 0;
    for (std::size_t id = 1; id < view.truth.size(); ++id) {
      if ((view.truth[id] - Eigen::Vector2d(c.x, c.y)).squaredNorm() <
          (view.truth[best] - Eigen::Vector2d(c.x, c.y)).squaredNorm()) {
        best = id;
      }
    }
    if (taken[best]) return {};
    taken[best] = true;
    by_id[best] = Eigen::Vector2d(c.x, c.y);
  }
  return by_id;
}

// Accuracy over all views (untimed): RMS and largest corner error, views found.
void Score(benchmark::State& state, const std::string& name, Detector detect) {
  double sum2 = 0.0;
  double max = 0.0;
  int corners = 0;
  int found = 0;
  for (const View& view : Views()) {
    const std::vector<Eigen::Vector2d> c = detect(view);
    if (c.empty()) {
      std::fprintf(stderr, "%s: view %d not found\n", name.c_str(),
                   static_cast<int>(&view - Views().data()));
      continue;
    }
    ++found;
    for (std::size_t id = 0; id < c.size(); ++id) {
      const double e = (c[id] - view.truth[id]).norm();
      sum2 += e * e;
      max = std::max(max, e);
      ++corners;
    }
  }
  state.counters["rms_px"] = corners > 0 ? std::sqrt(sum2 / corners) : -1.0;
  state.counters["max_px"] = max;
  state.counters["found"] = found;
  state.counters["views"] = static_cast<double>(Views().size());
  g_found[name] = found;
}

void BM_OursClassicFirst(benchmark::State& state) {
  const auto& views = Views();
  for (auto _ : state) {
    for (const View& v : views) benchmark::DoNotOptimize(DetectChessboard(v.image, Plate()));
  }
  Score(state, "ours", OursDefault);
}

void BM_OursSbOnlyBefore(benchmark::State& state) {
  const auto& views = Views();
  BoardDetectionOptions sb;
  sb.classic_first = false;
  for (auto _ : state) {
    for (const View& v : views) benchmark::DoNotOptimize(DetectChessboard(v.image, Plate(), sb));
  }
  Score(state, "ours_sb", OursSbOnly);
}

void BM_OpenCvClassicSubPix(benchmark::State& state) {
  const auto& views = Views();
  for (auto _ : state) {
    for (const View& v : views) benchmark::DoNotOptimize(OpenCvClassic(v));
  }
  Score(state, "opencv", OpenCvLabelled);
}

BENCHMARK(BM_OpenCvClassicSubPix)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OursClassicFirst)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OursSbOnlyBefore)->Unit(benchmark::kMillisecond)->UseRealTime();

// The console report, then the time ratios to OpenCV's pipeline.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.run_type == Run::RT_Iteration && !run.error_occurred) {
        const double n = static_cast<double>(Views().size());
        ms_[run.benchmark_name()] = {run.GetAdjustedRealTime() / n, run.GetAdjustedCPUTime() / n};
      }
    }
  }
  void PrintRatios() const {
    const auto opencv = ms_.find("BM_OpenCvClassicSubPix/real_time");
    if (opencv == ms_.end() || opencv->second.first <= 0.0 || opencv->second.second <= 0.0) return;
    std::printf(
        "\nper %dx%d image, ratio to OpenCV's findChessboardCorners + cornerSubPix (real, CPU):\n",
        VgaCamera().width_px, VgaCamera().height_px);
    for (const auto& [name, ms] : ms_) {
      std::printf("  %-36s %8.2f ms  x%.2f   CPU %8.2f ms  x%.2f\n", name.c_str(), ms.first,
                  ms.first / opencv->second.first, ms.second, ms.second / opencv->second.second);
    }
  }

 private:
  std::map<std::string, std::pair<double, double>> ms_;  // real, CPU ms per image
};

}  // namespace

int main(int argc, char** argv) {
  // Our own flag (--views=N) out of the way of Google Benchmark's.
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--views=", 0) == 0) {
      g_views = std::max(1, std::atoi(a.c_str() + 8));
    } else {
      args.push_back(argv[i]);
    }
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.PrintRatios();
  benchmark::Shutdown();
  // Ours must find every view OpenCV's classic pipeline finds.
  if (g_found.count("ours") && g_found.count("opencv") && g_found["ours"] < g_found["opencv"]) {
    std::printf("FAIL: ours found %d views, OpenCV %d\n", g_found["ours"], g_found["opencv"]);
    return 1;
  }
  return 0;
}
