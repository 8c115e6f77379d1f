// ms per LiDAR scan of ~100 k points + 5 cameras x 600 features, one thread,
// with the split of the work, for the grid and the kd-tree index. Times are
// CPU time of the thread (the build machine is shared; wall time is noisy).
//   build/bench/depth/bench_depth [scans] [grid|kdtree|both]
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <random>
#include <string>

#include "common/camera/camera_model.hpp"
#include "fusion/depth/depth_registrar.hpp"
#include "tests/depth/depth_test_util.hpp"
#include "tests/depth/synthetic_scene.hpp"

using namespace omnislam;
using namespace omnislam::depth;

static double cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char** argv) {
  const int scans = argc > 1 ? std::atoi(argv[1]) : 20;
  const std::string which = argc > 2 ? argv[2] : "both";
  constexpr TimeNs kStamp = 1'700'000'000'000'000'000;
  // A room with pillars; a 64-beam LiDAR with 1563 firings per turn: ~100 k returns.
  testing::Scene scene = testing::box_room(15, 10, -2, 6);
  for (int k = 0; k < 8; ++k)
    scene.cylinders.push_back({Eigen::Vector2d(6 * std::cos(k * 0.8), 5 * std::sin(k * 0.8)), 0.3, -2, 6});
  testing::SpinningLidar lidar;
  lidar.rings = 64;
  lidar.el_min = -0.4;
  lidar.el_max = 0.3;
  lidar.azimuths = 1563;
  lidar.range_noise_m = 0.01;
  auto model = make_camera_model("pinhole-radtan", {320, 320, 319.5, 239.5, 0, 0, 0, 0});
  std::vector<std::pair<Camera, Eigen::Isometry3d>> cams;
  for (int c = 0; c < 5; ++c) cams.push_back({Camera(*model, 640, 480), testing::looking(c * 2 * M_PI / 5, 0.0)});
  const Rig rig = testing::make_rig(cams);
  std::vector<LidarScan> sweeps;
  for (int s = 0; s < 4; ++s) sweeps.push_back(testing::simulate_scan(scene, lidar, [](TimeNs) { return Eigen::Isometry3d::Identity(); }, kStamp, s, s + 1));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 639), v(0, 479);
  std::vector<std::vector<Eigen::Vector3f>> features(5);
  for (int c = 0; c < 5; ++c)
    while (features[c].size() < 600) {
      Eigen::Vector3d b;
      if (rig.cameras[c].camera.unproject(Eigen::Vector2d(u(rng), v(rng)), &b)) features[c].push_back(b.cast<float>());
    }
  std::printf("scan: %zu points, 5 cameras x 600 features, %d scans per index kind\n", sweeps[0].p_lidar.size(), scans);
  std::printf("ms/scan: CPU time of the thread; add: add_scan CPU ms; split: share of the stage wall time [%%]\n");
  std::printf("%-7s %8s %8s %8s %8s %8s %8s %8s %7s\n", "index", "ms/scan", "add", "deskew", "transf", "index", "query", "fit", "ok %");  // + result hash
  for (IndexKind kind : {IndexKind::kGrid, IndexKind::kKdTree}) {
    if (which != "both" && which != (kind == IndexKind::kGrid ? "grid" : "kdtree")) continue;
    DepthConfig config;
    config.index = kind;
    auto reg = DepthRegistrar::create(config, rig);
    if (!reg) {
      std::fprintf(stderr, "%s\n", reg.message().c_str());
      return 1;
    }
    double total = 0, add = 0;
    std::size_t ok = 0, n = 0;
    // FNV-1a over every result's bits: an optimisation must leave it unchanged.
    std::uint64_t hash = 1469598103934665603ull;
    auto mix = [&](const void* p, std::size_t len) {
      for (std::size_t i = 0; i < len; ++i) hash = (hash ^ static_cast<const unsigned char*>(p)[i]) * 1099511628211ull;
    };
    for (int s = 0; s < scans; ++s) {
      LidarScan scan = sweeps[s % sweeps.size()];
      scan.seq = 100 + s;
      scan.stamp_ns = kStamp + s * 100'000'000LL;
      const double t0 = cpu_s();
      if (!(*reg)->add_scan(std::move(scan)).ok()) return 1;
      const double t1 = cpu_s();
      for (int c = 0; c < 5; ++c) {
        auto res = (*reg)->register_features(c, kStamp + s * 100'000'000LL + 50'000'000, features[c]);
        for (const auto& d : res->depths) {
          ok += d.status == DepthStatus::kOk;
          mix(&d.range_m, sizeof d.range_m);
          mix(&d.sigma_m, sizeof d.sigma_m);
          mix(&d.status, sizeof d.status);
          mix(&d.support, sizeof d.support);
        }
        n += res->depths.size();
      }
      const double t2 = cpu_s();
      add += t1 - t0;
      total += t2 - t0;
    }
    const DepthTiming& t = (*reg)->timing();
    const double k = 1e3 / scans;
    const double split = t.deskew_s + t.transform_s + t.index_s + t.query_s + t.fit_s;
    const double pc = 100.0 / split;
    std::printf("%-7s %8.2f %8.2f %8.1f %8.1f %8.1f %8.1f %8.1f %7.1f  %016llx\n", kind == IndexKind::kGrid ? "grid" : "kdtree",
                total * k, add * k, t.deskew_s * pc, t.transform_s * pc, t.index_s * pc, t.query_s * pc, t.fit_s * pc,
                100.0 * ok / n, static_cast<unsigned long long>(hash));
  }
  return 0;
}
