// BudgetNode in-process: frame assembly (complete, incomplete after the wait,
// stamp order, late and duplicate inputs), the output messages field by field
// against their inputs, feedback waiting, bad input (NaN bearings, DepthSet
// size mismatch, unknown camera, bad depth), B = 0, rig changes, a camera
// that goes black, determinism, and a random-garbage run.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "tests/budget/node_fixture.hpp"

namespace omnislam::budget {
namespace {

using namespace testing;
constexpr double kHalfFov = 65 * M_PI / 180;

struct Frame {
  std::vector<CameraCandidates> cams;
  std::vector<msg::FeatureSet> fs;
  std::vector<msg::DepthSet> ds;
};

Frame make_frame(int n, int k, std::uint64_t seed = 1, std::size_t max_count = 400) {
  static std::map<std::uint64_t, std::vector<ScenePoint>> scenes;
  auto& pts = scenes[seed];
  if (pts.empty()) pts = scene(3000, seed);
  const auto T = ring_rig(n);
  Frame f;
  for (int c = 0; c < n; ++c) {
    f.cams.push_back(observe(pts, T[c], c, kHalfFov, static_cast<std::uint32_t>(k), max_count));
    f.fs.push_back(feature_set(f.cams.back(), c, kT0 + k * kFrameNs, static_cast<std::uint32_t>(k)));
    f.ds.push_back(depth_set(f.cams.back(), c, kT0 + k * kFrameNs, static_cast<std::uint32_t>(k)));
  }
  return f;
}

BudgetNode make_node(RecordingSink& rec, int n, bool lidar = true, BudgetNode::Options o = {}) {
  BudgetNode node(o, rec.sink());
  EXPECT_TRUE(node.set_rig(make_rig(n, lidar)).ok());
  return node;
}

/// Feeds a whole frame; returns everything emitted.
std::vector<BudgetOutput> feed(BudgetNode& node, const Frame& f, TimeNs now, bool depth = true) {
  std::vector<BudgetOutput> out;
  for (const auto& m : f.fs)
    for (auto& o : node.on_features(m, now)) out.push_back(std::move(o));
  if (depth)
    for (const auto& m : f.ds)
      for (auto& o : node.on_depth(m, now)) out.push_back(std::move(o));
  return out;
}

void expect_consistent(const BudgetOutput& o, const Frame& f, std::uint32_t budget, bool depth_expected) {
  // Every observation is one of the inputs, fields carried over; depth from the DepthSet.
  std::map<std::uint64_t, std::pair<int, int>> where;
  for (int c = 0; c < static_cast<int>(f.fs.size()); ++c)
    for (int i = 0; i < static_cast<int>(f.fs[c].features().size()); ++i) where[f.fs[c].features()[i].id()] = {c, i};
  std::map<std::uint32_t, std::uint32_t> per_camera;
  std::set<std::uint64_t> ids;
  for (const auto& ob : o.selected.observations()) {
    ASSERT_TRUE(where.count(ob.feature_id())) << ob.feature_id();
    EXPECT_TRUE(ids.insert(ob.feature_id()).second) << "twice";
    const auto [c, i] = where[ob.feature_id()];
    const auto& ft = f.fs[c].features()[i];
    EXPECT_EQ(ob.camera_index(), static_cast<std::uint32_t>(c));
    EXPECT_EQ(ob.u(), ft.u());
    EXPECT_EQ(ob.v(), ft.v());
    EXPECT_EQ(ob.bearing_cam(), ft.bearing_cam());
    EXPECT_EQ(ob.age(), ft.age());
    EXPECT_EQ(ob.score(), ft.score());
    EXPECT_EQ(ob.descriptor(), ft.descriptor());
    if (depth_expected) {
      const auto& d = f.ds[c].depths()[i];
      EXPECT_EQ(ob.depth_status(), d.status());
      EXPECT_EQ(ob.range_m(), d.status() == msg::DEPTH_OK ? d.range_m() : 0.0f);
      EXPECT_EQ(ob.range_sigma_m(), d.status() == msg::DEPTH_OK ? d.sigma_m() : 0.0f);
    }
    ++per_camera[ob.camera_index()];
  }
  // Sorted by camera, then id.
  for (std::size_t j = 1; j < o.selected.observations().size(); ++j) {
    const auto& a = o.selected.observations()[j - 1];
    const auto& b = o.selected.observations()[j];
    EXPECT_TRUE(a.camera_index() < b.camera_index() || (a.camera_index() == b.camera_index() && a.feature_id() < b.feature_id()));
  }
  ASSERT_EQ(o.quota.quotas().size(), f.fs.size());
  std::uint64_t qsum = 0;
  for (std::size_t c = 0; c < o.quota.quotas().size(); ++c) {
    const auto& q = o.quota.quotas()[c];
    EXPECT_EQ(q.camera_index(), c);
    EXPECT_EQ(q.selected(), per_camera[static_cast<std::uint32_t>(c)]);
    qsum += q.quota();
  }
  EXPECT_EQ(o.quota.total_budget(), budget);
  if (budget > 0) {
    EXPECT_LE(qsum, budget);
    EXPECT_LE(o.selected.observations().size(), budget);
  }
  EXPECT_EQ(o.quota.trace().exposure_ns(), o.selected.trace().exposure_ns());
}

TEST(BudgetNode, CompleteFrameIsEmittedWithItsFieldsCarriedOver) {
  RecordingSink rec;
  BudgetNode node = make_node(rec, 3);
  const Frame f = make_frame(3, 4);
  // Nothing until the last DepthSet.
  for (const auto& m : f.fs) EXPECT_TRUE(node.on_features(m, 0).empty());
  for (int c = 0; c < 2; ++c) EXPECT_TRUE(node.on_depth(f.ds[c], 0).empty());
  auto out = node.on_depth(f.ds[2], 0);
  ASSERT_EQ(out.size(), 1u);
  const BudgetOutput& o = out[0];
  EXPECT_EQ(o.selected.num_cameras_in_frame(), 3u);
  EXPECT_EQ(o.selected.trace().exposure_ns(), f.fs[0].trace().exposure_ns());
  EXPECT_EQ(o.selected.trace().frame_seq(), 4u);
  ASSERT_EQ(o.selected.trace().stages().size(), 2u);
  EXPECT_EQ(o.selected.trace().stages()[0].stage().to_string(), "tracker0");
  EXPECT_EQ(o.selected.trace().stages()[1].stage().to_string(), "budget");
  expect_consistent(o, f, 600, true);
  EXPECT_EQ(o.selected.observations().size(), 600u);
  int ok = 0;
  for (const auto& ob : o.selected.observations()) ok += ob.depth_status() == msg::DEPTH_OK;
  EXPECT_GT(ok, 200);
  EXPECT_EQ(rec["frames_out"], 1u);
  EXPECT_EQ(rec["frames_incomplete"], 0u);
  EXPECT_EQ(rec["feature_sets_in"], 3u);
  EXPECT_EQ(rec["depth_sets_in"], 3u);
  EXPECT_EQ(rec["features_selected"], 600u);
  EXPECT_EQ(rec.gauges["last_selected"], 600u);
  EXPECT_EQ(rec.gauges["last_cameras_in_frame"], 3u);
  // The node's own totals equal what the sink added up.
  for (const auto& [name, total] : node.counters()) EXPECT_EQ(rec[name], total) << name;
  EXPECT_TRUE(rec.warnings.empty()) << rec.warnings[0];
  EXPECT_EQ(node.waiting(), 0u);
}

TEST(BudgetNode, RigWithoutLidarNeedsNoDepth) {
  RecordingSink rec;
  BudgetNode node = make_node(rec, 2, false);
  const Frame f = make_frame(2, 1);
  auto out = feed(node, f, 0, false);
  ASSERT_EQ(out.size(), 1u);
  for (const auto& ob : out[0].selected.observations()) {
    EXPECT_EQ(ob.depth_status(), msg::DEPTH_NO_RETURN);
    EXPECT_EQ(ob.range_m(), 0.0f);
  }
  expect_consistent(out[0], f, 600, false);
  // expect_depth off: a rig with LiDAR does not wait for depth either.
  BudgetNode::Options o;
  o.expect_depth = false;
  BudgetNode n2 = make_node(rec, 2, true, o);
  EXPECT_EQ(feed(n2, f, 0, false).size(), 1u);
}

TEST(BudgetNode, IncompleteFrameWaitsThenGoesOutInStampOrder) {
  RecordingSink rec;
  BudgetNode::Options fixed;
  fixed.adaptive_wait = false;  // exactly frame_wait_ns (150 ms)
  BudgetNode node = make_node(rec, 3, true, fixed);
  const Frame a = make_frame(3, 1), b = make_frame(3, 2);
  const TimeNs t = 1'000'000'000;
  // Frame a lacks camera 2's FeatureSet; frame b is complete but must wait for a.
  for (int c = 0; c < 2; ++c) EXPECT_TRUE(node.on_features(a.fs[c], t).empty());
  for (int c = 0; c < 3; ++c) EXPECT_TRUE(node.on_depth(a.ds[c], t).empty());
  EXPECT_TRUE(feed(node, b, t + 10'000'000).empty());
  EXPECT_TRUE(node.poll(t + 149'000'000).empty());
  auto out = node.poll(t + 150'000'000);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].selected.trace().exposure_ns(), a.fs[0].trace().exposure_ns());
  EXPECT_EQ(out[1].selected.trace().exposure_ns(), b.fs[0].trace().exposure_ns());
  EXPECT_EQ(out[0].selected.num_cameras_in_frame(), 2u);
  EXPECT_EQ(out[1].selected.num_cameras_in_frame(), 3u);
  for (const auto& ob : out[0].selected.observations()) EXPECT_NE(ob.camera_index(), 2u);
  ASSERT_EQ(out[0].quota.quotas().size(), 3u);  // every rig camera, also the absent one
  EXPECT_EQ(rec["frames_incomplete"], 1u);
  EXPECT_EQ(rec["frames_out"], 2u);
  // Late: camera 2's set for frame a now, and again frame b's.
  EXPECT_TRUE(node.on_features(a.fs[2], t + 200'000'000).empty());
  EXPECT_TRUE(node.on_depth(b.ds[0], t + 200'000'000).empty());
  EXPECT_EQ(rec["late_inputs"], 2u);
  EXPECT_TRUE(rec.warned("omnislam/cam/2/features: frame 1")) << rec.warnings.back();
  EXPECT_EQ(node.waiting(), 0u);
}

// Frame k's inputs from `cameras`, camera c arriving at t + delay_ms[c]
// (no depth); polls every millisecond up to t + until_ms. Returns what was
// emitted with the time it was emitted.
std::vector<std::pair<TimeNs, BudgetOutput>> play(BudgetNode& node, const Frame& f, TimeNs t,
                                                  const std::vector<int>& delay_ms, int until_ms) {
  std::vector<std::pair<TimeNs, BudgetOutput>> out;
  for (int ms = 0; ms <= until_ms; ++ms) {
    const TimeNs now = t + ms * 1'000'000LL;
    for (std::size_t c = 0; c < delay_ms.size(); ++c)
      if (delay_ms[c] == ms)
        for (auto& o : node.on_features(f.fs[c], now)) out.push_back({now, std::move(o)});
    for (auto& o : node.poll(now)) out.push_back({now, std::move(o)});
  }
  return out;
}

TEST(BudgetNode, AdaptiveWaitFollowsTheSlowestCamera) {
  // Full-size trackers on a loaded machine: camera 2 answers 300 ms after camera 0.
  const std::vector<int> slow = {0, 100, 300};
  const TimeNs t0 = 10'000'000'000;
  RecordingSink rec, rec_fixed;
  BudgetNode node = make_node(rec, 3, false);  // adaptive (the default)
  BudgetNode::Options fixed;
  fixed.adaptive_wait = false;
  BudgetNode node_fixed = make_node(rec_fixed, 3, false, fixed);
  for (int k = 0; k < 6; ++k) {
    const Frame f = make_frame(3, k);
    const TimeNs t = t0 + k * 400'000'000LL;
    auto a = play(node, f, t, slow, 399);
    ASSERT_EQ(a.size(), 1u) << "frame " << k;
    EXPECT_EQ(a[0].second.selected.num_cameras_in_frame(), 3u) << "frame " << k;
    EXPECT_EQ(a[0].first, t + 300'000'000) << "frame " << k;  // out when complete, not later
    // The fixed 150 ms wait cuts every frame short: what the adaptive wait is for.
    auto b = play(node_fixed, f, t, slow, 399);
    ASSERT_EQ(b.size(), 1u);
    EXPECT_EQ(b[0].second.selected.num_cameras_in_frame(), 2u);
  }
  EXPECT_EQ(rec["frames_incomplete"], 0u);
  EXPECT_EQ(rec["late_inputs"], 0u);
  EXPECT_EQ(rec_fixed["frames_incomplete"], 6u);
  EXPECT_EQ(rec_fixed["late_inputs"], 6u);
  // Wait = 2 x the longest assembly time (300 ms), within [150 ms, 1 s].
  EXPECT_EQ(node.frame_wait_now_ns(), 600'000'000);
  EXPECT_EQ(rec.gauges["frame_wait_ms"], 600u);

  // Camera 2 is gone: each frame goes out 600 ms after its first input with
  // cameras 0 and 1, and the warning names camera 2.
  const Frame f6 = make_frame(3, 6);
  const TimeNs t6 = t0 + 6 * 400'000'000LL;
  auto c = play(node, f6, t6, {0, 100, -1}, 700);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].first, t6 + 600'000'000);
  EXPECT_EQ(c[0].second.selected.num_cameras_in_frame(), 2u);
  EXPECT_EQ(rec["frames_incomplete"], 1u);
  EXPECT_TRUE(rec.warned("camera 2 (no FeatureSet, 1 frames so far)")) << rec.warnings.back();

  // Fast again: once the slow frames have left the window the wait is back at the floor.
  for (int k = 7; k < 7 + static_cast<int>(BudgetNode::kAssemblyWindow); ++k) {
    auto d = play(node, make_frame(3, k), t0 + k * 400'000'000LL, {0, 10, 20}, 399);
    ASSERT_EQ(d.size(), 1u);
  }
  EXPECT_EQ(node.frame_wait_now_ns(), 150'000'000);
}

TEST(BudgetNode, AdaptiveWaitLearnsFromLateInputs) {
  RecordingSink rec;
  BudgetNode node = make_node(rec, 3, false);
  const TimeNs t0 = 10'000'000'000;
  for (int k = 0; k < 3; ++k) ASSERT_EQ(play(node, make_frame(3, k), t0 + k * 400'000'000LL, {0, 5, 10}, 399).size(), 1u);
  ASSERT_EQ(node.frame_wait_now_ns(), 150'000'000);  // the floor
  // Camera 2 suddenly needs 400 ms: this frame is cut at 150 ms, its input is late...
  const TimeNs t3 = t0 + 3 * 400'000'000LL;
  auto a = play(node, make_frame(3, 3), t3, {0, 5, 400}, 420);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].first, t3 + 150'000'000);
  EXPECT_EQ(rec["late_inputs"], 1u);
  // ... and the next waits long enough (2 x 400 ms).
  EXPECT_EQ(node.frame_wait_now_ns(), 800'000'000);
  const TimeNs t4 = t0 + 4 * 400'000'000LL + 500'000'000;
  auto b = play(node, make_frame(3, 4), t4, {0, 5, 400}, 820);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].second.selected.num_cameras_in_frame(), 3u);
  EXPECT_EQ(b[0].first, t4 + 400'000'000);
  EXPECT_EQ(rec["late_inputs"], 1u);
  EXPECT_EQ(rec["frames_incomplete"], 1u);
}

// A rig camera that never sends (a camera in rig.yaml without data, a dead
// tracker): the first silent_after_frames frames wait the whole wait for
// it, then frames go out as soon as the others are in, with one warning
// naming it; when it sends again, frames wait for it again. The same for a
// camera whose DepthSets stop.
TEST(BudgetNode, ASilentCameraIsNotWaitedForAfterAFewFrames) {
  RecordingSink rec;
  BudgetNode node = make_node(rec, 3, false);  // adaptive wait: 1 s before the first frame
  const TimeNs t0 = 10'000'000'000;
  std::vector<TimeNs> out_after;
  for (int k = 0; k < 8; ++k) {
    const TimeNs t = t0 + k * 2'000'000'000LL;
    auto a = play(node, make_frame(3, k), t, {0, 10, -1}, 1999);
    ASSERT_EQ(a.size(), 1u) << "frame " << k;
    EXPECT_EQ(a[0].second.selected.num_cameras_in_frame(), 2u);
    out_after.push_back(a[0].first - t);
  }
  // Frames 0-2 wait (1 s, then 2 x the longest assembly, capped at 1 s);
  // from frame 3 on each is out with camera 1's input at 10 ms.
  for (int k = 0; k < 3; ++k) EXPECT_GE(out_after[k], 150'000'000) << "frame " << k;
  for (int k = 3; k < 8; ++k) EXPECT_EQ(out_after[k], 10'000'000) << "frame " << k;
  EXPECT_EQ(rec["cameras_silenced"], 1u);
  EXPECT_EQ(rec["frames_incomplete"], 3u);  // only the frames that waited for it
  EXPECT_TRUE(rec.warned("camera 2: no FeatureSet in the last 3 frames: frames no longer wait for it"))
      << rec.warnings.back();
  // Back: camera 2 answers at 50 ms. That frame went out at 10 ms (the
  // camera was still silent: its input is late), the next one waits for it.
  const TimeNs t8 = t0 + 8 * 2'000'000'000LL;
  const std::uint64_t late_before = rec["late_inputs"];
  auto b = play(node, make_frame(3, 8), t8, {0, 10, 50}, 1999);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].first, t8 + 10'000'000);
  EXPECT_EQ(rec["late_inputs"], late_before + 1);
  EXPECT_EQ(rec["cameras_back"], 1u);
  EXPECT_TRUE(rec.warned("camera 2: a FeatureSet again; frames wait for it again"));
  const TimeNs t9 = t0 + 9 * 2'000'000'000LL;
  auto b9 = play(node, make_frame(3, 9), t9, {0, 10, 50}, 1999);
  ASSERT_EQ(b9.size(), 1u);
  EXPECT_EQ(b9[0].first, t9 + 50'000'000);
  EXPECT_EQ(b9[0].second.selected.num_cameras_in_frame(), 3u);
  // Gone once more: waited for again (the count starts anew), not silenced at once.
  const TimeNs t10 = t0 + 10 * 2'000'000'000LL;
  auto c = play(node, make_frame(3, 10), t10, {0, 10, -1}, 1999);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_GT(c[0].first - t10, 10'000'000);
  EXPECT_EQ(rec["cameras_silenced"], 1u);

  // Depth: a LiDAR rig whose camera 1 never gets a DepthSet.
  RecordingSink rd;
  BudgetNode nd = make_node(rd, 2, true);
  std::vector<TimeNs> d_after;
  for (int k = 0; k < 5; ++k) {
    const Frame f = make_frame(2, k);
    const TimeNs t = t0 + k * 2'000'000'000LL;
    std::vector<std::pair<TimeNs, BudgetOutput>> got;
    for (int ms = 0; ms < 2000 && got.empty(); ++ms) {
      const TimeNs now = t + ms * 1'000'000LL;
      if (ms == 0)
        for (int cam = 0; cam < 2; ++cam)
          for (auto& o : nd.on_features(f.fs[cam], now)) got.push_back({now, std::move(o)});
      if (ms == 5)
        for (auto& o : nd.on_depth(f.ds[0], now)) got.push_back({now, std::move(o)});
      for (auto& o : nd.poll(now)) got.push_back({now, std::move(o)});
    }
    ASSERT_EQ(got.size(), 1u) << "frame " << k;
    d_after.push_back(got[0].first - t);
  }
  for (int k = 0; k < 3; ++k) EXPECT_GE(d_after[k], 150'000'000) << "frame " << k;
  for (int k = 3; k < 5; ++k) EXPECT_EQ(d_after[k], 5'000'000) << "frame " << k;
  EXPECT_TRUE(rd.warned("camera 1: no DepthSet in the last 3 frames")) << rd.warnings.back();
}

TEST(BudgetNode, TooManyWaitingFramesReleaseTheOldest) {
  RecordingSink rec;
  BudgetNode::Options o;
  o.max_pending_frames = 3;
  o.silent_after_frames = 0;  // the overflow alone (else camera 1 turns silent after 3 frames)
  BudgetNode node = make_node(rec, 2, true, o);
  std::vector<BudgetOutput> out;
  for (int k = 0; k < 6; ++k) {  // camera 1 never delivers
    const Frame f = make_frame(2, k);
    for (auto& x : node.on_features(f.fs[0], 0)) out.push_back(x);
  }
  EXPECT_EQ(out.size(), 3u);
  EXPECT_EQ(node.waiting(), 3u);
  for (std::size_t i = 1; i < out.size(); ++i)
    EXPECT_LT(out[i - 1].selected.trace().exposure_ns(), out[i].selected.trace().exposure_ns());
}

TEST(BudgetNode, BadInputIsCountedAndDropped) {
  RecordingSink rec;
  BudgetNode node = make_node(rec, 3);
  Frame f = make_frame(3, 2);
  // NaN and non-unit bearings in camera 0: those features go, the rest stays.
  f.fs[0].features()[0].bearing_cam({NAN, 0, 1});
  f.fs[0].features()[1].bearing_cam({0, 0, 2});
  const std::uint64_t nan_id = f.fs[0].features()[0].id(), long_id = f.fs[0].features()[1].id();
  // Camera 1's DepthSet is one short; camera 2's has DEPTH_OK with range 0.
  f.ds[1].depths().pop_back();
  f.ds[2].depths()[3].status(msg::DEPTH_OK);
  f.ds[2].depths()[3].range_m(0);
  // A FeatureSet and a DepthSet naming a camera the rig has not.
  msg::FeatureSet unknown = f.fs[0];
  unknown.camera_index(7);
  msg::DepthSet unknown_d = f.ds[0];
  unknown_d.camera_index(9);
  EXPECT_TRUE(node.on_features(unknown, 0).empty());
  EXPECT_TRUE(node.on_depth(unknown_d, 0).empty());
  EXPECT_TRUE(node.on_features(f.fs[0], 0).empty());
  EXPECT_TRUE(node.on_features(f.fs[0], 0).empty());  // duplicate
  auto out = feed(node, Frame{{}, {f.fs[1], f.fs[2]}, f.ds}, 0);
  ASSERT_EQ(out.size(), 1u) << "the frame is complete: rejected DepthSets count as in";
  for (const auto& ob : out[0].selected.observations()) {
    EXPECT_NE(ob.feature_id(), nan_id);
    EXPECT_NE(ob.feature_id(), long_id);
    if (ob.camera_index() == 1 || ob.camera_index() == 2) {
      EXPECT_EQ(ob.depth_status(), msg::DEPTH_STALE_SCAN);
    }
    EXPECT_TRUE(std::isfinite(ob.bearing_cam()[0]));
  }
  EXPECT_EQ(rec["unknown_camera"], 2u);
  EXPECT_EQ(rec["bad_features"], 2u);
  EXPECT_EQ(rec["duplicate_inputs"], 1u);
  EXPECT_EQ(rec["depth_mismatch"], 1u);
  EXPECT_EQ(rec["bad_depth_sets"], 1u);
  EXPECT_EQ(rec["malformed_inputs"], 2u + 1u + 1u + 1u);
  EXPECT_TRUE(rec.warned("omnislam/cam/7/features: camera_index 7 is not in the rig (3 cameras)"));
  EXPECT_TRUE(rec.warned("omnislam/cam/1/depth: frame 2"));
  EXPECT_TRUE(rec.warned("omnislam/cam/2/depth: depths[3]"));
  EXPECT_TRUE(rec.warned("omnislam/cam/0/features: frame 2: 2 of"));
  // Input before a calibration is dropped.
  RecordingSink r2;
  BudgetNode bare(BudgetNode::Options{}, r2.sink());
  EXPECT_FALSE(bare.ready());
  EXPECT_TRUE(bare.on_features(f.fs[0], 0).empty());
  bare.on_feedback(msg::TrackingFeedback{});
  EXPECT_TRUE(bare.poll(1'000'000'000'000).empty());
  EXPECT_EQ(r2["no_calibration"], 1u);
}

TEST(BudgetNode, DepthBeforeFeaturesIsCheckedWhenTheFeaturesCome) {
  RecordingSink rec;
  BudgetNode node = make_node(rec, 1);
  Frame f = make_frame(1, 3);
  f.ds[0].depths()[5].feature_id(12345);  // wrong id
  EXPECT_TRUE(node.on_depth(f.ds[0], 0).empty());
  auto out = node.on_features(f.fs[0], 0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(rec["depth_mismatch"], 1u);
  for (const auto& ob : out[0].selected.observations()) EXPECT_EQ(ob.depth_status(), msg::DEPTH_STALE_SCAN);
}

msg::TrackingFeedback feedback_for(const BudgetOutput& o, std::uint32_t inliers_per_camera_pct = 90) {
  msg::TrackingFeedback fb;
  fb.trace(o.selected.trace());
  std::map<std::uint32_t, std::pair<std::uint32_t, std::uint32_t>> per;
  int i = 0;
  for (const auto& ob : o.selected.observations()) {
    const bool in = (i++ % 100) < static_cast<int>(inliers_per_camera_pct);
    (in ? fb.inlier_ids() : fb.outlier_ids()).push_back(ob.feature_id());
    (in ? per[ob.camera_index()].first : per[ob.camera_index()].second)++;
  }
  for (const auto& [c, io] : per) {
    msg::CameraResidual r;
    r.camera_index(c);
    r.inliers(io.first);
    r.outliers(io.second);
    r.rms_residual_rad(0.001f);
    fb.cameras().push_back(r);
  }
  return fb;
}

TEST(BudgetNode, CompleteFrameWaitsForTheFeedbackOnThePreviousOne) {
  RecordingSink rec;
  BudgetNode::Options o;
  o.feedback_wait_ns = 100'000'000;
  BudgetNode node = make_node(rec, 2, true, o);
  const TimeNs t = 5'000'000'000;
  // No feedback seen yet: no waiting.
  auto a = feed(node, make_frame(2, 0), t);
  ASSERT_EQ(a.size(), 1u);
  auto b = feed(node, make_frame(2, 1), t);
  ASSERT_EQ(b.size(), 1u);
  node.on_feedback(feedback_for(b[0]));
  // Feedback for b is in: c goes at once.
  auto c = feed(node, make_frame(2, 2), t);
  ASSERT_EQ(c.size(), 1u);
  // d waits for c's feedback...
  EXPECT_TRUE(feed(node, make_frame(2, 3), t).empty());
  EXPECT_TRUE(node.poll(t + 50'000'000).empty());
  EXPECT_EQ(rec["feedback_waits"], 1u);
  node.on_feedback(feedback_for(c[0]));
  auto d = node.poll(t + 60'000'000);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].selected.trace().frame_seq(), 3u);
  // ... e waits for d's, which never comes: out after the wait, counted.
  EXPECT_TRUE(feed(node, make_frame(2, 4), t + 100'000'000).empty());
  EXPECT_TRUE(node.poll(t + 199'000'000).empty());
  auto e = node.poll(t + 200'000'000);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(rec["feedback_timeouts"], 1u);
  EXPECT_EQ(rec["feedback_waits"], 2u);
  // Old feedback is late.
  node.on_feedback(feedback_for(b[0]));
  EXPECT_EQ(rec["late_inputs"], 1u);
  EXPECT_EQ(rec["feedback_in"], 3u);
}

TEST(BudgetNode, NoLimitPassesEveryFeatureDeduplicated) {
  RecordingSink rec;
  BudgetNode::Options o;
  o.budget.total_budget = 0;
  BudgetNode node = make_node(rec, 5, true, o);
  const Frame f = make_frame(5, 2, 3, 100000);
  auto out = feed(node, f, 0);
  ASSERT_EQ(out.size(), 1u);
  std::size_t all = 0;
  for (const auto& fs : f.fs) all += fs.features().size();
  EXPECT_EQ(out[0].selected.observations().size() + rec["duplicates_removed"], all);
  EXPECT_GT(rec["duplicates_removed"], 100u);
  EXPECT_GT(out[0].selected.observations().size(), 600u);
  for (const auto& q : out[0].quota.quotas()) EXPECT_EQ(q.quota(), 400u);
  expect_consistent(out[0], f, 0, true);
}

TEST(BudgetNode, RigChangesKeepWaitingInputsOfRemainingCameras) {
  RecordingSink rec;
  BudgetNode node = make_node(rec, 3);
  const Frame f = make_frame(3, 1);
  for (int c = 0; c < 3; ++c) EXPECT_TRUE(node.on_features(f.fs[c], 0).empty());
  ASSERT_TRUE(node.set_rig(make_rig(2)).ok());  // camera 2 lost
  EXPECT_TRUE(node.on_depth(f.ds[0], 0).empty());
  auto out = node.on_depth(f.ds[1], 0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].quota.quotas().size(), 2u);
  EXPECT_EQ(out[0].selected.num_cameras_in_frame(), 2u);
  EXPECT_TRUE(node.on_depth(f.ds[2], 0).empty());  // now unknown
  EXPECT_EQ(rec["unknown_camera"], 1u);
  ASSERT_TRUE(node.set_rig(make_rig(6)).ok());  // cameras added
  auto g = feed(node, make_frame(6, 2), 0);
  ASSERT_EQ(g.size(), 1u);
  expect_consistent(g[0], make_frame(6, 2), 600, true);
  Rig empty;
  EXPECT_FALSE(node.set_rig(empty).ok());
  EXPECT_FALSE(node.ready());
}

TEST(BudgetNode, BlackCameraQuotaIsCutAndRestored) {
  // Trackers obey the last BudgetQuota; camera 2's images are black for
  // frames 10..20 (the tracker publishes empty FeatureSets, 0 candidates).
  RecordingSink rec;
  BudgetNode node = make_node(rec, 5);
  const auto pts = scene(4000, 77);
  const auto T = ring_rig(5);
  std::vector<std::uint32_t> quota(5, 400), q2;
  for (int k = 0; k < 35; ++k) {
    const TimeNs stamp = kT0 + k * kFrameNs;
    std::vector<BudgetOutput> out;
    for (int c = 0; c < 5; ++c) {
      CameraCandidates cc;
      if (!(c == 2 && k >= 10 && k <= 20)) {
        const int start = (c == 2 && k > 20) ? 21 : 0;
        cc = observe(pts, T[c], c, kHalfFov, static_cast<std::uint32_t>(std::min(k - start, 30)), quota[c]);
      }
      for (auto& o : node.on_features(feature_set(cc, c, stamp, k), 0)) out.push_back(o);
      for (auto& o : node.on_depth(depth_set(cc, c, stamp, k), 0)) out.push_back(o);
    }
    ASSERT_EQ(out.size(), 1u) << k;
    for (const auto& q : out[0].quota.quotas()) quota[q.camera_index()] = q.quota();
    q2.push_back(quota[2]);
    node.on_feedback(feedback_for(out[0]));
  }
  const double normal = (q2[6] + q2[7] + q2[8] + q2[9]) / 4.0;
  EXPECT_GT(normal, 60);
  for (int k = 11; k <= 20; ++k) EXPECT_EQ(q2[k], 20u) << k;       // cut within 2 frames
  EXPECT_GE(q2[23], 0.5 * normal) << q2[21] << " " << q2[22] << " " << q2[23];  // back within 3
}

TEST(BudgetNode, SameCallsGiveTheSameOutput) {
  RecordingSink r1, r2;
  BudgetNode a = make_node(r1, 4), b = make_node(r2, 4);
  for (int k = 0; k < 6; ++k) {
    const Frame f = make_frame(4, k, 5);
    auto x = feed(a, f, k), y = feed(b, f, k);
    ASSERT_EQ(x.size(), 1u);
    ASSERT_EQ(y.size(), 1u);
    // Equal but for the stage stamps.
    msg::SelectedFeatures xs = x[0].selected, ys = y[0].selected;
    msg::BudgetQuota xq = x[0].quota, yq = y[0].quota;
    for (auto* t : {&xs.trace(), &ys.trace(), &xq.trace(), &yq.trace()})
      for (auto& s : t->stages()) s.stamp_ns(0);
    EXPECT_TRUE(xs == ys);
    EXPECT_TRUE(xq == yq);
    a.on_feedback(feedback_for(x[0], 80));
    b.on_feedback(feedback_for(y[0], 80));
  }
}

TEST(BudgetNode, RandomGarbageNeverBreaksTheBudget) {
  RecordingSink rec;
  BudgetNode::Options o;
  o.budget.total_budget = 300;
  BudgetNode node = make_node(rec, 4, true, o);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  std::size_t outputs = 0;
  TimeNs now = 0;
  for (int step = 0; step < 400; ++step) {
    now += static_cast<TimeNs>(u(rng) * 80'000'000);
    const int k = static_cast<int>(u(rng) * 60);
    Frame f = make_frame(4, k, 9, static_cast<std::size_t>(u(rng) * 500));
    const int c = static_cast<int>(u(rng) * 6);  // 4, 5: unknown
    std::vector<BudgetOutput> out;
    if (u(rng) < 0.5) {
      msg::FeatureSet m = f.fs[c % 4];
      m.camera_index(static_cast<std::uint32_t>(c));
      for (auto& ft : m.features())
        if (u(rng) < 0.02) ft.bearing_cam({static_cast<float>(u(rng) * 5), NAN, INFINITY});
      out = node.on_features(m, now);
    } else if (u(rng) < 0.8) {
      msg::DepthSet m = f.ds[c % 4];
      m.camera_index(static_cast<std::uint32_t>(c));
      if (u(rng) < 0.2 && !m.depths().empty()) m.depths().pop_back();
      if (u(rng) < 0.1 && !m.depths().empty()) m.depths()[0].status(static_cast<msg::DepthStatus>(77));
      out = node.on_depth(m, now);
    } else {
      msg::TrackingFeedback fb;
      fb.trace().exposure_ns(kT0 + k * kFrameNs);
      msg::CameraResidual r;
      r.camera_index(static_cast<std::uint32_t>(c));
      r.inliers(static_cast<std::uint32_t>(u(rng) * 100));
      r.outliers(static_cast<std::uint32_t>(u(rng) * 100));
      fb.cameras().push_back(r);
      node.on_feedback(fb);
      out = node.poll(now);
    }
    for (const auto& x : out) {
      ++outputs;
      std::uint64_t qsum = 0;
      for (const auto& q : x.quota.quotas()) qsum += q.quota();
      EXPECT_LE(qsum, 300u);
      EXPECT_LE(x.selected.observations().size(), 300u);
      EXPECT_EQ(x.quota.quotas().size(), 4u);
      for (const auto& ob : x.selected.observations()) EXPECT_LT(ob.camera_index(), 4u);
    }
  }
  EXPECT_GT(outputs, 10u);
  EXPECT_GT(rec["late_inputs"], 0u);
  EXPECT_GT(rec["malformed_inputs"], 0u);
  EXPECT_EQ(rec["frames_out"], outputs);
}

}  // namespace
}  // namespace omnislam::budget
