// SPDX-License-Identifier: GPL-3.0-or-later
// UR10 kinematics: the closed-form inverse kinematics (all 8 branches, each checked by FK)
// against two baselines timed in the same run: forward kinematics alone, and a numeric IK of the
// kind one writes without the closed form (Newton with a finite-difference Jacobian, started
// 0.1 rad per joint away from the answer, finding one solution).

#include <benchmark/benchmark.h>

#include <Eigen/LU>
#include <random>
#include <vector>

#include "engine/geometry/rotation.h"
#include "engine/robot/kinematics.h"

namespace {

using waymark::Pose;
using waymark::robot::JointVector;
using waymark::robot::Ur10Kinematics;

struct Case {
  JointVector joints;
  Pose target;
  JointVector start;
};

std::vector<Case> Cases(const Ur10Kinematics& kin) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::normal_distribution<double> jitter(0.0, 0.1);
  std::vector<Case> cases;
  while (cases.size() < 256) {
    Case c;
    for (double& q : c.joints) q = u(rng);
    if (std::abs(std::sin(c.joints[4])) < 0.2) continue;  // keep the numeric baseline honest
    c.target = kin.BaseFromFlange(c.joints);
    c.start = c.joints;
    for (double& q : c.start) q += jitter(rng);
    cases.push_back(c);
  }
  return cases;
}

Eigen::Matrix<double, 6, 1> Error(const Pose& target, const Pose& current) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = target.translation() - current.translation();
  e.tail<3>() =
      waymark::RotationVectorFromRotation(target.rotation() * current.rotation().transpose());
  return e;
}

// Baseline: Newton iterations with a forward-difference Jacobian (6 extra FK per iteration).
bool NumericIk(const Ur10Kinematics& kin, const Pose& target, JointVector& q) {
  for (int iteration = 0; iteration < 50; ++iteration) {
    const Pose current = kin.BaseFromFlange(q);
    const Eigen::Matrix<double, 6, 1> e = Error(target, current);
    if (e.norm() < 1e-10) return true;
    Eigen::Matrix<double, 6, 6> j;
    constexpr double kStep = 1e-7;
    for (int i = 0; i < 6; ++i) {
      JointVector qh = q;
      qh[i] += kStep;
      j.col(i) = Error(kin.BaseFromFlange(qh), current) / kStep;
    }
    const Eigen::Matrix<double, 6, 1> dq = j.partialPivLu().solve(e);
    for (int i = 0; i < 6; ++i) q[i] += dq[i];
  }
  return false;
}

void BM_AnalyticIkAllEight(benchmark::State& state) {
  const Ur10Kinematics kin;
  const auto cases = Cases(kin);
  std::size_t i = 0;
  std::size_t solutions = 0;
  for (auto _ : state) {
    const auto result = kin.Solve(cases[i++ & 255].target);
    solutions += result.solutions.size();
    benchmark::DoNotOptimize(result);
  }
  state.counters["solutions_per_call"] =
      benchmark::Counter(static_cast<double>(solutions) / state.iterations());
}
BENCHMARK(BM_AnalyticIkAllEight);

void BM_AnalyticNearestSolution(benchmark::State& state) {
  const Ur10Kinematics kin;
  const auto cases = Cases(kin);
  std::size_t i = 0;
  for (auto _ : state) {
    const Case& c = cases[i++ & 255];
    benchmark::DoNotOptimize(kin.NearestSolution(c.target, c.start));
  }
}
BENCHMARK(BM_AnalyticNearestSolution);

void BM_NumericIkOneSolutionBaseline(benchmark::State& state) {
  const Ur10Kinematics kin;
  const auto cases = Cases(kin);
  std::size_t i = 0;
  std::size_t converged = 0;
  for (auto _ : state) {
    const Case& c = cases[i++ & 255];
    JointVector q = c.start;
    converged += NumericIk(kin, c.target, q) ? 1 : 0;
    benchmark::DoNotOptimize(q);
  }
  state.counters["converged"] =
      benchmark::Counter(static_cast<double>(converged) / state.iterations());
}
BENCHMARK(BM_NumericIkOneSolutionBaseline);

void BM_ForwardKinematicsBaseline(benchmark::State& state) {
  const Ur10Kinematics kin;
  const auto cases = Cases(kin);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(kin.BaseFromFlange(cases[i++ & 255].joints));
}
BENCHMARK(BM_ForwardKinematicsBaseline);

}  // namespace

BENCHMARK_MAIN();
