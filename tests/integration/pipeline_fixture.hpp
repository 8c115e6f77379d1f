// Shared by the service-level integration tests: a short simulated sequence,
// the in-process reference run (services/pipeline), reading the poses a
// launched system recorded, and comparing the two exactly.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "common/core/subprocess.hpp"
#include "common/mcap/reader.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"
#include "common/transport/topics.hpp"
#include "services/pipeline/inprocess.hpp"

namespace omnislam::integration {

inline const std::string kDeploy = OMNISLAM_DEPLOY_DIR;

/// One pose as compared: the wire values, bit for bit.
struct PoseRecord {
  std::uint64_t frame_seq = 0;
  std::int64_t exposure_ns = 0;
  int state = 0;
  double t[3] = {0, 0, 0};
  double q[4] = {0, 0, 0, 0};  ///< w x y z
  std::uint32_t num_inliers = 0;
};

inline PoseRecord record_of(const msg::RigPose& p) {
  PoseRecord r;
  r.frame_seq = p.trace().frame_seq();
  r.exposure_ns = p.trace().exposure_ns();
  r.state = static_cast<int>(p.state());
  const auto& T = p.T_world_rig();
  r.t[0] = T.translation().x();
  r.t[1] = T.translation().y();
  r.t[2] = T.translation().z();
  r.q[0] = T.rotation().w();
  r.q[1] = T.rotation().x();
  r.q[2] = T.rotation().y();
  r.q[3] = T.rotation().z();
  r.num_inliers = p.num_inliers();
  return r;
}

/// A digest of every message between the stages, by (frame, topic): where
/// the services and the in-process run part ways, when they do.
using StageDigests = std::map<std::pair<std::uint64_t, std::string>, std::string>;

inline std::uint64_t fnv(std::uint64_t h, const void* p, std::size_t n) {
  const auto* b = static_cast<const std::uint8_t*>(p);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ULL;
  return h;
}
template <class T>
std::uint64_t fnv(std::uint64_t h, const T& v) { return fnv(h, &v, sizeof v); }

inline void digest(StageDigests& d, const msg::FeatureSet& m) {
  std::uint64_t h = 14695981039346656037ULL;
  for (const auto& f : m.features()) h = fnv(fnv(fnv(h, f.id()), f.u()), f.v());
  d[{m.trace().frame_seq(), topics::camera_features(m.camera_index())}] =
      "quota " + std::to_string(m.quota()) + ", " + std::to_string(m.features().size()) + " features, hash " +
      std::to_string(h);
}
inline void digest(StageDigests& d, const msg::DepthSet& m) {
  std::uint64_t h = 14695981039346656037ULL;
  int ok = 0;
  for (const auto& f : m.depths()) {
    h = fnv(fnv(fnv(h, f.feature_id()), f.range_m()), static_cast<int>(f.status()));
    ok += f.status() == msg::DEPTH_OK;
  }
  d[{m.trace().frame_seq(), topics::camera_depth(m.camera_index())}] =
      "scan " + std::to_string(m.scan_stamp_ns()) + ", " + std::to_string(ok) + " ok, hash " + std::to_string(h);
}
inline void digest(StageDigests& d, const msg::BudgetQuota& m) {
  std::string s;
  for (const auto& q : m.quotas()) s += std::to_string(q.camera_index()) + ":" + std::to_string(q.quota()) + " ";
  d[{m.trace().frame_seq(), topics::kBudgetQuota}] = s;
}
inline void digest(StageDigests& d, const msg::SelectedFeatures& m) {
  std::uint64_t h = 14695981039346656037ULL;
  for (const auto& o : m.observations()) h = fnv(fnv(h, o.feature_id()), o.range_m());
  d[{m.trace().frame_seq(), topics::kSelectedFeatures}] =
      std::to_string(m.observations().size()) + " observations, hash " + std::to_string(h);
}
inline void digest(StageDigests& d, const msg::TrackingFeedback& m) {
  d[{m.trace().frame_seq(), topics::kTrackingFeedback}] =
      std::to_string(m.inlier_ids().size()) + " inliers, " + std::to_string(m.outlier_ids().size()) + " outliers";
}

/// The taps that fill `d` from the in-process run.
inline pipeline::PipelineTaps taps_into(StageDigests& d) {
  pipeline::PipelineTaps t;
  t.features = [&d](const msg::FeatureSet& m) { digest(d, m); };
  t.depth = [&d](const msg::DepthSet& m) { digest(d, m); };
  t.quota = [&d](const msg::BudgetQuota& m) { digest(d, m); };
  t.selected = [&d](const msg::SelectedFeatures& m) { digest(d, m); };
  t.feedback = [&d](const msg::TrackingFeedback& m) { digest(d, m); };
  return t;
}

/// The same digests from a recording.
inline StageDigests recorded_digests(const std::string& mcap_path) {
  StageDigests d;
  auto r = mcap::Reader::open(mcap_path);
  if (!r.ok()) return d;
  while (true) {
    auto m = (*r)->next();
    if (!m.ok() || !*m) break;
    const auto& ch = (*r)->channels().at((*m)->channel_id);
    const std::string& t = ch.topic;
    auto take = [&](auto tag) {
      using T = decltype(tag);
      if (auto v = msg::decode<T>((*m)->data, t); v.ok()) digest(d, *v);
    };
    if (t.find("/features") != std::string::npos) take(msg::FeatureSet{});
    else if (t.find("/depth") != std::string::npos) take(msg::DepthSet{});
    else if (t == topics::kBudgetQuota) take(msg::BudgetQuota{});
    else if (t == topics::kSelectedFeatures) take(msg::SelectedFeatures{});
    else if (t == topics::kTrackingFeedback) take(msg::TrackingFeedback{});
  }
  return d;
}

/// "frame 1 omnislam/cam/3/features: quota 45, ... vs (in-process) ..." for the first differences.
inline std::string first_differences(const StageDigests& reference, const StageDigests& got, int max = 6) {
  std::string out;
  int n = 0;
  for (const auto& [key, ref] : reference) {
    auto it = got.find(key);
    const std::string g = it == got.end() ? "(missing)" : it->second;
    if (g == ref) continue;
    out += "  frame " + std::to_string(key.first) + " " + key.second + ": services [" + g + "] in-process [" + ref + "]\n";
    if (++n >= max) break;
  }
  return out.empty() ? "  every stage's messages agree" : out;
}

/// Renders a ladybug5 x0.25 sequence with LiDAR (once per path).
inline std::string simulate(const std::string& dir, double duration_s, int seed) {
  if (std::filesystem::exists(std::filesystem::path(dir) / "rig.yaml")) return dir;
  std::filesystem::remove_all(dir);
  Child sim({OMNISLAM_SIMULATE, "--preset", "ladybug5", "--scale", "0.25", "--duration", std::to_string(duration_s),
             "--trajectory", "loop", "--seed", std::to_string(seed), "--lidar-beams", "32", "--out", dir},
            {}, dir + ".log");
  EXPECT_EQ(sim.wait(std::chrono::seconds(600)), 0) << sim.output();
  return dir;
}

/// Frames of a sequence (rows of mav0/cam0/data.csv).
inline int frame_count(const std::string& dataset) {
  std::ifstream in(dataset + "/mav0/cam0/data.csv");
  int n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty() && line[0] != '#';
  return n;
}

/// The in-process reference: every pose by frame_seq (and, with `stages`, every stage's messages).
inline std::map<std::uint64_t, PoseRecord> reference_poses(const std::string& dataset, bool use_lidar = true,
                                                           StageDigests* stages = nullptr) {
  pipeline::PipelineOptions o;
  o.use_lidar = use_lidar;
  if (stages) o.taps = taps_into(*stages);
  auto r = pipeline::run_dataset(dataset, o);
  EXPECT_TRUE(r.ok()) << r.message();
  std::map<std::uint64_t, PoseRecord> out;
  if (r.ok())
    for (const auto& f : r->frames) out[f.frame_seq] = record_of(f.pose);
  return out;
}

/// Every RigPose in a recording, by frame_seq (a repeated frame: the last).
inline std::map<std::uint64_t, PoseRecord> recorded_poses(const std::string& mcap_path) {
  std::map<std::uint64_t, PoseRecord> out;
  auto r = mcap::Reader::open(mcap_path);
  EXPECT_TRUE(r.ok()) << r.message();
  if (!r.ok()) return out;
  while (true) {
    auto m = (*r)->next();
    EXPECT_TRUE(m.ok()) << m.message();
    if (!m.ok() || !*m) break;
    const auto& ch = (*r)->channels().at((*m)->channel_id);
    if (ch.topic != topics::kRigPose) continue;
    auto p = msg::decode<msg::RigPose>((*m)->data, ch.topic);
    EXPECT_TRUE(p.ok()) << p.message();
    if (p.ok()) out[p->trace().frame_seq()] = record_of(*p);
  }
  return out;
}

/// Exact comparison; returns the number of frames that differ (and reports the first few).
inline int compare_exactly(const std::map<std::uint64_t, PoseRecord>& reference,
                           const std::map<std::uint64_t, PoseRecord>& got, const std::string& what) {
  int differ = 0;
  for (const auto& [k, ref] : reference) {
    auto it = got.find(k);
    if (it == got.end()) {
      if (++differ <= 5) ADD_FAILURE() << what << ": no pose for frame " << k;
      continue;
    }
    const PoseRecord& g = it->second;
    bool same = g.exposure_ns == ref.exposure_ns && g.state == ref.state && g.num_inliers == ref.num_inliers;
    for (int i = 0; i < 3; ++i) same &= g.t[i] == ref.t[i];
    for (int i = 0; i < 4; ++i) same &= g.q[i] == ref.q[i];
    if (!same && ++differ <= 5) {
      ADD_FAILURE() << what << ": frame " << k << " differs: state " << g.state << " vs " << ref.state
                    << ", inliers " << g.num_inliers << " vs " << ref.num_inliers << ", t (" << g.t[0] << ", "
                    << g.t[1] << ", " << g.t[2] << ") vs (" << ref.t[0] << ", " << ref.t[1] << ", " << ref.t[2]
                    << ")";
    }
  }
  if (got.size() != reference.size())
    ADD_FAILURE() << what << ": " << got.size() << " poses, the reference has " << reference.size();
  return differ;
}

}  // namespace omnislam::integration
