// Throughput of the camera models (points/s): projection, exact
// unprojection, table unprojection; concrete template and run-time type.
//   build-*/bench/camera/bench_camera --benchmark_counters_tabular=true
#include <random>

#include <benchmark/benchmark.h>

#include "common/camera/camera.hpp"
#include "common/camera/default_cameras.hpp"
#include "common/camera/unprojection_table.hpp"

namespace omnislam {
namespace {

constexpr int kPoints = 4096;

/// Pixels inside the valid area of the model's default camera, their
/// bearings, and the camera with its table built.
template <class M>
struct Workload {
  Camera cam = make_default_camera<M>();
  std::vector<Eigen::Vector2d> uv;
  std::vector<Eigen::Vector3d> bearings;
  Workload() {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> U(0, cam.width() - 1), V(0, cam.height() - 1);
    while (static_cast<int>(uv.size()) < kPoints) {
      const Eigen::Vector2d q(U(rng), V(rng));
      Eigen::Vector3d b;
      if (!cam.unproject(q, &b)) continue;
      uv.push_back(q);
      bearings.push_back(b);
    }
    cam.build_unprojection_table();
  }
};

template <class M>
const Workload<M>& workload() {
  static const Workload<M> w;
  return w;
}

/// Times `f(input, &output)` over every input; reports points/s.
template <class In, class Out, class F>
void run(benchmark::State& state, const std::vector<In>& inputs, F f) {
  Out out;
  for (auto _ : state) {
    for (const In& x : inputs) {
      benchmark::DoNotOptimize(f(x, &out));
      benchmark::DoNotOptimize(out);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(inputs.size()));
}

template <class M>
void BM_Project(benchmark::State& state) {
  const M m = M::make_default();
  run<Eigen::Vector3d, Eigen::Vector2d>(state, workload<M>().bearings,
                                        [&](const auto& b, auto* uv) { return m.project(b, uv); });
}

template <class M>
void BM_ProjectWithJacobians(benchmark::State& state) {
  const M m = M::make_default();
  typename M::Mat23 Jp;
  typename M::Mat2N Jk;
  run<Eigen::Vector3d, Eigen::Vector2d>(state, workload<M>().bearings, [&](const auto& b, auto* uv) {
    const bool ok = m.project(b, uv, &Jp, &Jk);
    benchmark::DoNotOptimize(Jk);
    return ok;
  });
}

template <class M>
void BM_UnprojectExact(benchmark::State& state) {
  const M m = M::make_default();
  run<Eigen::Vector2d, Eigen::Vector3d>(
      state, workload<M>().uv, [&](const auto& q, auto* b) { return m.unproject_bearing(q, b); });
}

template <class M>
void BM_UnprojectTable(benchmark::State& state) {
  const Camera& cam = workload<M>().cam;
  run<Eigen::Vector2d, Eigen::Vector3d>(
      state, workload<M>().uv, [&](const auto& q, auto* b) { return cam.unproject_fast(q, b); });
  state.counters["table_cells_trusted"] = cam.table()->trusted_fraction();
}

// Run-time type, one std::visit per point (compare with BM_Project).
template <class M>
void BM_VariantPerPointProject(benchmark::State& state) {
  const CameraModel m(M::make_default());
  run<Eigen::Vector3d, Eigen::Vector2d>(state, workload<M>().bearings,
                                        [&](const auto& b, auto* uv) { return m.project(b, uv); });
}

// Run-time type, one std::visit per batch (compare with BM_UnprojectExact).
template <class M>
void BM_VariantBatchUnproject(benchmark::State& state) {
  const auto& w = workload<M>();
  const CameraModel m(M::make_default());
  std::vector<Eigen::Vector3d> out;
  std::vector<std::uint8_t> valid;
  for (auto _ : state) {
    m.unproject(w.uv, &out, &valid);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}

#define OMNISLAM_CAMERA_BENCH(M)                      \
  BENCHMARK_TEMPLATE(BM_Project, M);                  \
  BENCHMARK_TEMPLATE(BM_ProjectWithJacobians, M);     \
  BENCHMARK_TEMPLATE(BM_UnprojectExact, M);           \
  BENCHMARK_TEMPLATE(BM_UnprojectTable, M);           \
  BENCHMARK_TEMPLATE(BM_VariantBatchUnproject, M);    \
  BENCHMARK_TEMPLATE(BM_VariantPerPointProject, M)

OMNISLAM_CAMERA_BENCH(PinholeRadtan<double>);
OMNISLAM_CAMERA_BENCH(KannalaBrandt<double>);
OMNISLAM_CAMERA_BENCH(Equisolid<double>);
OMNISLAM_CAMERA_BENCH(ExtendedUnified<double>);
OMNISLAM_CAMERA_BENCH(DoubleSphere<double>);
OMNISLAM_CAMERA_BENCH(Mei<double>);

}  // namespace
}  // namespace omnislam

BENCHMARK_MAIN();
