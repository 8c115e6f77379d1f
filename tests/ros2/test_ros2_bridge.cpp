// omnislam-ros2-bridge as its own process (Fast DDS) and subscribers of the
// ROS 2 types from the other vendor (Cyclone DDS) on rt/odom, rt/tf and
// rt/omnislam/map with ROS 2's QoS, as ROS 2 nodes would see them: ours, and
// two plain C clients (tests/ros2/c_client/ros2_echo.c: Cyclone's C API and
// idlc's types from idl/ros2/, so Cyclone's own generated code decodes every
// field). Poses and map points published here must come out equal to what
// Ros2Output computes in-process from the same messages. Also --help and bad options.
// Domain: 201, or OMNISLAM_DOMAIN_ID + 1 (tests/transport/loopback.hpp).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <cmath>
#include <filesystem>

#include "common/core/subprocess.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/ros2_qos.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "services/ros2_bridge/ros2_output.hpp"
#include "tests/transport/loopback.hpp"

using namespace omnislam;
using namespace std::chrono_literals;
using transport::Publisher;
using transport::Subscriber;

namespace {

const std::string kBridge = OMNISLAM_ROS2_BRIDGE;
const std::string kConfig = std::string(OMNISLAM_DEPLOY_DIR) + "/transport-loopback-fastdds.yaml";

template <class T>
auto must(Result<T> r) {
  EXPECT_TRUE(r.ok()) << r.message();
  return std::move(*r);
}

msg::RigPose pose(int k, msg::TrackingState state) {
  msg::RigPose p;
  p.trace().exposure_ns(1'700'000'000'000'000'000 + k * 100'000'000);
  p.trace().frame_seq(k);
  p.T_world_rig().translation().x(0.5 * k);
  p.T_world_rig().translation().y(-0.25 * k);
  p.T_world_rig().rotation().z(std::sin(0.05 * k));
  p.T_world_rig().rotation().w(std::cos(0.05 * k));
  for (int i = 0; i < 36; ++i) p.covariance()[i] = i % 7 == 0 ? 1e-3 * (k + 1) : 1e-5 * (i % 5);
  p.state(state);
  return p;
}

// The lines tests/ros2/c_client/ros2_echo.c prints, made here from our
// classes with the same format (%.17g: equal strings are equal values).
std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* f, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}
std::string odom_line(const ros2::Odometry& o) {
  const auto& p = o.pose().pose();
  std::string s = fmt("odom %d %u %s %s %.17g %.17g %.17g %.17g %.17g %.17g %.17g", o.header().stamp().sec(),
                      o.header().stamp().nanosec(), o.header().frame_id().c_str(), o.child_frame_id().c_str(),
                      p.position().x(), p.position().y(), p.position().z(), p.orientation().x(), p.orientation().y(),
                      p.orientation().z(), p.orientation().w());
  for (double c : o.pose().covariance()) s += fmt(" %.17g", c);
  for (double c : o.twist().covariance()) s += fmt(" %.17g", c);
  return s;
}
std::string tf_line(const ros2::TFMessage& m) {
  std::string s = fmt("tf %u", static_cast<unsigned>(m.transforms().size()));
  for (const auto& t : m.transforms()) {
    const auto& x = t.transform();
    s += fmt(" %d %u %s %s %.17g %.17g %.17g %.17g %.17g %.17g %.17g", t.header().stamp().sec(),
             t.header().stamp().nanosec(), t.header().frame_id().c_str(), t.child_frame_id().c_str(),
             x.translation().x(), x.translation().y(), x.translation().z(), x.rotation().x(), x.rotation().y(),
             x.rotation().z(), x.rotation().w());
  }
  return s;
}
bool has_line(const std::string& output, const std::string& line) {
  return ("\n" + output).find("\n" + line + "\n") != std::string::npos;
}

std::string log_path(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / name).string();
}

}  // namespace

TEST(Ros2Bridge, PosesTfAndMapReachACycloneSubscriberOfTheRos2Types) {
  const int domain = fixtures::test_domain(201, 1);
  Child bridge({kBridge, "--config", kConfig, "--dds", "fastdds", "--domain", std::to_string(domain),
                "--base-frame", "base_link"},
               {}, log_path("omnislam_ros2_bridge.log"));
  ASSERT_TRUE(bridge.started()) << bridge.output();
  // Two plain C subscribers (Cyclone C API, idlc types) beside ours.
  // The domain as an argument: an inherited OMNISLAM_DOMAIN_ID would win over an added one.
  const std::vector<std::string> c_env = {"CYCLONEDDS_URI=file://" + std::string(OMNISLAM_DEPLOY_DIR) +
                                          "/cyclonedds/loopback.xml"};
  Child c_odom({OMNISLAM_ROS2_ECHO_C, "odom", "rt/odom", "90", std::to_string(domain)}, c_env, log_path("omnislam_ros2_echo_odom.log"));
  Child c_tf({OMNISLAM_ROS2_ECHO_C, "tf", "rt/tf", "90", std::to_string(domain)}, c_env, log_path("omnislam_ros2_echo_tf.log"));
  ASSERT_TRUE(wait_for_output(c_odom, "ready", 30s)) << c_odom.output();
  ASSERT_TRUE(wait_for_output(c_tf, "ready", 30s)) << c_tf.output();
  auto part = must(transport::create_participant(fixtures::loopback_config(transport::Backend::Cyclone, domain)));
  auto pose_pub = must(Publisher<msg::RigPose>::create(*part, topics::kRigPose, "state"));
  auto map_pub = must(Publisher<msg::MapPoints>::create(*part, topics::kMapPoints, "state"));
  Subscriber<ros2::Odometry>::Options big;
  big.queue_capacity = 256;
  auto odom_sub = must(Subscriber<ros2::Odometry>::create(*part, "rt/odom", transport::ros2_default_qos(), big));
  auto tf_sub = must(Subscriber<ros2::TFMessage>::create(*part, "rt/tf", transport::ros2_tf_qos()));
  // A late joiner, as rviz: volatile, reliable; the bridge's map is transient local.
  auto map_sub = must(Subscriber<ros2::PointCloud2>::create(*part, "rt/omnislam/map", transport::ros2_default_qos()));
  ASSERT_TRUE(pose_pub->wait_for_readers(1, 60s)) << bridge.output();
  ASSERT_TRUE(map_pub->wait_for_readers(1, 30s)) << bridge.output();
  ASSERT_TRUE(odom_sub->wait_for_writers(1, 30s)) << bridge.output();
  ASSERT_TRUE(tf_sub->wait_for_writers(1, 30s)) << bridge.output();
  ASSERT_TRUE(map_sub->wait_for_writers(1, 30s)) << bridge.output();

  // Warm up: a volatile reader may miss samples written before it placed the
  // writer's first heartbeat; repeat an initialising-free probe until one arrives.
  bool warm = false;
  for (int i = 0; i < 100 && !warm; ++i) {
    ASSERT_TRUE(pose_pub->publish(pose(1000 + i, msg::TRACKING_METRIC)).ok());
    warm = odom_sub->wait_take(150ms).has_value();
  }
  ASSERT_TRUE(warm) << "no Odometry from the bridge in 15 s\n" << bridge.output();
  // The C clients too must be past their first sample (the same volatile-reader start).
  for (int i = 0; i < 100 && !(wait_for_output(c_odom, "\nodom ", 100ms) && wait_for_output(c_tf, "\ntf ", 100ms)); ++i)
    ASSERT_TRUE(pose_pub->publish(pose(2000 + i, msg::TRACKING_METRIC)).ok());
  ASSERT_TRUE(wait_for_output(c_odom, "\nodom ", 1s) && wait_for_output(c_tf, "\ntf ", 1s))
      << c_odom.output() << c_tf.output();
  while (odom_sub->wait_take(300ms)) {}
  while (tf_sub->wait_take(100ms)) {}

  const ros2bridge::Ros2Output reference{ros2bridge::OutputOptions{}};
  const msg::TrackingState states[] = {msg::TRACKING_INITIALISING, msg::TRACKING_UP_TO_SCALE, msg::TRACKING_METRIC,
                                       msg::TRACKING_METRIC, msg::TRACKING_LOST, msg::TRACKING_RELOCALISED};
  std::vector<ros2::Odometry> expected_odom;
  std::vector<ros2::TFMessage> expected_tf;
  for (int k = 0; k < 6; ++k) {
    const auto p = pose(k, states[k]);
    ASSERT_TRUE(pose_pub->publish(p).ok());
    if (auto o = reference.odometry(p)) expected_odom.push_back(*o);
    if (auto t = reference.tf(p)) expected_tf.push_back(*t);
  }
  ASSERT_EQ(expected_odom.size(), 5u);  // none while initialising
  for (std::size_t i = 0; i < expected_odom.size(); ++i) {
    auto got = odom_sub->wait_take(10s);
    ASSERT_TRUE(got.has_value()) << "Odometry " << i << " not received\n" << bridge.output();
    EXPECT_TRUE(*got == expected_odom[i]) << "Odometry " << i << " differs";
    EXPECT_EQ(got->child_frame_id(), "base_link");
  }
  for (std::size_t i = 0; i < expected_tf.size(); ++i) {
    auto got = tf_sub->wait_take(10s);
    ASSERT_TRUE(got.has_value()) << "TFMessage " << i << " not received";
    EXPECT_TRUE(*got == expected_tf[i]) << "TFMessage " << i << " differs";
  }
  EXPECT_FALSE(odom_sub->wait_take(300ms).has_value()) << "more Odometry than poses";
  // What the C clients decoded: the same values, every field.
  // Wait for the last samples' lines ("... SEC NANOSEC odom base_link ..." in both formats).
  const auto last_ns = std::to_string(expected_odom.back().header().stamp().nanosec());
  (void)wait_for_output(c_odom, " " + last_ns + " odom base_link", 10s);
  (void)wait_for_output(c_tf, " " + last_ns + " odom base_link", 10s);
  c_odom.terminate();
  c_tf.terminate();
  (void)c_odom.wait(10s);
  (void)c_tf.wait(10s);
  for (const auto& o : expected_odom) EXPECT_TRUE(has_line(c_odom.output(), odom_line(o))) << odom_line(o) << "\n" << c_odom.output().substr(0, 2000);
  for (const auto& t : expected_tf) EXPECT_TRUE(has_line(c_tf.output(), tf_line(t))) << tf_line(t);

  // The map: a snapshot then a delta; the cloud is the whole map each time.
  ros2bridge::Ros2Output map_reference{ros2bridge::OutputOptions{}};
  msg::MapPoints full;
  full.stamp_ns(1'700'000'000'500'000'000);
  full.full_snapshot(true);
  for (std::uint64_t id = 1; id <= 50; ++id) {
    msg::MapPoint m;
    m.id(id);
    m.p_world().x(0.1 * id);
    m.p_world().z(-1.0 * id);
    m.sigma_m(0.01f * id);
    full.points().push_back(m);
  }
  msg::MapPoints delta;
  delta.stamp_ns(full.stamp_ns() + 100'000'000);
  delta.full_snapshot(false);
  delta.points({full.points()[3]});
  delta.points()[0].p_world().y(7.0);
  delta.removed_ids({10, 11, 12});
  const auto expected_full = map_reference.map_cloud(full), expected_delta = map_reference.map_cloud(delta);
  ASSERT_TRUE(map_pub->publish(full).ok());
  ASSERT_TRUE(map_pub->publish(delta).ok());
  std::vector<ros2::PointCloud2> clouds;
  while (clouds.size() < 2) {
    auto got = map_sub->wait_take(10s);
    ASSERT_TRUE(got.has_value()) << "map cloud " << clouds.size() << " not received";
    clouds.push_back(std::move(*got));
  }
  EXPECT_TRUE(clouds[0] == expected_full);
  EXPECT_TRUE(clouds[1] == expected_delta);
  EXPECT_EQ(clouds[1].width(), 47u);
  EXPECT_EQ(odom_sub->counters().decode_errors + tf_sub->counters().decode_errors +
                map_sub->counters().decode_errors, 0u);
  bridge.terminate();
  EXPECT_EQ(bridge.wait(20s), 0) << bridge.output();
}

TEST(Ros2Bridge, HelpAndBadOptions) {
  Child help({kBridge, "--help"}, {}, log_path("omnislam_ros2_bridge_help.log"));
  ASSERT_EQ(help.wait(20s), 0) << help.output();
  for (const char* opt : {"--odom-topic", "--tf-topic", "--map-topic", "--map-frame", "--odom-frame", "--base-frame",
                          "--unknown-variance", "--no-tf", "--no-map", "--domain"})
    EXPECT_NE(help.output().find(opt), std::string::npos) << opt;
  Child bad_topic({kBridge, "--odom-topic", "/odom//x"}, {}, log_path("omnislam_ros2_bridge_bad.log"));
  EXPECT_EQ(bad_topic.wait(20s), 2);
  EXPECT_NE(bad_topic.output().find("'/odom//x'"), std::string::npos) << bad_topic.output();
  Child bad_frame({kBridge, "--base-frame", "odom"}, {}, log_path("omnislam_ros2_bridge_bad_frame.log"));
  EXPECT_EQ(bad_frame.wait(20s), 2);
  EXPECT_NE(bad_frame.output().find("must differ"), std::string::npos) << bad_frame.output();
}
