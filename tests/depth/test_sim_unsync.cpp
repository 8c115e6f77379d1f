// Depth with a LiDAR that is not synchronised with the cameras, against the
// simulator's ground truth (range map at the feature pixel): ladybug5 x 0.25
// at 6 Hz on a 240 m loop at 6 m/s with a 10 Hz LiDAR whose sweeps start
// 37 ms after the frames' phase (so exposures fall anywhere in a sweep),
// poses from the trajectory (as the optimiser's would be). Cases:
//  - sync:      for every frame a sweep centred on the exposure (the best case);
//  - unsync:    the sequence's own 10 Hz sweeps;
//  - offset:    the same with the LiDAR's clock 30 ms behind (its stamps = true
//               start - 30 ms), the offset not corrected: visibly worse;
//  - corrected: the same stamps with the known offset set in
//               DepthConfig::lidar_clock_offset_ns: identical to `unsync`.
// Several seeds; max error as well as the median / RMSE.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/features2d.hpp>

#include "fusion/depth/depth_registrar.hpp"
#include "fusion/sim/presets.hpp"
#include "fusion/sim/sequence.hpp"
#include "tests/support/sim_depth_scan.hpp"

namespace omnislam::depth {
namespace {

constexpr TimeNs kClockOffsetNs = -30'000'000;

struct Errors {
  std::vector<double> abs_m, rel;
  std::vector<float> ranges;  ///< every feature's result (0 = none), in order
  std::size_t features = 0, with_depth = 0;
  double quantile(double q) const {
    if (rel.empty()) return NAN;
    std::vector<double> v = rel;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
  }
  std::size_t gross(double rel_limit = 0.1) const {
    return static_cast<std::size_t>(std::count_if(rel.begin(), rel.end(), [&](double e) { return e > rel_limit; }));
  }
  double max_abs() const { return abs_m.empty() ? NAN : *std::max_element(abs_m.begin(), abs_m.end()); }
  double rmse() const {
    double s = 0;
    for (double e : abs_m) s += e * e;
    return abs_m.empty() ? NAN : std::sqrt(s / abs_m.size());
  }
};

enum class Case { kSync, kUnsync, kOffset, kCorrected };

// Features: FAST corners on a surface whose range is continuous around the
// pixel (the truth is then well defined), at most 300 per camera.
struct Feature {
  int camera;
  Eigen::Vector3f bearing;
  float truth_m;
};

std::vector<Feature> features_of(const sim::Sequence& seq, const sim::Frame& f) {
  std::vector<Feature> out;
  for (std::size_t c = 0; c < f.images.size(); ++c) {
    const auto& img = f.images[c];
    const auto& range = f.ranges[c];
    const cv::Mat gray(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data()));
    std::vector<cv::KeyPoint> kps;
    cv::FAST(gray, kps, 15, true);
    std::sort(kps.begin(), kps.end(), [](const auto& a, const auto& b) { return a.response > b.response; });
    int n = 0;
    for (const auto& k : kps) {
      const int u = static_cast<int>(std::lround(k.pt.x)), v = static_cast<int>(std::lround(k.pt.y));
      if (u < 3 || v < 3 || u + 3 >= img.width || v + 3 >= img.height || !seq.rays(c).valid(u, v)) continue;
      const float r = range.at(u, v);
      bool smooth = std::isfinite(r);
      for (int dv = -3; smooth && dv <= 3; ++dv)
        for (int du = -3; smooth && du <= 3; ++du) {
          const float q = range.at(u + du, v + dv);
          smooth = std::isfinite(q) && std::fabs(q - r) < 0.05f * r;
        }
      if (!smooth) continue;
      out.push_back({static_cast<int>(c), seq.rays(c).bearing_cam(u, v).cast<float>(), r});
      if (++n >= 300) break;
    }
  }
  return out;
}

Errors run(const sim::Sequence& seq, const std::vector<sim::Frame>& frames,
           const std::vector<std::vector<Feature>>& feats, Case which) {
  Errors e;
  DepthConfig config;
  if (which == Case::kCorrected) config.lidar_clock_offset_ns = kClockOffsetNs;
  auto reg = DepthRegistrar::create(config, seq.rig().rig);
  EXPECT_TRUE(reg) << reg.message();
  if (!reg) return e;
  const auto& traj = seq.trajectory();
  for (TimeNs t = traj.start_ns() - 200'000'000; t <= traj.start_ns() + 2'200'000'000LL; t += 10'000'000)
    EXPECT_TRUE((*reg)->add_pose(t, traj.T_world_rig(t)));
  std::int64_t next_scan = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const TimeNs t_exp = frames[i].stamp_ns;
    if (which == Case::kSync) {
      const sim::LidarScan s = sim::simulate_scan(seq.world(), seq.rig().lidar, traj,
                                                  seq.rig().rig.lidar->T_rig_lidar, t_exp - 50'000'000, 7 + i);
      EXPECT_TRUE((*reg)->add_scan(test::to_depth_scan(s, i)));
    } else {
      // Every sweep that starts before the exposure's sweep ends (what the
      // service has by then), in order.
      while (next_scan < seq.scan_count() && seq.scan_true_start_ns(next_scan) <= t_exp + 100'000'000) {
        EXPECT_TRUE((*reg)->add_scan(test::to_depth_scan(seq.scan(next_scan), next_scan)));
        ++next_scan;
      }
    }
    for (int c = 0; c < static_cast<int>(frames[i].images.size()); ++c) {
      std::vector<Eigen::Vector3f> b;
      std::vector<float> truth;
      for (const auto& f : feats[i])
        if (f.camera == c) b.push_back(f.bearing), truth.push_back(f.truth_m);
      if (b.empty()) continue;
      auto res = (*reg)->register_features(c, t_exp, b);
      EXPECT_TRUE(res) << res.message();
      if (!res) continue;
      for (std::size_t k = 0; k < b.size(); ++k) {
        const FeatureDepth& d = res->depths[k];
        ++e.features;
        e.ranges.push_back(d.status == DepthStatus::kOk ? d.range_m : 0.0f);
        if (d.status != DepthStatus::kOk) continue;
        ++e.with_depth;
        e.abs_m.push_back(std::fabs(d.range_m - truth[k]));
        e.rel.push_back(e.abs_m.back() / truth[k]);
      }
    }
  }
  return e;
}

void print(const char* what, std::uint64_t seed, const Errors& e) {
  std::printf("seed %llu %-9s: %zu features, %zu with depth (%.1f %%); rel error median %.3f %%, p90 %.3f %%, "
              "p99 %.2f %%; abs RMSE %.3f m, max %.2f m; %zu gross (> 10 %%)\n",
              static_cast<unsigned long long>(seed), what, e.features, e.with_depth,
              100.0 * e.with_depth / std::max<std::size_t>(1, e.features), 100 * e.quantile(0.5),
              100 * e.quantile(0.9), 100 * e.quantile(0.99), e.rmse(), e.max_abs(), e.gross());
}

TEST(DepthSimUnsync, TenHertzLidarWithSixHertzCamerasAndAKnownClockOffset) {
  for (std::uint64_t seed : {3u, 8u}) {
    sim::SequenceOptions o;
    o.rig = *sim::make_preset("ladybug5", 0.25);
    o.path_length_m = 240.0;
    o.speed_mps = 6.0;
    o.duration_s = 1.0;
    o.camera_rate_hz = 6.0;
    o.lidar_rate_hz = 10.0;
    o.lidar_offset_ns = 37'000'000;
    o.lidar_clock_offset_ns = kClockOffsetNs;
    o.seed = seed;
    o.render.noise_sigma = 2.0;
    o.render.threads = 2;
    auto seq = sim::Sequence::create(o);
    ASSERT_TRUE(seq) << seq.message();
    ASSERT_EQ(seq->frame_count(), 6);
    ASSERT_EQ(seq->scan_count(), 10);
    std::vector<sim::Frame> frames;
    std::vector<std::vector<Feature>> feats;
    for (std::int64_t k = 1; k < 6; ++k) {  // exposures at 167..833 ms, sweeps from 37 ms every 100 ms
      frames.push_back(seq->frame(k, true));
      feats.push_back(features_of(*seq, frames.back()));
    }
    // The sequence's stamps are its true sweep starts + the clock offset;
    // `unsync` feeds the true stamps (a LiDAR on the cameras' clock).
    sim::SequenceOptions same_clock = o;
    same_clock.lidar_clock_offset_ns = 0;
    auto seq0 = sim::Sequence::create(same_clock);
    ASSERT_TRUE(seq0);
    const Errors sync = run(*seq0, frames, feats, Case::kSync);
    const Errors unsync = run(*seq0, frames, feats, Case::kUnsync);
    const Errors offset = run(*seq, frames, feats, Case::kOffset);
    const Errors corrected = run(*seq, frames, feats, Case::kCorrected);
    print("sync", seed, sync);
    print("unsync", seed, unsync);
    print("offset", seed, offset);
    print("corrected", seed, corrected);
    ASSERT_GT(unsync.with_depth, 300u);
    // Measured (seeds 3 / 8; before 2026-12-18): rel error median 0.024 / 0.025 %, p90 0.13 /
    // 0.10 % (sync 0.12 / 0.09 %), p99 3.1 / 1.6 % (sync 1.0 / 0.6 %: a
    // sweep up to 100 ms from the exposure sees edges from a LiDAR up to
    // 0.6 m away, so more wrong-surface picks at occlusions), RMSE 0.58 /
    // 0.52 m and max 12 / 17 m as in sync (0.69 / 0.44 m, 12 / 18 m: a few
    // features behind poles and silhouettes take the near surface).
    // Unsynchronised sweeps, de-skewed per point, are about as good as a
    // sweep centred on the exposure.
    EXPECT_LE(unsync.quantile(0.5), 0.0006);
    EXPECT_LE(unsync.quantile(0.9), 2.0 * sync.quantile(0.9));
    EXPECT_LE(unsync.quantile(0.99), 0.07);
    // Since the nearest-layer rule and the edge test (2026-12-18) the sync
    // case has almost no gross errors left (0 / 2 over 10 %, RMSE 0.017 /
    // 0.023 m, max 0.33 / 0.47 m; before 0.69 / 0.44 m and 12 / 18 m);
    // unsynchronised sweeps keep a few (7 / 4, RMSE 0.029 / 0.30 m, max
    // 0.48 / 14.5 m: seed 8 has one feature 14 m off).
    EXPECT_LE(unsync.rmse(), 0.6);
    EXPECT_LE(unsync.gross(), 15u);
    EXPECT_LE(sync.gross(), 5u);
    EXPECT_GE(unsync.with_depth, 0.95 * sync.with_depth);
    // A known offset corrected before registration: exactly the same depths.
    EXPECT_EQ(corrected.ranges, unsync.ranges);
    // Not corrected: 30 ms at 6 m/s moves the points by 18 cm (p90 1.9 / 0.67 %).
    EXPECT_GT(offset.quantile(0.9), 3.0 * unsync.quantile(0.9));
  }
}

}  // namespace
}  // namespace omnislam::depth
