// Estimation timings on one core: pose-only optimisation for 150/300/600
// observations (ladybug-like rig, 1 mrad noise, 20 % outliers, started
// 1 deg / 10 cm off), RANSAC + P3P on 400 observations with 30 % outliers,
// P3P alone. Synthetic geometry from tests/estimation/synthetic.hpp.
#include <benchmark/benchmark.h>

#include <random>

#include "fusion/estimation/p3p.hpp"
#include "fusion/estimation/pose_optimizer.hpp"
#include "fusion/estimation/ransac_pose.hpp"
#include "synthetic.hpp"

namespace {

using namespace omnislam;
using namespace omnislam::estimation;

struct Problem {
  RigExtrinsics T_rig_cam;
  Eigen::Isometry3d T_world_rig, init;
  std::vector<BearingObservation> obs;
};

Problem make_problem(std::size_t n, double outliers) {
  std::mt19937_64 rng(1);
  const Rig rig = test::ladybug_rig();
  Problem p;
  p.T_rig_cam = test::extrinsics(rig);
  p.T_world_rig = test::random_pose(rng, 5.0);
  const auto pts = test::random_points(rng, static_cast<int>(2 * n), p.T_world_rig.translation(), 2.0, 30.0);
  p.obs = test::make_frame(rig, p.T_world_rig, pts, 1e-3, outliers, rng, n).observations;
  p.init = test::perturb(p.T_world_rig, M_PI / 180.0, 0.1, rng);
  return p;
}

void BM_PoseOnly(benchmark::State& state) {
  const Problem p = make_problem(static_cast<std::size_t>(state.range(0)), 0.2);
  PoseOptimizerOptions opt;
  // range(1): 0 single-centre (autodiff), 1 multi-centre analytic, 2 multi-centre autodiff.
  opt.centre_model = state.range(1) ? CentreModel::multi_centre : CentreModel::single_centre;
  opt.analytic_jacobian = state.range(1) == 1;
  int iterations = 0;
  for (auto _ : state) {
    auto r = optimize_pose(p.obs, p.T_rig_cam, p.init, opt);
    benchmark::DoNotOptimize(r);
    iterations = r ? r->iterations : -1;
  }
  state.counters["obs"] = static_cast<double>(p.obs.size());
  state.counters["ceres_iterations"] = iterations;
}
BENCHMARK(BM_PoseOnly)->ArgsProduct({{150, 300, 600}, {1}})->Args({600, 2})->Args({600, 0})->Unit(benchmark::kMillisecond);

void BM_RansacP3P(benchmark::State& state) {
  const Problem p = make_problem(400, 0.3);
  RansacPoseOptions ro;
  int iters = 0, hyps = 0;
  for (auto _ : state) {
    auto r = ransac_rig_pose(p.obs, p.T_rig_cam, ro);
    benchmark::DoNotOptimize(r);
    iters = r ? r->iterations : -1;
    hyps = r ? r->hypotheses : -1;
  }
  state.counters["samples"] = iters;
  state.counters["hypotheses"] = hyps;
}
BENCHMARK(BM_RansacP3P)->Unit(benchmark::kMillisecond);

void BM_RansacP3PThenPoseOnly(benchmark::State& state) {
  const Problem p = make_problem(400, 0.3);
  for (auto _ : state) {
    auto r = ransac_rig_pose(p.obs, p.T_rig_cam);
    auto e = optimize_pose(p.obs, p.T_rig_cam, r->T_world_rig);
    benchmark::DoNotOptimize(e);
  }
}
BENCHMARK(BM_RansacP3PThenPoseOnly)->Unit(benchmark::kMillisecond);

void BM_P3P(benchmark::State& state) {
  std::mt19937_64 rng(2);
  const Eigen::Isometry3d T = test::random_pose(rng, 5.0);
  std::array<Eigen::Vector3d, 3> f, X;
  for (int k = 0; k < 3; ++k) {
    f[k] = test::random_unit(rng);
    X[k] = T.inverse() * Eigen::Vector3d(5.0 * f[k]);
  }
  for (auto _ : state) benchmark::DoNotOptimize(solve_p3p(f, X));
}
BENCHMARK(BM_P3P)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
