// SPDX-License-Identifier: GPL-3.0-or-later
// Geometry core against Eigen's own routines (the baseline): Euler decomposition in the thesis
// convention vs Eigen::Matrix3d::eulerAngles(0, 1, 2), and our rigid fit vs Eigen::umeyama.

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <random>

#include "engine/geometry/pose_stats.h"
#include "engine/geometry/rigid_fit.h"
#include "engine/geometry/rotation.h"

namespace {

std::vector<Eigen::Matrix3d> RandomRotations(int count) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Matrix3d> rotations;
  for (int i = 0; i < count; ++i) {
    rotations.push_back(Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().matrix());
  }
  return rotations;
}

void BM_EulerFromRotation(benchmark::State& state) {
  const auto rotations = RandomRotations(1024);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(waymark::EulerFromRotation(rotations[i++ & 1023]));
  }
}
BENCHMARK(BM_EulerFromRotation);

void BM_EigenEulerAnglesBaseline(benchmark::State& state) {
  const auto rotations = RandomRotations(1024);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(rotations[i++ & 1023].eulerAngles(0, 1, 2));
  }
}
BENCHMARK(BM_EigenEulerAnglesBaseline);

void BM_FitRigid(benchmark::State& state) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  std::vector<Eigen::Vector3d> a;
  std::vector<Eigen::Vector3d> b;
  const Eigen::Isometry3d t =
      Eigen::Translation3d(0.1, 0.2, 0.3) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY());
  for (int i = 0; i < state.range(0); ++i) {
    a.emplace_back(u(rng), u(rng), u(rng));
    b.push_back(t * a.back());
  }
  for (auto _ : state) benchmark::DoNotOptimize(waymark::FitRigid(a, b));
}
BENCHMARK(BM_FitRigid)->Arg(20)->Arg(400);

void BM_EigenUmeyamaBaseline(benchmark::State& state) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  Eigen::Matrix3Xd a(3, state.range(0));
  for (int i = 0; i < a.cols(); ++i) a.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  const Eigen::Isometry3d t =
      Eigen::Translation3d(0.1, 0.2, 0.3) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY());
  const Eigen::Matrix3Xd b = t * a;
  for (auto _ : state) benchmark::DoNotOptimize(Eigen::umeyama(a, b, false));
}
BENCHMARK(BM_EigenUmeyamaBaseline)->Arg(20)->Arg(400);

void BM_MeanPose(benchmark::State& state) {
  const auto rotations = RandomRotations(static_cast<int>(state.range(0)));
  std::vector<waymark::Pose> poses;
  for (const auto& r : rotations) poses.emplace_back(r, Eigen::Vector3d::Zero());
  for (auto _ : state) benchmark::DoNotOptimize(waymark::MeanPose(poses));
}
BENCHMARK(BM_MeanPose)->Arg(70);

}  // namespace

BENCHMARK_MAIN();
