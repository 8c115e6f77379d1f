// The budget manager on realistic frames: the rig simulator (ladybug5 x 0.25,
// 6 cameras, 7 m/s, 10 Hz) rendered, one fusion/tracking Tracker per camera
// obeying the BudgetQuota of the previous frame (as the tracker service
// does), feature depth from the simulator's range maps where a 32-beam
// LiDAR (-25..+15 deg) would see it, and BudgetNode in between. Camera 2's
// images are black for frames 10..20 (the tracker rejects them and publishes
// an empty FeatureSet, as the service does): its quota must fall to
// min_quota within two frames and come back within a few frames after.
// Every frame's merged set is checked pair by pair for scene points twice.
#include <gtest/gtest.h>

#include <iostream>

#include <opencv2/core.hpp>

#include "fusion/sim/sequence.hpp"
#include "fusion/tracking/tracker.hpp"
#include "services/budget_manager/budget_node.hpp"
#include "services/tracker/feature_msg.hpp"
#include "tests/budget/node_fixture.hpp"

namespace omnislam::budget {
namespace {

constexpr int kFrames = 32;
constexpr int kBlack = 2;

TEST(BudgetSim, BlackCameraOnSimulatedLadybug5) {
  sim::SequenceOptions so;
  auto preset = sim::make_preset("ladybug5", 0.25);
  ASSERT_TRUE(preset) << preset.message();
  so.rig = *preset;
  so.duration_s = kFrames / 10.0 + 0.05;
  so.seed = 3;
  so.render.threads = 2;
  auto seq = sim::Sequence::create(so);
  ASSERT_TRUE(seq) << seq.message();
  ASSERT_GE(seq->frame_count(), kFrames);
  const Rig& rig = seq->rig().rig;
  const int n = static_cast<int>(rig.cameras.size());
  std::vector<tracking::Tracker> trackers;
  for (int c = 0; c < n; ++c) {
    auto t = tracking::Tracker::create(rig.cameras[c].camera, c, tracking::TrackerConfig{});
    ASSERT_TRUE(t) << t.message();
    trackers.push_back(std::move(*t));
  }
  testing::RecordingSink rec;
  BudgetNode node(BudgetNode::Options{}, rec.sink());
  ASSERT_TRUE(node.set_rig(rig).ok());
  const BudgetConfig& k = BudgetConfig{};
  std::vector<std::optional<std::uint32_t>> quota(n);
  std::vector<std::uint32_t> q_black, q_other;
  std::size_t pairs_checked = 0, duplicates = 0;
  for (int f = 0; f < kFrames; ++f) {
    const sim::Frame fr = seq->frame(f, /*with_range=*/true);
    std::vector<BudgetOutput> out;
    msg::Trace trace;
    trace.exposure_ns(fr.stamp_ns);
    trace.frame_seq(static_cast<std::uint32_t>(f));
    for (int c = 0; c < n; ++c) {
      const auto& img = fr.images[c];
      cv::Mat gray(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data()));
      if (c == kBlack && f >= 10 && f <= 20) gray = cv::Mat::zeros(img.height, img.width, CV_8UC1);
      auto r = trackers[c].process(gray, fr.stamp_ns, quota[c]);
      const std::uint32_t used = quota[c].value_or(400);
      msg::FeatureSet fs = r ? tracker_service::to_msg(*r, trace)
                             : tracker_service::empty_feature_set(trace, c, img.width, img.height, used);
      if (c == kBlack && f >= 10 && f <= 20) {
        EXPECT_FALSE(r) << "the black image was accepted";
      }
      // Depth: the true range where the LiDAR (-25..+15 deg elevation in the rig) sees.
      msg::DepthSet ds;
      ds.trace(trace);
      ds.camera_index(static_cast<std::uint32_t>(c));
      for (const auto& ft : fs.features()) {
        msg::FeatureDepth d;
        d.feature_id(ft.id());
        const int u = std::clamp(static_cast<int>(std::lround(ft.u())), 0, img.width - 1);
        const int v = std::clamp(static_cast<int>(std::lround(ft.v())), 0, img.height - 1);
        const float range = fr.ranges[c].at(u, v);
        const Eigen::Vector3d b_rig =
            rig.cameras[c].T_rig_cam.linear() * Eigen::Vector3d(ft.bearing_cam()[0], ft.bearing_cam()[1], ft.bearing_cam()[2]);
        const double elevation = std::asin(std::clamp(b_rig.z(), -1.0, 1.0));
        if (std::isfinite(range) && range > 0.5f && range < 80 && elevation > -25 * M_PI / 180 && elevation < 15 * M_PI / 180) {
          d.status(msg::DEPTH_OK);
          d.range_m(range);
          d.sigma_m(0.02f + 0.002f * range);
        } else {
          d.status(std::isfinite(range) ? msg::DEPTH_TOO_SPARSE : msg::DEPTH_NO_RETURN);
        }
        ds.depths().push_back(d);
      }
      for (auto& o : node.on_features(fs, 0)) out.push_back(std::move(o));
      for (auto& o : node.on_depth(ds, 0)) out.push_back(std::move(o));
    }
    ASSERT_EQ(out.size(), 1u) << "frame " << f;
    const BudgetOutput& o = out[0];
    std::uint64_t qsum = 0;
    for (const auto& q : o.quota.quotas()) {
      quota[q.camera_index()] = q.quota();
      qsum += q.quota();
    }
    EXPECT_LE(qsum, static_cast<std::uint64_t>(k.total_budget));
    EXPECT_LE(o.selected.observations().size(), static_cast<std::size_t>(k.total_budget));
    q_black.push_back(*quota[kBlack]);
    q_other.push_back(*quota[0]);
    // Brute force: no two features of different cameras are one scene point.
    struct P {
      std::uint32_t cam;
      Eigen::Vector3d b, p;
      bool depth;
      double range;
    };
    std::vector<P> ps;
    for (const auto& ob : o.selected.observations()) {
      const auto& rc = rig.cameras[ob.camera_index()];
      const Eigen::Vector3d b = rc.T_rig_cam.linear() * Eigen::Vector3d(ob.bearing_cam()[0], ob.bearing_cam()[1], ob.bearing_cam()[2]);
      ps.push_back({ob.camera_index(), b, rc.T_rig_cam.translation() + b * ob.range_m(), ob.depth_status() == msg::DEPTH_OK,
                    ob.range_m()});
    }
    for (std::size_t i = 0; i < ps.size(); ++i)
      for (std::size_t j = i + 1; j < ps.size(); ++j) {
        if (ps[i].cam == ps[j].cam) continue;
        ++pairs_checked;
        const double angle = std::acos(std::clamp(ps[i].b.dot(ps[j].b), -1.0, 1.0));
        bool same;
        if (ps[i].depth && ps[j].depth)
          same = angle <= k.dedup_parallax_rad &&
                 (ps[i].p - ps[j].p).norm() < 0.999 * std::max(k.dedup_distance_m, k.dedup_distance_rel * std::min(ps[i].range, ps[j].range));
        else
          same = angle < 0.999 * k.dedup_angle_rad;
        duplicates += same;
      }
  }
  std::string trace;
  for (int f = 0; f < kFrames; ++f) trace += std::to_string(q_black[f]) + (f + 1 < kFrames ? " " : "");
  std::cout << "ladybug5 x0.25: camera " << kBlack << " quota per frame (black 10..20): " << trace << "\n"
            << "duplicates removed " << rec["duplicates_removed"] << " of " << rec["features_in"] << " features; "
            << pairs_checked << " cross-camera pairs checked\n";
  EXPECT_EQ(duplicates, 0u);
  EXPECT_GT(pairs_checked, 100000u);
  double normal = 0;
  for (int f = 6; f < 10; ++f) normal += q_black[f] / 4.0;
  EXPECT_GT(normal, 2.0 * k.min_quota);
  for (int f = 11; f <= 20; ++f) EXPECT_EQ(q_black[f], static_cast<std::uint32_t>(k.min_quota)) << "frame " << f;
  int back = -1;
  for (int f = 21; f < kFrames && back < 0; ++f)
    if (q_black[f] >= 0.5 * normal) back = f;
  EXPECT_GE(back, 21);
  EXPECT_LE(back, 25);
  // The others took over the budget meanwhile.
  EXPECT_GT(q_other[15], q_other[8]);
}

}  // namespace
}  // namespace omnislam::budget
