// omnislam-ros2-bridge: our estimator output on ROS 2 topics, over DDS, with
// no ROS installed (docs/ros2.md "Output").
//   in:  omnislam/rig/pose (RigPose, "state"), omnislam/map/points (MapPoints, "state")
//   out: rt/odom (nav_msgs/Odometry, reliable, keep last 10), rt/tf
//        (tf2_msgs/TFMessage: map -> odom -> base_link, reliable, keep last 100),
//        rt/omnislam/map (sensor_msgs/PointCloud2, reliable, transient local, keep last 1),
//        omnislam/health (Health, service "ros2_bridge")
// ROS 2 nodes see them as /odom, /tf and /omnislam/map on ROS_DOMAIN_ID = --domain.
#include <CLI/CLI.hpp>

#include "common/core/log.hpp"
#include "common/msg/ros2.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/health.hpp"
#include "common/transport/ros2_qos.hpp"
#include "common/transport/service.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "services/ros2_bridge/ros2_output.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

int main(int argc, char** argv) {
  CLI::App app{"omnislam-ros2-bridge: publishes omnislam's poses, tf and map as ROS 2 topics "
               "(nav_msgs/Odometry, tf2_msgs/TFMessage, sensor_msgs/PointCloud2) directly over DDS"};
  transport::TransportCli tcli;
  transport::add_transport_options(app, tcli);
  ros2bridge::OutputOptions out;
  std::string odom_topic = "/odom", tf_topic = "/tf", map_topic = "/omnislam/map", log_level = "info";
  bool no_tf = false, no_map = false;
  app.add_option("--odom-topic", odom_topic, "ROS 2 topic of the nav_msgs/Odometry (DDS topic rt/...)")
      ->capture_default_str();
  app.add_option("--tf-topic", tf_topic, "ROS 2 topic of the tf2_msgs/TFMessage")->capture_default_str();
  app.add_option("--map-topic", map_topic, "ROS 2 topic of the map as sensor_msgs/PointCloud2")
      ->capture_default_str();
  app.add_option("--map-frame", out.map_frame, "tf frame of our world frame")->capture_default_str();
  app.add_option("--odom-frame", out.odom_frame, "tf frame of the odometry (map -> odom is the identity)")
      ->capture_default_str();
  app.add_option("--base-frame", out.base_frame, "tf frame of our rig")->capture_default_str();
  app.add_option("--unknown-variance", out.unknown_variance,
                 "diagonal variance for what is not known: lost pose, position up to scale, twist [m^2, rad^2]")
      ->capture_default_str();
  app.add_flag("--no-tf", no_tf, "do not publish tf");
  app.add_flag("--no-map", no_map, "do not publish the map");
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  init_logging("ros2_bridge", log_level);
  transport::install_stop_handlers();

  if (auto s = out.validate(); !s) {
    log().error("{}", s.message());
    return 2;
  }
  auto odom_dds = ros2::dds_topic(odom_topic), tf_dds = ros2::dds_topic(tf_topic), map_dds = ros2::dds_topic(map_topic);
  for (const auto* r : {&odom_dds, &tf_dds, &map_dds})
    if (!*r) {
      log().error("{}", r->message());
      return 2;
    }
  auto cfg = transport::resolve_transport(tcli);
  if (!cfg) {
    log().error("{}", cfg.error().message);
    return 2;
  }
  auto shell = transport::open_service(*cfg, "ros2_bridge");
  if (!shell) {
    log().error("{}", shell.error().message);
    return 1;
  }
  auto& part = *shell->participant;
  transport::HealthReporter& h = *shell->health;

  using transport::Publisher;
  using transport::Subscriber;
  auto odom_pub = Publisher<ros2::Odometry>::create(part, *odom_dds, transport::ros2_default_qos());
  auto tf_pub = Publisher<ros2::TFMessage>::create(part, *tf_dds, transport::ros2_tf_qos());
  auto map_pub = Publisher<ros2::PointCloud2>::create(part, *map_dds, transport::ros2_latched_qos());
  Subscriber<msg::RigPose>::Options pose_opts;
  pose_opts.queue_capacity = 64;
  auto pose_sub = Subscriber<msg::RigPose>::create(part, topics::kRigPose, "state", pose_opts);
  Subscriber<msg::MapPoints>::Options map_opts;
  map_opts.queue_capacity = 256;  // deltas must not be lost: each one changes the map kept here
  // --no-map: the map is neither read nor kept.
  using MapSub = std::unique_ptr<Subscriber<msg::MapPoints>>;
  auto map_sub = no_map ? Result<MapSub>(MapSub{})
                        : Subscriber<msg::MapPoints>::create(part, topics::kMapPoints, "state", map_opts);
  for (const Status& s : {odom_pub ? ok_status() : Status(odom_pub.error()), tf_pub ? ok_status() : Status(tf_pub.error()),
                          map_pub ? ok_status() : Status(map_pub.error()), pose_sub ? ok_status() : Status(pose_sub.error()),
                          map_sub ? ok_status() : Status(map_sub.error())})
    if (!s) {
      log().error("{}", s.message());
      return 1;
    }
  log().info("{} -> {} (+ {}), {} -> {}", topics::kRigPose, *odom_dds, no_tf ? "no tf" : *tf_dds,
             topics::kMapPoints, no_map ? "no map" : *map_dds);
  h.set_state(msg::SERVICE_OK);

  ros2bridge::Ros2Output node(out);
  std::uint64_t last_pose_drops = 0, last_map_drops = 0;
  auto report = [&](const Status& s, const char* counter) {
    if (!s) h.report_error(s.message());
    else h.add(counter);
  };
  while (!transport::stop_requested()) {
    if (auto pose = (*pose_sub)->wait_take(20ms)) {
      if (auto o = node.odometry(*pose)) report((*odom_pub)->publish(*o), "odometry_out");
      if (!no_tf)
        if (auto t = node.tf(*pose)) report((*tf_pub)->publish(*t), "tf_out");
    }
    if (*map_sub) {
      while (auto m = (*map_sub)->take()) report((*map_pub)->publish(node.map_cloud(*m)), "map_out");
      // Lost map deltas leave the map kept here wrong until the next full snapshot: say so.
      const auto mc = (*map_sub)->counters();
      if (mc.dropped != last_map_drops) {
        h.report_error("dropped " + std::to_string(mc.dropped - last_map_drops) + " " + topics::kMapPoints +
                       " messages (too slow); the map may be incomplete until the next full snapshot");
        last_map_drops = mc.dropped;
      }
    }
    const auto pc = (*pose_sub)->counters();
    if (pc.dropped != last_pose_drops) {
      h.add("poses_dropped", pc.dropped - last_pose_drops);
      last_pose_drops = pc.dropped;
    }
  }
  log().info("stopping");
  h.stop();  // SERVICE_STOPPING delivered while the writers still exist
  return 0;
}
