// Estimation timings on one core: pose-only optimisation for 150/300/600
// observations (ladybug-like rig, 1 mrad noise, 20 % outliers, started
// 1 deg / 10 cm off), RANSAC + P3P on 400 observations with 30 % outliers,
// P3P alone. Synthetic geometry from tests/estimation/synthetic.hpp.
#include <benchmark/benchmark.h>

#include <random>

#include "fusion/estimation/local_ba.hpp"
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

// Local BA: 10 keyframes of the ladybug rig, 300 points (30 % with ranges),
// started 1 deg / 10 cm (poses) and 10 cm (points) off.
void BM_LocalBa(benchmark::State& state) {
  std::mt19937_64 rng(3);
  const Rig rig = test::ladybug_rig();
  const RigExtrinsics T_rig_cam = test::extrinsics(rig);
  std::vector<Eigen::Isometry3d> T_true;
  for (int k = 0; k < 10; ++k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.5 * k, 0.0, 0.0);
    T_true.push_back(T);
  }
  const auto pts = test::random_points(rng, 300, Eigen::Vector3d(2.5, 0, 0), 3.0, 15.0);
  std::vector<BaObservation> obs;
  for (int k = 0; k < 10; ++k)
    for (std::size_t i = 0; i < pts.size(); ++i)
      for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
        Eigen::Vector3d b;
        if (!test::visible(rig, c, T_true[k], pts[i], &b)) continue;
        BaObservation o{static_cast<std::size_t>(k), i, static_cast<std::uint32_t>(c),
                        test::add_bearing_noise(b, 1e-3, rng), std::nullopt, 0.0};
        if (i < 90) {
          o.range_m = (pts[i] - (T_true[k] * T_rig_cam[c]).translation()).norm();
          o.range_sigma_m = 0.03;
        }
        obs.push_back(o);
      }
  std::vector<BaKeyframe> kfs0;
  for (int k = 0; k < 10; ++k) kfs0.push_back({k ? test::perturb(T_true[k], M_PI / 180.0, 0.1, rng) : T_true[k], k == 0});
  std::vector<BaPoint> pts0;
  for (const auto& p : pts) pts0.push_back({p + 0.1 * test::random_unit(rng), false});
  int iterations = 0;
  for (auto _ : state) {
    auto kfs = kfs0;
    auto p = pts0;
    auto r = local_bundle_adjust(&kfs, &p, obs, T_rig_cam);
    iterations = r ? r->iterations : -1;
    benchmark::DoNotOptimize(kfs);
  }
  state.counters["obs"] = static_cast<double>(obs.size());
  state.counters["ceres_iterations"] = iterations;
}
BENCHMARK(BM_LocalBa)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
