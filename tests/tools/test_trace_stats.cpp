// omnislam-trace-stats on a hand-made recording with known Trace stamps:
// the percentiles, per-stage and per-camera latencies, the sustained rate and
// the delivered/missing counts it prints are exactly those computed here
// independently (sorted copies indexed by integer nearest rank).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/core/subprocess.hpp"
#include "common/dataset/contract_mcap.hpp"
#include "common/msg/trace.hpp"
#include "common/transport/topics.hpp"

using namespace omnislam;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("omnislam_test_trace_stats_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Nearest rank with integers only: index ceil(p * n / 100) - 1.
std::int64_t rank(std::vector<std::int64_t> v, int p) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  const std::size_t r = std::max<std::size_t>(1, (static_cast<std::size_t>(p) * n + 99) / 100);
  return v[r - 1];
}

void expect_stats(const nlohmann::json& j, const std::vector<std::int64_t>& v, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(j.at("n").get<std::size_t>(), v.size());
  EXPECT_EQ(j.at("p50_ns").get<std::int64_t>(), rank(v, 50));
  EXPECT_EQ(j.at("p90_ns").get<std::int64_t>(), rank(v, 90));
  EXPECT_EQ(j.at("p99_ns").get<std::int64_t>(), rank(v, 99));
  EXPECT_EQ(j.at("max_ns").get<std::int64_t>(), *std::max_element(v.begin(), v.end()));
}

msg::Trace trace(std::uint64_t k, std::vector<std::pair<std::string, std::int64_t>> stages) {
  msg::Trace t;
  t.exposure_ns(1'000'000'000LL + static_cast<std::int64_t>(k) * 166'666'667LL);  // data time: never used
  t.frame_seq(k);
  for (const auto& [name, ns] : stages) msg::add_stage(t, name, ns);
  return t;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST(TraceStats, PercentilesStagesAndCountsAreExact) {
  const fs::path dir = temp_dir("exact");
  const fs::path rec = dir / "run.mcap";
  constexpr int kFrames = 37, kCameras = 2;
  const std::uint64_t kNoPose = 11, kDuplicate = 20;
  std::mt19937_64 rng(42);
  auto ms_jitter = [&](std::int64_t lo_us, std::int64_t hi_us) {
    return std::uniform_int_distribution<std::int64_t>(lo_us, hi_us)(rng) * 1000 + static_cast<std::int64_t>(rng() % 1000);
  };
  std::vector<std::int64_t> e2e, tracker, depth, budget, optimiser, spread, between, pose_ns, first_pub;
  std::vector<std::vector<std::int64_t>> cam_tracker(kCameras), cam_depth(kCameras);
  std::vector<std::uint64_t> posed;  // frame_seq of each pose, in order
  std::vector<int> slowest;          // the camera whose FeatureSet came last
  std::vector<std::vector<std::int64_t>> cam_pub(kCameras);  // by frame_seq
  {
    auto w = dataset::ContractMcapWriter::open(rec.string());
    ASSERT_TRUE(w.ok()) << w.message();
    std::int64_t t = 1'700'000'000'000'000'000LL;  // wall clock [ns]
    std::int64_t prev_pose = 0;
    for (std::uint64_t k = 0; k < kFrames; ++k) {
      t += ms_jitter(5'000, 60'000);
      std::int64_t pub[kCameras], trk[kCameras], dep[kCameras];
      for (int c = 0; c < kCameras; ++c) {
        pub[c] = t + c * ms_jitter(100, 9'000);
        trk[c] = pub[c] + ms_jitter(10'000, 200'000);
        dep[c] = trk[c] + ms_jitter(100, 8'000);
        cam_tracker[c].push_back(trk[c] - pub[c]);
        cam_pub[c].push_back(pub[c]);
        cam_depth[c].push_back(dep[c] - trk[c]);
        msg::FeatureSet fs;
        fs.camera_index(c);
        fs.trace(trace(k, {{"replayer", pub[c]}, {"tracker" + std::to_string(c), trk[c]}}));
        ASSERT_TRUE((*w)->write(topics::camera_features(c), fs, static_cast<std::uint64_t>(trk[c])).ok());
        msg::DepthSet ds;
        ds.camera_index(c);
        ds.trace(trace(k, {{"replayer", pub[c]}, {"tracker" + std::to_string(c), trk[c]}, {"depth", dep[c]}}));
        ASSERT_TRUE((*w)->write(topics::camera_depth(c), ds, static_cast<std::uint64_t>(dep[c])).ok());
        msg::Image im;  // counted, not decoded
        im.camera_index(c);
        im.trace(trace(k, {{"replayer", pub[c]}}));
        ASSERT_TRUE((*w)->write(topics::camera_image(c), im, static_cast<std::uint64_t>(pub[c])).ok());
      }
      first_pub.push_back(std::min(pub[0], pub[1]));  // every frame has FeatureSets, also the one without a pose
      const std::int64_t last_trk = std::max(trk[0], trk[1]), last_dep = std::max(dep[0], dep[1]);
      const std::int64_t bud = last_dep + ms_jitter(100, 3'000);
      const std::int64_t pose = bud + ms_jitter(1'000, 40'000);
      t = pose;
      if (k == kNoPose) {
        prev_pose = 0;  // no pose: frame k+1 has no "between frames" sample
        continue;
      }
      // The budget manager took camera 0's trace: the RigPose carries its stamps.
      msg::RigPose p;
      p.state(k < 2 ? msg::TRACKING_INITIALISING : msg::TRACKING_METRIC);
      p.trace(trace(k, {{"replayer", pub[0]}, {"tracker0", trk[0]}, {"budget", bud}, {"optimiser", pose}}));
      ASSERT_TRUE((*w)->write(topics::kRigPose, p, static_cast<std::uint64_t>(pose)).ok());
      if (k == kDuplicate) {  // a second pose for the frame (a restarted optimiser): ignored
        msg::RigPose dup = p;
        dup.trace(trace(k, {{"replayer", pub[0]}, {"budget", bud}, {"optimiser", pose + 999'999'999}}));
        ASSERT_TRUE((*w)->write(topics::kRigPose, dup, static_cast<std::uint64_t>(pose + 1)).ok());
      }
      posed.push_back(k);
      slowest.push_back(trk[1] > trk[0] ? 1 : 0);
      e2e.push_back(pose - pub[0]);
      tracker.push_back(last_trk - pub[0]);
      depth.push_back(last_dep - last_trk);
      budget.push_back(bud - last_dep);
      optimiser.push_back(pose - bud);
      spread.push_back(std::max(pub[0], pub[1]) - std::min(pub[0], pub[1]));
      if (prev_pose) between.push_back(pub[0] - prev_pose);
      prev_pose = pose;
      pose_ns.push_back(pose);
    }
    ASSERT_TRUE((*w)->close().ok());
  }
  const fs::path json = dir / "stats.json", log = dir / "out.txt";
  Child child({OMNISLAM_TRACE_STATS, rec.string(), "--json", json.string(), "--frames"}, {}, log.string());
  ASSERT_TRUE(child.started());
  ASSERT_EQ(child.wait(std::chrono::seconds(30)), 0) << slurp(log);
  const auto j = nlohmann::json::parse(slurp(json));

  EXPECT_EQ(j.at("frames_published").get<int>(), kFrames);
  EXPECT_EQ(j.at("frames_published_from").get<std::string>(), "images");
  EXPECT_EQ(j.at("poses_delivered").get<int>(), kFrames - 1);
  EXPECT_EQ(j.at("duplicate_poses").get<int>(), 1);
  EXPECT_EQ(j.at("missing_frames"), nlohmann::json::array({kNoPose}));
  EXPECT_EQ(j.at("poses_by_state").at("initialising").get<int>(), 2);
  EXPECT_EQ(j.at("poses_by_state").at("metric").get<int>(), kFrames - 3);
  const double span_s = static_cast<double>(pose_ns.back() - pose_ns.front()) * 1e-9;
  EXPECT_NEAR(j.at("sustained_hz").get<double>(), static_cast<double>(pose_ns.size() - 1) / span_s, 1e-9);

  const double pub_span_s = static_cast<double>(first_pub.back() - first_pub.front()) * 1e-9;
  EXPECT_NEAR(j.at("publish_hz").get<double>(), static_cast<double>(kFrames - 1) / pub_span_s, 1e-9);

  expect_stats(j.at("end_to_end"), e2e, "end to end");
  expect_stats(j.at("stages").at("tracker"), tracker, "tracker");
  expect_stats(j.at("stages").at("depth"), depth, "depth");
  expect_stats(j.at("stages").at("budget"), budget, "budget");
  expect_stats(j.at("stages").at("optimiser"), optimiser, "optimiser");
  expect_stats(j.at("publish_spread"), spread, "publish spread");
  expect_stats(j.at("between_frames"), between, "between frames");
  ASSERT_EQ(j.at("cameras").size(), static_cast<std::size_t>(kCameras));
  for (int c = 0; c < kCameras; ++c) {
    expect_stats(j.at("cameras")[c].at("tracker"), cam_tracker[c], "camera tracker " + std::to_string(c));
    expect_stats(j.at("cameras")[c].at("depth"), cam_depth[c], "camera depth " + std::to_string(c));
  }
  // The stages of one frame add up to its end-to-end latency.
  for (std::size_t i = 0; i < e2e.size(); ++i)
    EXPECT_EQ(tracker[i] + depth[i] + budget[i] + optimiser[i], e2e[i]);
  // Frame by frame: the same figures for every posed frame, in frame_seq order.
  const auto& rows = j.at("frames");
  ASSERT_EQ(rows.size(), posed.size());
  for (std::size_t i = 0; i < posed.size(); ++i) {
    const auto& f = rows[i];
    EXPECT_EQ(f.at("frame_seq").get<std::uint64_t>(), posed[i]);
    EXPECT_EQ(f.at("end_to_end_ns").get<std::int64_t>(), e2e[i]) << posed[i];
    EXPECT_EQ(f.at("tracker_ns").get<std::int64_t>(), tracker[i]) << posed[i];
    EXPECT_EQ(f.at("depth_ns").get<std::int64_t>(), depth[i]) << posed[i];
    EXPECT_EQ(f.at("budget_ns").get<std::int64_t>(), budget[i]) << posed[i];
    EXPECT_EQ(f.at("optimiser_ns").get<std::int64_t>(), optimiser[i]) << posed[i];
    EXPECT_EQ(f.at("spread_ns").get<std::int64_t>(), spread[i]) << posed[i];
    EXPECT_EQ(f.at("slowest_camera").get<int>(), slowest[i]) << posed[i];
    const std::int64_t first = std::min(cam_pub[0][posed[i]], cam_pub[1][posed[i]]);
    for (int c = 0; c < kCameras; ++c) {
      const std::string key = std::to_string(c);
      EXPECT_EQ(f.at("camera_tracker_ns").at(key).get<std::int64_t>(), cam_tracker[c][posed[i]]) << posed[i];
      EXPECT_EQ(f.at("camera_published_after_ns").at(key).get<std::int64_t>(), cam_pub[c][posed[i]] - first)
          << posed[i];
    }
  }

  // The table prints the same numbers (ms, 3 decimals).
  const std::string table = slurp(log);
  char p99[32];
  std::snprintf(p99, sizeof p99, "%.3f", static_cast<double>(rank(e2e, 99)) * 1e-6);
  EXPECT_NE(table.find("poses delivered: 36 of 37 frames published (from images), 1 duplicate"), std::string::npos)
      << table;
  EXPECT_NE(table.find(p99), std::string::npos) << table;
  EXPECT_NE(table.find("missing frame_seq: 11"), std::string::npos) << table;
  // --frames: one line per posed frame after the header, the worst one as in the JSON.
  const auto worst = static_cast<std::size_t>(std::max_element(e2e.begin(), e2e.end()) - e2e.begin());
  char line[64];
  std::snprintf(line, sizeof line, "%9llu   %10.1f", static_cast<unsigned long long>(posed[worst]),
                static_cast<double>(e2e[worst]) * 1e-6);
  EXPECT_NE(table.find(line), std::string::npos) << table;
  EXPECT_EQ(table.find("\n       11  "), std::string::npos) << "frame 11 has no pose:\n" << table;
}

TEST(TraceStats, WithoutFeatureSetsOnlyEndToEndAndTheOptionCount) {
  const fs::path dir = temp_dir("poses_only");
  const fs::path rec = dir / "run.mcap";
  std::vector<std::int64_t> e2e;
  {
    auto w = dataset::ContractMcapWriter::open(rec.string());
    ASSERT_TRUE(w.ok()) << w.message();
    for (std::uint64_t k = 0; k < 5; ++k) {
      const std::int64_t pub = 1'000'000'000LL * static_cast<std::int64_t>(k + 1);
      const std::int64_t lat = 7'000'000LL * static_cast<std::int64_t>(5 - k) + 123;
      msg::RigPose p;
      p.state(msg::TRACKING_METRIC);
      p.trace(trace(k, {{"replayer", pub}, {"budget", pub + lat / 2}, {"optimiser", pub + lat}}));
      ASSERT_TRUE((*w)->write(topics::kRigPose, p, static_cast<std::uint64_t>(pub + lat)).ok());
      e2e.push_back(lat);
    }
    ASSERT_TRUE((*w)->close().ok());
  }
  const fs::path json = dir / "stats.json", log = dir / "out.txt";
  Child child({OMNISLAM_TRACE_STATS, rec.string(), "--frames-published", "8", "--json", json.string()}, {}, log.string());
  ASSERT_EQ(child.wait(std::chrono::seconds(30)), 0) << slurp(log);
  const auto j = nlohmann::json::parse(slurp(json));
  EXPECT_EQ(j.at("frames_published").get<int>(), 8);
  EXPECT_EQ(j.at("missing_frames"), nlohmann::json::array({5, 6, 7}));
  EXPECT_NEAR(j.at("publish_hz").get<double>(), 1.0, 1e-12);  // frames 0..4 published 1 s apart
  expect_stats(j.at("end_to_end"), e2e, "end to end");
  EXPECT_EQ(j.at("stages").at("tracker").at("n").get<int>(), 0);
  EXPECT_FALSE(j.at("stages").contains("depth"));
  EXPECT_EQ(j.at("stages").at("optimiser").at("n").get<int>(), 5);
  EXPECT_EQ(j.at("cameras").size(), 0u);

  // --warmup 2: frames 0 and 1 leave the latency figures, not the counts.
  Child warm({OMNISLAM_TRACE_STATS, rec.string(), "--warmup", "2", "--json", json.string()}, {}, log.string());
  ASSERT_EQ(warm.wait(std::chrono::seconds(30)), 0) << slurp(log);
  const auto w = nlohmann::json::parse(slurp(json));
  EXPECT_EQ(w.at("poses_delivered").get<int>(), 5);
  EXPECT_EQ(w.at("warmup_frames").get<int>(), 2);
  expect_stats(w.at("end_to_end"), std::vector<std::int64_t>(e2e.begin() + 2, e2e.end()), "end to end after warm-up");
}

TEST(TraceStats, ARecordingWithoutPosesIsAClearError) {
  const fs::path dir = temp_dir("no_poses");
  const fs::path rec = dir / "run.mcap";
  {
    auto w = dataset::ContractMcapWriter::open(rec.string());
    ASSERT_TRUE(w.ok());
    msg::FeatureSet fs;
    ASSERT_TRUE((*w)->write(topics::camera_features(0), fs, 1).ok());
    ASSERT_TRUE((*w)->close().ok());
  }
  const fs::path log = dir / "out.txt";
  Child child({OMNISLAM_TRACE_STATS, rec.string()}, {}, log.string());
  EXPECT_EQ(child.wait(std::chrono::seconds(30)), 1);
  EXPECT_NE(slurp(log).find("no RigPose on omnislam/rig/pose"), std::string::npos) << slurp(log);
}
