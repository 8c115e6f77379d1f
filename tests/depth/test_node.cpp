// DepthNode (the service's logic without DDS): messages in, DepthSets out,
// counters and warnings for bad input; the status enum matches the IDL.
#include <gtest/gtest.h>

#include "common/msg/rig_calibration.hpp"
#include "common/msg/validate.hpp"
#include "tests/depth/service_fixture.hpp"

namespace omnislam::depth {
namespace {

using testing::kFrameStamp;

static_assert(static_cast<int>(msg::DEPTH_OK) == static_cast<int>(DepthStatus::kOk));
static_assert(static_cast<int>(msg::DEPTH_NO_RETURN) == static_cast<int>(DepthStatus::kNoReturn));
static_assert(static_cast<int>(msg::DEPTH_TOO_SPARSE) == static_cast<int>(DepthStatus::kTooSparse));
static_assert(static_cast<int>(msg::DEPTH_POOR_FIT) == static_cast<int>(DepthStatus::kPoorFit));
static_assert(static_cast<int>(msg::DEPTH_GRAZING) == static_cast<int>(DepthStatus::kGrazing));
static_assert(static_cast<int>(msg::DEPTH_SPREAD) == static_cast<int>(DepthStatus::kSpread));
static_assert(static_cast<int>(msg::DEPTH_OUT_OF_RANGE) == static_cast<int>(DepthStatus::kOutOfRange));
static_assert(static_cast<int>(msg::DEPTH_STALE_SCAN) == static_cast<int>(DepthStatus::kStaleScan));
static_assert(static_cast<int>(msg::DEPTH_INVALID_INPUT) == static_cast<int>(DepthStatus::kInvalidInput));
static_assert(static_cast<int>(msg::DEPTH_OCCLUSION_EDGE) == static_cast<int>(DepthStatus::kOcclusionEdge));

class Node : public ::testing::Test {
 protected:
  void SetUp() override {
    frame_ = testing::make_frame();
    auto rig = msg::from_msg(frame_.calibration, "calibration");
    ASSERT_TRUE(rig.ok()) << rig.message();
    node_ = std::make_unique<DepthNode>(DepthNode::Options{}, rec_.sink());
    ASSERT_TRUE(node_->set_rig(*rig).ok());
  }
  testing::Frame frame_;
  testing::RecordingSink rec_;
  std::unique_ptr<DepthNode> node_;
};

TEST_F(Node, OneDepthSetPerFeatureSetSameOrderAndTrace) {
  node_->on_scan(frame_.scan);
  for (const auto& fs : frame_.feature_sets) {
    auto out = node_->on_features(fs, 0);
    ASSERT_EQ(out.size(), 1u);
    const msg::DepthSet& d = out[0];
    EXPECT_TRUE(msg::validate(d, "depth").ok()) << msg::validate(d, "depth").message();
    EXPECT_EQ(d.camera_index(), fs.camera_index());
    EXPECT_EQ(d.trace().exposure_ns(), fs.trace().exposure_ns());
    EXPECT_EQ(d.trace().frame_seq(), fs.trace().frame_seq());
    ASSERT_EQ(d.trace().stages().size(), fs.trace().stages().size() + 1);
    EXPECT_EQ(d.trace().stages().back().stage().to_string(), "depth");
    EXPECT_EQ(d.scan_stamp_ns(), kFrameStamp);
    ASSERT_EQ(d.depths().size(), fs.features().size());
    int ok = 0;
    for (std::size_t i = 0; i < d.depths().size(); ++i) {
      EXPECT_EQ(d.depths()[i].feature_id(), fs.features()[i].id());
      ok += d.depths()[i].status() == msg::DEPTH_OK;
    }
    EXPECT_GT(ok, 0.3 * d.depths().size()) << "camera " << fs.camera_index();
  }
  EXPECT_EQ(rec_.counters["depth_sets_out"], 2u);
  EXPECT_TRUE(rec_.warnings.empty());
}

TEST_F(Node, BadInputIsWarnedNotInvented) {
  // NaN / inf / zero points: counted, warned, the rest used.
  msg::PointCloud dirty = frame_.scan;
  for (float v : {NAN, INFINITY, 0.0f}) {
    dirty.xyz().insert(dirty.xyz().end(), {v, v, v});
    dirty.ring().push_back(0);
    dirty.time_offset_ns().push_back(0);
  }
  dirty.num_points(dirty.num_points() + 3);
  node_->on_scan(dirty);
  EXPECT_EQ(rec_.counters["bad_points"], 3u);
  ASSERT_EQ(rec_.warnings.size(), 1u);
  EXPECT_NE(rec_.warnings[0].find("3 of"), std::string::npos) << rec_.warnings[0];
  // A malformed scan (xyz vs num_points) and an empty one: warned, not used.
  msg::PointCloud broken = frame_.scan;
  broken.num_points(broken.num_points() + 1);
  node_->on_scan(broken);
  msg::PointCloud empty;
  empty.trace().exposure_ns(kFrameStamp + 100'000'000);
  node_->on_scan(empty);
  EXPECT_EQ(rec_.counters["bad_scans"], 2u);
  EXPECT_NE(rec_.warnings[1].find("omnislam/lidar/scan"), std::string::npos) << rec_.warnings[1];
  EXPECT_NE(rec_.warnings[2].find("no valid point"), std::string::npos) << rec_.warnings[2];
  // A feature set for a camera the rig does not have: warned, no DepthSet.
  msg::FeatureSet unknown = frame_.feature_sets[0];
  unknown.camera_index(9);
  EXPECT_TRUE(node_->on_features(unknown, 0).empty());
  EXPECT_EQ(rec_.counters["unknown_camera"], 1u);
  EXPECT_NE(rec_.warnings.back().find("camera_index 9"), std::string::npos) << rec_.warnings.back();
  // A feature with a NaN bearing: warned, INVALID_INPUT for it, depth for the rest.
  msg::FeatureSet bad = frame_.feature_sets[0];
  bad.features()[0].bearing_cam({NAN, 0, 1});
  auto out = node_->on_features(bad, 0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].depths()[0].status(), msg::DEPTH_INVALID_INPUT);
  EXPECT_EQ(out[0].depths()[0].range_m(), 0.0f);
  EXPECT_EQ(rec_.counters["bad_feature_sets"], 1u);
  // A feature set 1 s after the scan: STALE_SCAN everywhere, warned.
  msg::FeatureSet late = frame_.feature_sets[1];
  late.trace().exposure_ns(kFrameStamp + 1'000'000'000);
  auto stale = node_->on_features(late, 0);
  EXPECT_TRUE(stale.empty());  // waits for a scan covering it first
  stale = node_->poll(DepthNode::Options{}.wait_for_scan_ns + 1);
  ASSERT_EQ(stale.size(), 1u);
  for (const auto& d : stale[0].depths()) EXPECT_EQ(d.status(), msg::DEPTH_STALE_SCAN);
  EXPECT_EQ(rec_.counters["stale_scans"], 1u);
}

// A silent LiDAR (sensor dropout, docs/robustness.md "Sensor dropouts") is
// said once when it goes and once when scans are back, not once per camera
// per frame (a 10 s outage of a 6-camera rig gave 594 warnings); every stale
// DepthSet is still counted, and the Health level lidar_silent says it.
TEST_F(Node, ASilentLidarIsSaidOnceAndItsReturnOnce) {
  node_->on_scan(frame_.scan);
  EXPECT_FALSE(rec_.gauges.count("lidar_silent"));
  ASSERT_EQ(node_->on_features(frame_.feature_sets[0], 0).size(), 1u);
  const TimeNs wait = DepthNode::Options{}.wait_for_scan_ns;
  TimeNs now = 0;
  for (int k = 1; k <= 3; ++k) {  // frames 1..3 s after the scan, both cameras: no scan
    for (const auto& fs : frame_.feature_sets) {
      msg::FeatureSet late = fs;
      late.trace().exposure_ns(kFrameStamp + k * 1'000'000'000LL);
      late.trace().frame_seq(3 + k);
      EXPECT_TRUE(node_->on_features(late, now).empty());
    }
    now += wait + 1;
    auto out = node_->poll(now);
    ASSERT_EQ(out.size(), 2u);
    for (const auto& d : out)
      for (const auto& x : d.depths()) EXPECT_EQ(x.status(), msg::DEPTH_STALE_SCAN);
  }
  EXPECT_EQ(rec_.counters["stale_scans"], 6u);
  auto count = [&](const std::vector<std::string>& lines, const char* what) {
    int n = 0;
    for (const auto& w : lines) n += w.find(what) != std::string::npos;
    return n;
  };
  EXPECT_EQ(count(rec_.warnings, "the LiDAR is silent"), 1);
  EXPECT_EQ(count(rec_.infos, "scans are back"), 0) << ::testing::PrintToString(rec_.infos);
  EXPECT_EQ(rec_.gauges["lidar_silent"], 1u);
  // Scans again: said once.
  msg::PointCloud scan = frame_.scan;
  scan.trace().exposure_ns(kFrameStamp + 4'000'000'000LL);
  scan.scan_seq(scan.scan_seq() + 1);
  node_->on_scan(scan);
  for (const auto& fs : frame_.feature_sets) {
    msg::FeatureSet back = fs;
    back.trace().exposure_ns(kFrameStamp + 4'040'000'000LL);
    back.trace().frame_seq(7);
    auto out = node_->on_features(back, now);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].scan_stamp_ns(), kFrameStamp + 4'000'000'000LL);
  }
  EXPECT_EQ(rec_.counters["stale_scans"], 6u);
  EXPECT_EQ(count(rec_.warnings, "the LiDAR is silent"), 1);
  EXPECT_EQ(count(rec_.warnings, "scans are back"), 0) << "the return is news, not Health's last error";
  ASSERT_EQ(count(rec_.infos, "scans are back"), 1);
  EXPECT_NE(rec_.infos.back().find("silent since frame 4"), std::string::npos) << rec_.infos.back();
  EXPECT_EQ(rec_.gauges.at("lidar_silent"), 0u);
}

TEST_F(Node, EarlyFeatureSetWaitsForItsScan) {
  auto out = node_->on_features(frame_.feature_sets[0], 1000);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(node_->waiting(), 1u);
  EXPECT_TRUE(node_->poll(2000).empty());
  node_->on_scan(frame_.scan);
  out = node_->poll(3000);
  ASSERT_EQ(out.size(), 1u);
  int ok = 0;
  for (const auto& d : out[0].depths()) ok += d.status() == msg::DEPTH_OK;
  EXPECT_GT(ok, 0);
  EXPECT_EQ(node_->waiting(), 0u);
}

msg::RigPose pose_at(TimeNs exposure_ns) {
  msg::RigPose p;
  p.trace().exposure_ns(exposure_ns);
  p.T_world_rig(msg::to_msg(Eigen::Isometry3d::Identity()));
  p.state(msg::TRACKING_METRIC);
  return p;
}

msg::FeatureSet at(const msg::FeatureSet& fs, TimeNs exposure_ns) {
  msg::FeatureSet m = fs;
  m.trace().exposure_ns(exposure_ns);
  return m;
}

TEST(DepthNodePoseWait, AFeatureSetWaitsForThePoseOfTheFrameBeforeIt) {
  const testing::Frame frame = testing::make_frame();
  auto rig = msg::from_msg(frame.calibration, "calibration");
  ASSERT_TRUE(rig.ok());
  for (const bool wait : {true, false}) {
    SCOPED_TRACE(wait ? "pose_wait_ns 50 ms" : "pose_wait_ns 0");
    testing::RecordingSink rec;
    DepthNode::Options o;
    o.wait_for_scan_ns = 0;  // only the pose wait here
    o.pose_wait_ns = wait ? 50'000'000 : 0;
    DepthNode node(o, rec.sink());
    ASSERT_TRUE(node.set_rig(*rig).ok());
    node.on_scan(frame.scan);
    const TimeNs a = kFrameStamp + 40'000'000, b = a + 10'000'000, c = b + 10'000'000;
    // No pose seen yet: nothing to wait for (start-up, or a pipeline without an optimiser).
    EXPECT_EQ(node.on_features(at(frame.feature_sets[0], a), 0).size(), 1u);
    node.on_pose(pose_at(kFrameStamp));  // a pose, older than frame a
    // Frame b's set while frame a's pose is not in: it waits (with the wait on) ...
    auto out = node.on_features(at(frame.feature_sets[0], b), 1'000'000);
    if (!wait) {
      EXPECT_EQ(out.size(), 1u);
      EXPECT_EQ(node.waiting(), 0u);
      continue;
    }
    EXPECT_TRUE(out.empty());
    EXPECT_EQ(node.waiting(), 1u);
    EXPECT_TRUE(node.poll(40'000'000).empty());
    // ... until the pose of frame a arrives.
    node.on_pose(pose_at(a));
    out = node.poll(41'000'000);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].trace().exposure_ns(), b);
    EXPECT_EQ(rec.counters["waited_for_pose"], 1u);
    // Frame c's set: frame b's pose never comes; answered when the wait runs out, with a warning.
    EXPECT_TRUE(node.on_features(at(frame.feature_sets[0], c), 100'000'000).empty());
    EXPECT_TRUE(node.poll(149'000'000).empty());
    out = node.poll(150'000'000);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(rec.counters["pose_wait_timeouts"], 1u);
    ASSERT_FALSE(rec.warnings.empty());
    EXPECT_NE(rec.warnings.back().find("no pose for the frame at"), std::string::npos) << rec.warnings.back();
  }
}

// depth_sets_not_deskewed counts sets answered from a scan used without
// de-skew although poses arrive, and warns once; with no pose at all (start-up,
// no optimiser, or a new calibration, which drops the poses) nothing is counted.
// The reference is the pose history's reach: a pose 10 s before the scan is
// beyond max_extrapolation_ns of its sweep, one at the scan's stamp reaches it.
TEST_F(Node, ScanUsedWithoutDeskewIsCountedOnlyWhenPosesArriveAndWarnedOnce) {
  const auto not_deskewed = [&] { return rec_.counters["depth_sets_not_deskewed"]; };
  const auto deskew_warnings = [&] {
    int n = 0;
    for (const auto& w : rec_.warnings) n += w.find("not de-skewed") != std::string::npos;
    return n;
  };
  node_->on_scan(frame_.scan);
  const msg::FeatureSet& fs = frame_.feature_sets[0];
  // No pose yet: no de-skew, as expected; not counted.
  ASSERT_EQ(node_->on_features(fs, 0).size(), 1u);
  EXPECT_EQ(not_deskewed(), 0u);
  // A pose that does not reach the sweep: counted per set, warned once.
  node_->on_pose(pose_at(kFrameStamp - 10'000'000'000));
  ASSERT_EQ(rec_.counters["bad_poses"], 0u);
  ASSERT_EQ(node_->on_features(at(fs, fs.trace().exposure_ns() + 1), 0).size(), 1u);
  ASSERT_EQ(node_->on_features(at(fs, fs.trace().exposure_ns() + 2), 0).size(), 1u);
  EXPECT_EQ(not_deskewed(), 2u);
  EXPECT_EQ(deskew_warnings(), 1) << ::testing::PrintToString(rec_.warnings);
  // A pose at the scan: the sweep is de-skewed, the counter stays.
  node_->on_pose(pose_at(kFrameStamp));
  ASSERT_EQ(node_->on_features(at(fs, fs.trace().exposure_ns() + 3), 0).size(), 1u);
  EXPECT_EQ(not_deskewed(), 2u);
  // A new calibration drops scans and poses: again no pose, not counted.
  auto rig = msg::from_msg(frame_.calibration, "calibration");
  ASSERT_TRUE(rig.ok());
  ASSERT_TRUE(node_->set_rig(*rig).ok());
  node_->on_scan(frame_.scan);
  ASSERT_EQ(node_->on_features(at(fs, fs.trace().exposure_ns() + 4), 0).size(), 1u);
  EXPECT_EQ(not_deskewed(), 2u);
  // The far pose again: counted, and still warned only once in the node's life.
  node_->on_pose(pose_at(kFrameStamp - 10'000'000'000));
  ASSERT_EQ(node_->on_features(at(fs, fs.trace().exposure_ns() + 5), 0).size(), 1u);
  EXPECT_EQ(not_deskewed(), 3u);
  EXPECT_EQ(deskew_warnings(), 1) << ::testing::PrintToString(rec_.warnings);
}

}  // namespace
}  // namespace omnislam::depth
