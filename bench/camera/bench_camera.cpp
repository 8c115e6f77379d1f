// Throughput of the camera models (points/s): projection, exact
// unprojection, table unprojection; concrete template and run-time type.
//   build-*/bench/camera/bench_camera --benchmark_counters_tabular=true
#include <random>

#include <benchmark/benchmark.h>

#include "common/camera/camera.hpp"
#include "common/camera/unprojection_table.hpp"

namespace omnislam {
namespace {

constexpr int kPoints = 4096;

template <class M>
Eigen::Vector2i image_size() {
  const std::string n = M::kName;
  if (n == "pinhole-radtan") return {752, 480};
  if (n == "kannala-brandt") return {1024, 1024};
  return {640, 640};
}

/// Pixels inside the valid area of the model's default camera, and their
/// bearings.
template <class M>
struct Workload {
  Camera cam;
  std::vector<Eigen::Vector2d> uv;
  std::vector<Eigen::Vector3d> bearings;
  Workload() : cam(M::make_default(), image_size<M>()[0], image_size<M>()[1]) {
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

template <class M>
void BM_Project(benchmark::State& state) {
  const auto& w = workload<M>();
  const M m = M::make_default();
  Eigen::Vector2d uv;
  for (auto _ : state) {
    for (const auto& b : w.bearings) {
      benchmark::DoNotOptimize(m.project(b, &uv));
      benchmark::DoNotOptimize(uv);
    }
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}

template <class M>
void BM_ProjectWithJacobians(benchmark::State& state) {
  const auto& w = workload<M>();
  const M m = M::make_default();
  Eigen::Vector2d uv;
  typename M::Mat23 Jp;
  typename M::Mat2N Jk;
  for (auto _ : state) {
    for (const auto& b : w.bearings) {
      benchmark::DoNotOptimize(m.project(b, &uv, &Jp, &Jk));
      benchmark::DoNotOptimize(Jk);
    }
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}

template <class M>
void BM_UnprojectExact(benchmark::State& state) {
  const auto& w = workload<M>();
  const M m = M::make_default();
  Eigen::Vector3d b;
  for (auto _ : state) {
    for (const auto& q : w.uv) {
      benchmark::DoNotOptimize(m.unproject_bearing(q, &b));
      benchmark::DoNotOptimize(b);
    }
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}

template <class M>
void BM_UnprojectTable(benchmark::State& state) {
  const auto& w = workload<M>();
  Eigen::Vector3d b;
  for (auto _ : state) {
    for (const auto& q : w.uv) {
      benchmark::DoNotOptimize(w.cam.unproject_fast(q, &b));
      benchmark::DoNotOptimize(b);
    }
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
  state.counters["table_cells_trusted"] = w.cam.table()->trusted_fraction();
}

// Run-time type: one std::visit per batch.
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

// Run-time type: one std::visit per point (the slow way, for comparison).
template <class M>
void BM_VariantPerPointProject(benchmark::State& state) {
  const auto& w = workload<M>();
  const CameraModel m(M::make_default());
  Eigen::Vector2d uv;
  for (auto _ : state) {
    for (const auto& b : w.bearings) {
      benchmark::DoNotOptimize(m.project(b, &uv));
      benchmark::DoNotOptimize(uv);
    }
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
