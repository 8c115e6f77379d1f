// The flow prior ([K], TrackerConfig::flow_prior) against tracking from
// scratch on a simulated ladybug5 forward camera at 6 Hz (flows of tens of
// px): its tracks agree with the ground truth as well, and the
// forward-backward check it starts symmetrically still rejects tracks whose
// true match was replaced (a patch from elsewhere pasted over it).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "fusion/sim/presets.hpp"
#include "fusion/sim/sequence.hpp"
#include "fusion/tracking/tracker.hpp"

namespace omnislam::tracking {
namespace {

cv::Mat to_mat(const sim::GrayImage& img) {
  return cv::Mat(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data())).clone();
}

// Range continuous around (u, v) (not a silhouette, where the 3D point of a corner is ill-defined).
bool continuous_range(const sim::FloatImage& r, int u, int v) {
  const float c = r.at(u, v);
  if (!std::isfinite(c)) return false;
  for (int dv = -3; dv <= 3; ++dv)
    for (int du = -3; du <= 3; ++du) {
      const int x = u + du, y = v + dv;
      if (x < 0 || y < 0 || x >= r.width || y >= r.height) return false;
      const float q = r.at(x, y);
      if (!std::isfinite(q) || std::fabs(q - c) > 0.03f * c) return false;
    }
  return true;
}

struct Outcome {
  int checked = 0, within_1px = 0, beyond_3px = 0;  ///< (track, frame) pairs against GT
  int replaced = 0, replaced_kept = 0;              ///< tracks whose match was pasted over, and kept anyway
  int tracked = 0;
};

// Every frame from the third on: 10 % of the features with a GT point get a
// 41 x 41 patch from 200 px away pasted over their true position in the new
// image (their match no longer exists); a replaced feature that comes out
// tracked anyway is a kept wrong track.
struct SimFrames {
  Camera camera;
  std::vector<sim::Frame> frames;
};

// Rendered once for all tests: 12 frames, camera 0 at half size.
const SimFrames& sim_frames() {
  static const SimFrames s = [] {
    sim::SequenceOptions so;
    so.rig = *sim::make_preset("ladybug5", 0.5);
    so.rig.rig.lidar.reset();
    so.duration_s = 2.0;
    so.camera_rate_hz = 6.0;
    so.seed = 12;
    so.render.noise_sigma = 2.0;
    auto seq = sim::Sequence::create(so);
    EXPECT_TRUE(seq) << seq.message();
    SimFrames out{seq ? seq->rig().rig.cameras[0].camera : Camera(), {}};
    for (int k = 0; seq && k < std::min<int>(12, static_cast<int>(seq->frame_count())); ++k)
      out.frames.push_back(seq->frame(k, true));
    return out;
  }();
  return s;
}

Outcome run(const TrackerConfig& base, bool paste) {
  Outcome o;
  const SimFrames& sf = sim_frames();
  if (sf.frames.empty()) return o;
  const int camera = 0;
  const Camera& cam = sf.camera;
  TrackerConfig cfg = base;
  cfg.default_quota = 100000;
  auto tr = Tracker::create(cam, camera, cfg);
  EXPECT_TRUE(tr) << tr.message();
  if (!tr) return o;
  std::map<std::uint64_t, Eigen::Vector3d> p_world;
  std::mt19937 rng(7);
  for (std::size_t k = 0; k < sf.frames.size(); ++k) {
    const sim::Frame& f = sf.frames[k];
    cv::Mat img = to_mat(f.images[camera]);
    const Eigen::Isometry3d T_cam_world = f.T_world_cam[camera].inverse();
    std::map<std::uint64_t, cv::Point2d> pasted;  // feature -> where its match was pasted over
    if (paste && k >= 2) {
      const cv::Mat clean = img.clone();
      const cv::Rect full(0, 0, img.cols, img.rows);
      std::uniform_real_distribution<double> angle(0, 2 * M_PI);
      int i = 0;
      for (const Feature& x : tr->live_features()) {
        auto gt = p_world.find(x.id);
        Eigen::Vector2d uv;
        if (gt == p_world.end() || !cam.model().project(T_cam_world * gt->second, &uv)) continue;
        if (i++ % 10 != 0) continue;
        const double a = angle(rng);
        const cv::Rect dst(static_cast<int>(uv.x()) - 20, static_cast<int>(uv.y()) - 20, 41, 41);
        const cv::Rect src = dst + cv::Point(static_cast<int>(200 * std::cos(a)), static_cast<int>(200 * std::sin(a)));
        if ((dst & full) != dst || (src & full) != src) continue;
        clean(src).copyTo(img(dst));
        pasted[x.id] = cv::Point2d(uv.x(), uv.y());
      }
    }
    auto out = tr->process(img, f.stamp_ns);
    EXPECT_TRUE(out) << out.message();
    if (!out) return o;
    o.tracked += out->counts.tracked;
    for (const Feature& x : out->features) {
      if (x.age == 0) {
        const int u = static_cast<int>(x.u), v = static_cast<int>(x.v);
        if (continuous_range(f.ranges[camera], u, v))
          p_world[x.id] = f.T_world_cam[camera] * (f.ranges[camera].at(u, v) * x.bearing_cam.cast<double>());
        continue;
      }
      if (auto p = pasted.find(x.id); p != pasted.end()) {
        ++o.replaced_kept;  // wherever it ended: its true match is gone
        p_world.erase(x.id);  // its track is no longer a track of that point
        continue;
      }
      auto gt = p_world.find(x.id);
      Eigen::Vector2d uv;
      if (gt == p_world.end() || !cam.model().project(T_cam_world * gt->second, &uv)) continue;
      const double e = std::hypot(uv.x() - x.u, uv.y() - x.v);
      ++o.checked;
      o.within_1px += e <= 1.0;
      o.beyond_3px += e > 3.0;
    }
    o.replaced += static_cast<int>(pasted.size());
  }
  return o;
}

TrackerConfig with_prior(bool on) {
  TrackerConfig c;
  c.flow_prior = on;
  return c;
}

TEST(TrackerFlowPrior, TracksAgreeWithGroundTruthAsWellAsFromScratch) {
  const Outcome scratch = run(with_prior(false), false), prior = run(with_prior(true), false);
  std::printf("from scratch: %d tracked, %d/%d within 1 px, %d > 3 px; prior: %d tracked, %d/%d within 1 px, %d > 3 px\n",
              scratch.tracked, scratch.within_1px, scratch.checked, scratch.beyond_3px, prior.tracked,
              prior.within_1px, prior.checked, prior.beyond_3px);
  ASSERT_GT(scratch.checked, 300);
  ASSERT_GT(prior.checked, 300);
  const double f_scratch = static_cast<double>(scratch.within_1px) / scratch.checked;
  const double f_prior = static_cast<double>(prior.within_1px) / prior.checked;
  // Measured (levels 0): 623/747 (83.4 %) vs 610/755 (80.8 %) within 1 px, 14 vs 23 > 3 px, 1078 vs 1143 tracked.
  EXPECT_GE(f_prior, f_scratch - 0.02);
  EXPECT_LE(static_cast<double>(prior.beyond_3px) / prior.checked,
            1.1 * static_cast<double>(scratch.beyond_3px) / scratch.checked + 0.005);
  EXPECT_GE(prior.tracked, 0.9 * scratch.tracked);
}

TEST(TrackerFlowPrior, ConfigKeysAreReadAndValidated) {
  auto c = TrackerConfig::from_yaml("tracker: {flow_prior: false, flow_prior_levels: 2}", "test");
  ASSERT_TRUE(c) << c.message();
  EXPECT_FALSE(c->flow_prior);
  EXPECT_EQ(c->flow_prior_levels, 2);
  TrackerConfig bad;
  bad.flow_prior_levels = bad.pyramid_levels + 1;
  EXPECT_NE(bad.validate().message().find("tracker.flow_prior_levels"), std::string::npos);
  bad.flow_prior_levels = -1;
  EXPECT_NE(bad.validate().message().find("tracker.flow_prior_levels"), std::string::npos);
}

TEST(TrackerFlowPrior, CheckStillRejectsTracksWhoseMatchWasReplaced) {
  const Outcome scratch = run(with_prior(false), true), prior = run(with_prior(true), true);
  TrackerConfig no_check = with_prior(true);
  no_check.fb_threshold_px = 0;
  const Outcome unchecked = run(no_check, true);
  std::printf("replaced matches kept: from scratch %d/%d, prior %d/%d, prior without the check %d/%d\n",
              scratch.replaced_kept, scratch.replaced, prior.replaced_kept, prior.replaced, unchecked.replaced_kept,
              unchecked.replaced);
  // The test can tell: without the check (KLT status and RANSAC alone) more of them survive.
  EXPECT_GT(unchecked.replaced_kept, prior.replaced_kept);
  ASSERT_GT(prior.replaced, 50);
  ASSERT_GT(scratch.replaced, 50);
  EXPECT_LE(prior.replaced_kept, 0.1 * prior.replaced);
  EXPECT_LE(static_cast<double>(prior.replaced_kept) / prior.replaced,
            static_cast<double>(scratch.replaced_kept) / scratch.replaced + 0.03);
}

// deploy/tracker-realtime.yaml (the flow prior, an 11 px KLT window and at
// most 400 live features, for a full-size rig live on 2 cores) against the defaults: the file loads, and
// its tracks agree with the ground truth nearly as well and still lose the
// tracks whose match was replaced.
TEST(TrackerFlowPrior, TheRealtimeProfileTracksNearlyAsWellAsTheDefaults) {
  const std::string file = std::string(OMNISLAM_DEPLOY_DIR) + "/tracker-realtime.yaml";
  auto realtime = TrackerConfig::from_yaml_file(file);
  ASSERT_TRUE(realtime) << realtime.message();
  ASSERT_TRUE(realtime->flow_prior) << file << " is meant to turn the flow prior on";
  const Outcome def = run(TrackerConfig{}, false), rt = run(*realtime, false);
  const Outcome rt_paste = run(*realtime, true);
  std::printf("defaults: %d tracked, %d/%d within 1 px, %d > 3 px; realtime: %d tracked, %d/%d within 1 px, "
              "%d > 3 px, replaced matches kept %d/%d\n",
              def.tracked, def.within_1px, def.checked, def.beyond_3px, rt.tracked, rt.within_1px, rt.checked,
              rt.beyond_3px, rt_paste.replaced_kept, rt_paste.replaced);
  ASSERT_GT(def.checked, 300);
  ASSERT_GT(rt.checked, 300);
  ASSERT_GT(rt_paste.replaced, 50);
  const double f_def = static_cast<double>(def.within_1px) / def.checked;
  const double f_rt = static_cast<double>(rt.within_1px) / rt.checked;
  // Measured: 713/753 (94.7 %) vs 696/749 (92.9 %) within 1 px, 5 vs 12 > 3 px, 1084 vs 1138 tracked,
  // replaced matches kept 0/76 (the defaults keep 0/69); without the cap 709/755, 7 > 3 px, 1082, 0/60.
  EXPECT_GE(f_rt, f_def - 0.02);
  EXPECT_LE(static_cast<double>(rt.beyond_3px) / rt.checked,
            1.1 * static_cast<double>(def.beyond_3px) / def.checked + 0.005);
  EXPECT_GE(rt.tracked, 0.9 * def.tracked);
  EXPECT_LE(rt_paste.replaced_kept, 0.1 * rt_paste.replaced);
}

}  // namespace
}  // namespace omnislam::tracking

namespace omnislam::tracking {
namespace {

// Tracks carried into the frame after a gap: frames 0-4, then 6 on (one
// frame skipped, as a live input skips it when it cannot keep up, or a
// newest-wins reader drops it), returns counts.tracked at frame 6 and
// counts.tracked_in (the live features of frame 4).
std::pair<int, int> tracked_across_a_gap(const TrackerConfig& cfg) {
  const SimFrames& sf = sim_frames();
  auto tr = Tracker::create(sf.camera, 0, cfg);
  EXPECT_TRUE(tr) << tr.message();
  if (!tr || sf.frames.size() < 9) return {0, 0};
  std::pair<int, int> at_gap{0, 0};
  for (std::size_t k : {0u, 1u, 2u, 3u, 4u, 6u, 7u}) {
    auto out = tr->process(to_mat(sf.frames[k].images[0]), sf.frames[k].stamp_ns);
    EXPECT_TRUE(out) << out.message();
    if (!out) return {0, 0};
    if (k == 6) at_gap = {out->counts.tracked, out->counts.tracked_in};
  }
  return at_gap;
}

// The flow prior scales the last displacements by the ratio of the frame
// intervals: deploy/tracker-realtime.yaml (prior on the full image only)
// keeps its tracks across a skipped frame about as well as tracking from
// scratch on the pyramid (the reference), instead of losing most of them
// (its prediction would be half the motion).
TEST(TrackerFlowPrior, AFrameGapScalesThePrediction) {
  auto realtime = TrackerConfig::from_yaml_file(std::string(OMNISLAM_DEPLOY_DIR) + "/tracker-realtime.yaml");
  ASSERT_TRUE(realtime) << realtime.message();
  TrackerConfig scratch = *realtime;
  scratch.flow_prior = false;
  const auto [prior_tracked, prior_in] = tracked_across_a_gap(*realtime);
  const auto [scratch_tracked, scratch_in] = tracked_across_a_gap(scratch);
  std::printf("across a skipped frame: prior %d of %d tracked, from scratch %d of %d\n", prior_tracked, prior_in,
              scratch_tracked, scratch_in);
  // Measured: prior 77 of 183, from scratch 72 of 186; without the scaling the prior kept 21.
  ASSERT_GT(scratch_tracked, 50);
  EXPECT_GE(prior_tracked, 0.8 * scratch_tracked);
}

}  // namespace
}  // namespace omnislam::tracking
