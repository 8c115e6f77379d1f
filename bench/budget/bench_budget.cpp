// bench_budget: ms per frame of the feature-budget manager for 5 cameras x
// 2000 candidate features (goal <= 1 ms), one thread. Synthetic ring rig
// (5 x 130 deg lenses, 10 cm from the centre), scene points all round at
// 2..40 m, half with LiDAR depth; the scene is re-drawn every frame so that
// caches do not flatter. Prints, per budget: ms per frame for
// BudgetManager::select (thread CPU time; median and p90 over the frames),
// and for the whole BudgetNode (messages in, messages out) per frame.
//
//   build/bench/budget/bench_budget [frames] [candidates_per_camera]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <vector>

#include "fusion/budget/budget_manager.hpp"
#if OMNISLAM_BENCH_NODE
#include "services/budget_manager/budget_node.hpp"
#endif

using namespace omnislam;
using namespace omnislam::budget;

namespace {

double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

Eigen::Isometry3d ring_camera(double yaw) {
  const Eigen::Vector3d z(std::cos(yaw), std::sin(yaw), 0), up(0, 0, 1);
  const Eigen::Vector3d x = z.cross(up).normalized(), y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = 0.1 * z;
  return T;
}

/// 5 cameras, `per_camera` candidates each, from random scene points (so the overlaps hold duplicates).
std::vector<CameraCandidates> make_frame(const std::vector<Eigen::Isometry3d>& T, int per_camera, std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<CameraCandidates> f(T.size());
  const double cos_half = std::cos(65 * M_PI / 180);
  for (auto& c : f) {
    c.present = true;
    c.num_live = per_camera;
  }
  std::uint64_t counter = 0;
  bool full = false;
  while (!full) {
    Eigen::Vector3d d(g(rng), g(rng), 0.6 * g(rng));
    d.normalize();
    const Eigen::Vector3d p = d * (2 + 38 * u(rng));
    const bool lidar = u(rng) < 0.5;
    const float score = static_cast<float>(5 + 95 * u(rng));
    const std::uint32_t age = static_cast<std::uint32_t>(u(rng) * 30);
    full = true;
    for (std::size_t c = 0; c < T.size(); ++c) {
      if (static_cast<int>(f[c].candidates.size()) >= per_camera) continue;
      full = false;
      const Eigen::Vector3d p_cam = T[c].inverse() * p;
      const double r = p_cam.norm();
      if (p_cam.z() / r < cos_half) continue;
      Candidate k;
      k.id = (static_cast<std::uint64_t>(c) << 56) | counter;
      k.bearing_cam = (p_cam / r).cast<float>();
      k.age = age;
      k.score = score;
      k.depth_ok = lidar;
      k.range_m = lidar ? static_cast<float>(r) : 0.0f;
      f[c].candidates.push_back(k);
    }
    ++counter;
  }
  return f;
}

#if OMNISLAM_BENCH_NODE
std::vector<msg::FeatureSet> to_msgs(const std::vector<CameraCandidates>& f, TimeNs stamp, std::vector<msg::DepthSet>* depth) {
  std::vector<msg::FeatureSet> out;
  depth->clear();
  for (std::size_t c = 0; c < f.size(); ++c) {
    msg::FeatureSet fs;
    fs.trace().exposure_ns(stamp);
    fs.camera_index(static_cast<std::uint32_t>(c));
    fs.num_candidates(f[c].num_live);
    msg::DepthSet ds;
    ds.trace().exposure_ns(stamp);
    ds.camera_index(static_cast<std::uint32_t>(c));
    for (const auto& k : f[c].candidates) {
      msg::Feature ft;
      ft.id(k.id);
      ft.u(100);
      ft.v(100);
      ft.bearing_cam({k.bearing_cam.x(), k.bearing_cam.y(), k.bearing_cam.z()});
      ft.age(k.age);
      ft.score(k.score);
      fs.features().push_back(ft);
      msg::FeatureDepth d;
      d.feature_id(k.id);
      d.status(k.depth_ok ? msg::DEPTH_OK : msg::DEPTH_NO_RETURN);
      d.range_m(k.range_m);
      d.sigma_m(k.depth_ok ? 0.05f : 0.0f);
      ds.depths().push_back(d);
    }
    out.push_back(std::move(fs));
    depth->push_back(std::move(ds));
  }
  return out;
}

#endif

struct Stats {
  double median, p90;
};
Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return {v[v.size() / 2], v[std::min(v.size() - 1, v.size() * 9 / 10)]};
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 200;
  const int per_camera = argc > 2 ? std::atoi(argv[2]) : 2000;
  std::vector<Eigen::Isometry3d> T;
  for (int c = 0; c < 5; ++c) T.push_back(ring_camera(2 * M_PI * c / 5));
  std::printf("bench_budget: 5 cameras x %d candidates, %d frames (thread CPU time, ms per frame)\n", per_camera, frames);
  std::printf("%-8s %-14s %-10s %-10s %-10s %-12s %-12s %-10s\n", "budget", "stage", "median", "p90", "selected",
              "duplicates", "quota sum", "checksum");
  for (int budget : {150, 300, 600, 0}) {
    BudgetConfig k;
    k.total_budget = budget;
    auto m = BudgetManager::create(k, T);
    if (!m) {
      std::fprintf(stderr, "%s\n", m.message().c_str());
      return 1;
    }
    std::mt19937_64 rng(1);
    std::vector<std::vector<CameraCandidates>> input;
    for (int f = 0; f < std::min(frames, 50); ++f) input.push_back(make_frame(T, per_camera, rng));
    std::vector<double> ms;
    std::size_t selected = 0, dups = 0, qsum = 0;
    std::uint64_t checksum = 0;
    for (int f = 0; f < frames; ++f) {
      const auto& frame = input[f % input.size()];
      const double t0 = thread_cpu_ms();
      const Selection s = m->select(frame);
      ms.push_back(thread_cpu_ms() - t0);
      selected += s.picks.size();
      dups += s.duplicates_removed;
      for (const auto& a : s.cameras) qsum += a.quota;
      for (const Pick& p : s.picks) checksum = checksum * 1000003 + frame[p.camera].candidates[p.index].id;
    }
    const Stats st = stats(ms);
    std::printf("%-8d %-14s %-10.3f %-10.3f %-10.1f %-12.1f %-12.1f %016llx\n", budget, "select", st.median, st.p90,
                double(selected) / frames, double(dups) / frames, double(qsum) / frames,
                static_cast<unsigned long long>(checksum));

#if OMNISLAM_BENCH_NODE
    // The whole node: 5 FeatureSets + 5 DepthSets in, SelectedFeatures + BudgetQuota out.
    BudgetNode::Options o;
    o.budget = k;
    BudgetNode node(o, NodeSink{});
    Rig rig;
    for (const auto& t : T) {
      RigCamera rc;
      rc.T_rig_cam = t;
      rig.cameras.push_back(rc);
    }
    rig.lidar = RigLidar{"lidar0", Eigen::Isometry3d::Identity()};
    if (auto s = node.set_rig(rig); !s) {
      std::fprintf(stderr, "%s\n", s.message().c_str());
      return 1;
    }
    std::vector<std::vector<msg::FeatureSet>> fmsgs;
    std::vector<std::vector<msg::DepthSet>> dmsgs;
    const int node_frames = std::min(frames, 50);
    for (int f = 0; f < node_frames; ++f) {
      std::vector<msg::DepthSet> d;
      fmsgs.push_back(to_msgs(input[f % input.size()], 1'000'000'000LL * (f + 1), &d));
      dmsgs.push_back(std::move(d));
    }
    std::vector<double> node_ms;
    std::size_t outs = 0;
    for (int f = 0; f < node_frames; ++f) {
      std::vector<msg::FeatureSet> fm = fmsgs[f];  // copies outside the clock: the service moves them in
      std::vector<msg::DepthSet> dm = dmsgs[f];
      const double t0 = thread_cpu_ms();
      for (int c = 0; c < 5; ++c) outs += node.on_features(std::move(fm[c]), 0).size();
      for (int c = 0; c < 5; ++c) outs += node.on_depth(std::move(dm[c]), 0).size();
      node_ms.push_back(thread_cpu_ms() - t0);
    }
    const Stats ns = stats(node_ms);
    std::printf("%-8d %-14s %-10.3f %-10.3f (%zu frames out of %d)\n", budget, "node (msgs)", ns.median, ns.p90, outs,
                node_frames);
#endif
  }
  return 0;
}
