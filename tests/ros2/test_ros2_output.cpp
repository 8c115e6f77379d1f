// omnislam-ros2-bridge's message logic (services/ros2_bridge/ros2_output):
// RigPose -> nav_msgs/Odometry and tf, MapPoints -> PointCloud2, checked
// against values worked out by hand (covariance rotated into the parent
// frame, the honest covariance of states that are not tracking, the map kept
// across full snapshots and deltas).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "services/ros2_bridge/ros2_output.hpp"

using namespace omnislam;
using ros2bridge::OutputOptions;
using ros2bridge::Ros2Output;

namespace {

constexpr std::int64_t kStamp = 1'700'000'000'250'000'001;

// Rotated +90 deg about z (x -> y, y -> -x), at (1, 2, 3); covariance
// diag(1..6) plus rho_x-phi_x = 0.5 (ours: rig frame, right perturbation).
msg::RigPose pose(msg::TrackingState state) {
  msg::RigPose p;
  p.trace().exposure_ns(kStamp);
  p.T_world_rig().translation().x(1);
  p.T_world_rig().translation().y(2);
  p.T_world_rig().translation().z(3);
  p.T_world_rig().rotation().z(std::sqrt(0.5));
  p.T_world_rig().rotation().w(std::sqrt(0.5));
  for (int i = 0; i < 6; ++i) p.covariance()[7 * i] = i + 1;
  p.covariance()[0 * 6 + 3] = p.covariance()[3 * 6 + 0] = 0.5;
  p.state(state);
  return p;
}

double at(const std::array<double, 36>& c, int r, int k) { return c[6 * r + k]; }

}  // namespace

TEST(Ros2Output, CovarianceIsRotatedIntoTheParentFrame) {
  const auto c = ros2bridge::ros_pose_covariance(pose(msg::TRACKING_METRIC));
  // By hand: the rig's x is the world's y and the rig's y the world's -x, so
  // the variances of x and y swap (2, 1), z keeps 3; rotations likewise (5, 4, 6);
  // rig rho_x-phi_x becomes world y-rot_y: entry (1, 4) = 0.5.
  const double expected_diag[6] = {2, 1, 3, 5, 4, 6};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(at(c, i, i), expected_diag[i], 1e-12) << i;
  EXPECT_NEAR(at(c, 1, 4), 0.5, 1e-12);
  EXPECT_NEAR(at(c, 4, 1), 0.5, 1e-12);
  double off = 0;
  for (int r = 0; r < 6; ++r)
    for (int k = 0; k < 6; ++k)
      if (r != k && !((r == 1 && k == 4) || (r == 4 && k == 1))) off = std::max(off, std::abs(at(c, r, k)));
  EXPECT_LT(off, 1e-12);
}

TEST(Ros2Output, OdometryCarriesThePoseStampFramesAndCovariance) {
  const Ros2Output out{OutputOptions{}};
  const auto o = out.odometry(pose(msg::TRACKING_METRIC));
  ASSERT_TRUE(o.has_value());
  EXPECT_EQ(o->header().frame_id(), "odom");
  EXPECT_EQ(o->child_frame_id(), "base_link");
  EXPECT_EQ(o->header().stamp().sec(), 1'700'000'000);
  EXPECT_EQ(o->header().stamp().nanosec(), 250'000'001u);
  EXPECT_EQ(o->pose().pose().position().y(), 2.0);
  EXPECT_NEAR(o->pose().pose().orientation().z(), std::sqrt(0.5), 1e-15);
  EXPECT_EQ(o->pose().covariance(), ros2bridge::ros_pose_covariance(pose(msg::TRACKING_METRIC)));
  // Twist: not estimated, so unknown.
  for (int i = 0; i < 36; ++i) EXPECT_EQ(o->twist().covariance()[i], i % 7 == 0 ? 1e6 : 0.0) << i;
  EXPECT_EQ(o->twist().twist().linear().x(), 0.0);
}

TEST(Ros2Output, StatesThatAreNotTrackingSayWhatIsUnknown) {
  OutputOptions opt;
  opt.unknown_variance = 1e4;
  const Ros2Output out{opt};
  EXPECT_FALSE(out.odometry(pose(msg::TRACKING_INITIALISING)).has_value());
  EXPECT_FALSE(out.tf(pose(msg::TRACKING_INITIALISING)).has_value());
  const auto lost = out.odometry(pose(msg::TRACKING_LOST));
  ASSERT_TRUE(lost.has_value());
  for (int i = 0; i < 36; ++i) EXPECT_EQ(lost->pose().covariance()[i], i % 7 == 0 ? 1e4 : 0.0) << i;
  // Up to scale: the position is unknown, the rotation as estimated (5, 4, 6), no cross terms to it.
  const auto scale = out.odometry(pose(msg::TRACKING_UP_TO_SCALE));
  ASSERT_TRUE(scale.has_value());
  const auto& c = scale->pose().covariance();
  for (int i = 0; i < 3; ++i) EXPECT_EQ(at(c, i, i), 1e4);
  EXPECT_NEAR(at(c, 3, 3), 5, 1e-12);
  EXPECT_NEAR(at(c, 4, 4), 4, 1e-12);
  EXPECT_EQ(at(c, 1, 4), 0.0);
  EXPECT_EQ(at(c, 4, 1), 0.0);
  // Degraded: ours (already inflated by the estimator), converted.
  const auto deg = out.odometry(pose(msg::TRACKING_DEGRADED));
  ASSERT_TRUE(deg.has_value());
  EXPECT_EQ(deg->pose().covariance(), ros2bridge::ros_pose_covariance(pose(msg::TRACKING_DEGRADED)));
}

TEST(Ros2Output, TfIsMapToOdomIdentityThenOdomToBaseLink) {
  OutputOptions opt;
  opt.base_frame = "rig";
  const Ros2Output out{opt};
  const auto tf = out.tf(pose(msg::TRACKING_METRIC));
  ASSERT_TRUE(tf.has_value());
  ASSERT_EQ(tf->transforms().size(), 2u);
  const auto& a = tf->transforms()[0];
  EXPECT_EQ(a.header().frame_id(), "map");
  EXPECT_EQ(a.child_frame_id(), "odom");
  EXPECT_EQ(a.transform().rotation().w(), 1.0);
  EXPECT_EQ(a.transform().translation().x(), 0.0);
  const auto& b = tf->transforms()[1];
  EXPECT_EQ(b.header().frame_id(), "odom");
  EXPECT_EQ(b.child_frame_id(), "rig");
  EXPECT_EQ(ros2::stamp_ns(b.header().stamp()), kStamp);
  EXPECT_EQ(b.transform().translation().z(), 3.0);
  EXPECT_NEAR(b.transform().rotation().w(), std::sqrt(0.5), 1e-15);
}

namespace {
msg::MapPoint point(std::uint64_t id, double x, float sigma) {
  msg::MapPoint p;
  p.id(id);
  p.p_world().x(x);
  p.p_world().y(-x);
  p.p_world().z(2 * x);
  p.sigma_m(sigma);
  return p;
}
// The cloud read back by hand: field offsets from its PointField list.
std::map<float, std::array<float, 4>> read(const ros2::PointCloud2& c) {
  std::map<std::string, std::uint32_t> off;
  for (const auto& f : c.fields()) {
    EXPECT_EQ(f.datatype(), 7) << f.name();  // FLOAT32
    off[f.name()] = f.offset();
  }
  std::map<float, std::array<float, 4>> pts;
  for (std::uint32_t k = 0; k < c.width(); ++k) {
    std::array<float, 4> v{};
    const char* names[] = {"x", "y", "z", "sigma"};
    for (int i = 0; i < 4; ++i) std::memcpy(&v[i], c.data().data() + k * c.point_step() + off.at(names[i]), 4);
    pts[v[0]] = v;
  }
  return pts;
}
}  // namespace

TEST(Ros2Output, TheMapCloudFollowsSnapshotsAndDeltas) {
  Ros2Output out{OutputOptions{}};
  msg::MapPoints full;
  full.stamp_ns(kStamp);
  full.full_snapshot(true);
  full.points({point(1, 1.0, 0.1f), point(2, 2.0, 0.2f), point(3, 3.0, 0.3f)});
  auto c = out.map_cloud(full);
  EXPECT_EQ(c.header().frame_id(), "map");
  EXPECT_EQ(c.height(), 1u);
  EXPECT_EQ(c.width(), 3u);
  EXPECT_EQ(c.point_step(), 16u);
  EXPECT_EQ(c.row_step(), 48u);
  EXPECT_EQ(c.data().size(), 48u);
  auto pts = read(c);
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_EQ(pts[2.0f], (std::array<float, 4>{2.0f, -2.0f, 4.0f, 0.2f}));
  // A delta: point 2 moved, 4 added, 1 removed.
  msg::MapPoints delta;
  delta.stamp_ns(kStamp + 1);
  delta.full_snapshot(false);
  delta.points({point(2, 2.5, 0.25f), point(4, 4.0, 0.4f)});
  delta.removed_ids({1});
  pts = read(out.map_cloud(delta));
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_EQ(pts.count(1.0f), 0u);
  EXPECT_EQ(pts.count(2.0f), 0u);
  EXPECT_EQ(pts[2.5f], (std::array<float, 4>{2.5f, -2.5f, 5.0f, 0.25f}));
  EXPECT_EQ(pts[4.0f][3], 0.4f);
  EXPECT_EQ(pts[3.0f][2], 6.0f);
  // A new snapshot replaces everything.
  msg::MapPoints again;
  again.full_snapshot(true);
  again.points({point(9, 9.0, 0.9f)});
  EXPECT_EQ(out.map_cloud(again).width(), 1u);
  EXPECT_EQ(out.map_size(), 1u);
}

TEST(Ros2Output, BadOptionsAreRejectedNamingTheOption) {
  OutputOptions o;
  o.odom_frame = "";
  EXPECT_NE(o.validate().message().find("--odom-frame"), std::string::npos);
  o = OutputOptions{};
  o.base_frame = "map";
  EXPECT_NE(o.validate().message().find("must differ"), std::string::npos);
  o = OutputOptions{};
  o.unknown_variance = -1;
  EXPECT_NE(o.validate().message().find("--unknown-variance"), std::string::npos);
  EXPECT_TRUE(OutputOptions{}.validate().ok());
}
