// omnislam-ros2-input: live ROS 2 camera and LiDAR topics (drivers) as our
// sensor topics, over DDS, with no ROS installed (docs/ros2.md "Input").
//   in:  --image TOPIC ... (sensor_msgs/Image; a topic ending in /compressed:
//        sensor_msgs/CompressedImage), --cloud TOPIC (sensor_msgs/PointCloud2),
//        ROS 2 sensor-data QoS (best effort, keep last 5) unless --reliable
//   out: omnislam/rig/calibration (RigCalibration from --rig, "calibration"),
//        omnislam/cam/<i>/image (Image, "sensor"), omnislam/lidar/scan (PointCloud, "sensor"),
//        omnislam/health (Health, service "ros2_input")
#include <thread>

#include <CLI/CLI.hpp>

#include "common/camera/rig_io.hpp"
#include "common/core/log.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/health.hpp"
#include "common/transport/ros2_qos.hpp"
#include "common/transport/service.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "services/ros2_bridge/ros2_input.hpp"

using namespace omnislam;
using namespace std::chrono_literals;
using transport::Publisher;
using transport::Subscriber;

namespace {
bool compressed(const std::string& topic) { return topic != "/compressed" && topic.ends_with("/compressed"); }
// One camera's input: either message type, taken from its subscriber.
struct CameraInput {
  std::string ros_topic;
  std::unique_ptr<Subscriber<ros2::Image>> raw;
  std::unique_ptr<Subscriber<ros2::CompressedImage>> packed;
  std::unique_ptr<Publisher<msg::Image>> out;
};
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"omnislam-ros2-input: ROS 2 camera images and point clouds (sensor_msgs/Image, "
               "CompressedImage, PointCloud2) as omnislam's sensor topics, directly over DDS"};
  transport::TransportCli tcli;
  transport::add_transport_options(app, tcli);
  std::string rig_file, rig_name = "ros2", cloud_topic, log_level = "info";
  std::vector<std::string> image_topics;
  bool reliable = false;
  app.add_option("--rig", rig_file, "rig YAML (docs/camera-models.md): the calibration published on "
                                    "omnislam/rig/calibration; camera i is the i-th --image")
      ->required();
  app.add_option("--rig-name", rig_name, "RigCalibration.rig_name")->capture_default_str();
  app.add_option("--image", image_topics,
                 "ROS 2 image topic of camera 0, 1, ... (repeat; sensor_msgs/Image, or "
                 "sensor_msgs/CompressedImage png/jpeg when the name ends in /compressed); "
                 "also comma-separated in one value")
      ->required()
      ->delimiter(',');
  app.add_option("--cloud", cloud_topic, "ROS 2 sensor_msgs/PointCloud2 topic of the LiDAR (any field layout)");
  app.add_flag("--reliable", reliable,
               "subscribe reliable, keep last 10 (ROS 2 default QoS) instead of sensor data (best effort, keep last 5)");
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  init_logging("ros2_input", log_level);
  transport::install_stop_handlers();

  auto rig = read_rig_yaml(rig_file);
  if (!rig) {
    log().error("--rig: {}", rig.error().message);
    return 2;
  }
  if (rig->cameras.size() != image_topics.size()) {
    log().error("--image: {} topics for the {} cameras of the rig {}", image_topics.size(), rig->cameras.size(),
                rig_file);
    return 2;
  }
  std::vector<std::string> image_dds;
  for (const auto& t : image_topics) {
    auto d = ros2::dds_topic(t);
    if (!d) {
      log().error("--image: {}", d.error().message);
      return 2;
    }
    image_dds.push_back(*d);
  }
  std::string cloud_dds;
  if (!cloud_topic.empty()) {
    auto d = ros2::dds_topic(cloud_topic);
    if (!d) {
      log().error("--cloud: {}", d.error().message);
      return 2;
    }
    cloud_dds = *d;
  }
  auto cfg = transport::resolve_transport(tcli);
  if (!cfg) {
    log().error("{}", cfg.error().message);
    return 2;
  }
  auto shell = transport::open_service(*cfg, "ros2_input");
  if (!shell) {
    log().error("{}", shell.error().message);
    return 1;
  }
  auto& part = *shell->participant;
  transport::HealthReporter& h = *shell->health;
  const transport::QosProfile qos = reliable ? transport::ros2_default_qos() : transport::ros2_sensor_data_qos();

  auto calib_pub = Publisher<msg::RigCalibration>::create(part, topics::kRigCalibration, "calibration");
  if (!calib_pub) {
    log().error("{}", calib_pub.error().message);
    return 1;
  }
  std::vector<CameraInput> cams(image_topics.size());
  for (std::size_t i = 0; i < cams.size(); ++i) {
    auto& c = cams[i];
    c.ros_topic = image_topics[i];
    Status st;
    if (compressed(c.ros_topic)) {
      auto s = Subscriber<ros2::CompressedImage>::create(part, image_dds[i], qos);
      if (s) c.packed = std::move(*s); else st = s.error();
    } else {
      auto s = Subscriber<ros2::Image>::create(part, image_dds[i], qos);
      if (s) c.raw = std::move(*s); else st = s.error();
    }
    auto p = Publisher<msg::Image>::create(part, topics::camera_image(static_cast<int>(i)), "sensor");
    if (p) c.out = std::move(*p); else st = p.error();
    if (!st) {
      log().error("{}", st.message());
      return 1;
    }
  }
  std::unique_ptr<Subscriber<ros2::PointCloud2>> cloud_sub;
  std::unique_ptr<Publisher<msg::PointCloud>> scan_pub;
  if (!cloud_dds.empty()) {
    auto s = Subscriber<ros2::PointCloud2>::create(part, cloud_dds, qos);
    auto p = Publisher<msg::PointCloud>::create(part, topics::kLidarScan, "sensor");
    if (!s || !p) {
      log().error("{}", !s ? s.error().message : p.error().message);
      return 1;
    }
    cloud_sub = std::move(*s);
    scan_pub = std::move(*p);
  }
  if (auto s = (*calib_pub)->publish(msg::to_msg(*rig, rig_name, now_ns())); !s) {
    log().error("{}", s.message());
    return 1;
  }
  log().info("{} cameras{} from ROS 2 ({}) -> omnislam/cam/<i>/image{}", cams.size(), cloud_sub ? " + LiDAR" : "",
             reliable ? "reliable" : "sensor data QoS", cloud_sub ? ", omnislam/lidar/scan" : "");
  h.set_state(msg::SERVICE_OK);

  ros2bridge::Ros2Input node(*rig);
  auto publish_image = [&](Result<msg::Image> m, CameraInput& c) {
    if (!m) {
      h.add("rejected");
      h.report_error(m.error().message);
      return;
    }
    if (auto s = c.out->publish(*m); !s) h.report_error(s.message());
    else h.add("images_in");
  };
  while (!transport::stop_requested()) {
    bool any = false;
    for (std::size_t i = 0; i < cams.size(); ++i) {
      auto& c = cams[i];
      if (c.raw)
        while (auto m = c.raw->take()) {
          any = true;
          publish_image(node.image(*m, static_cast<int>(i), c.ros_topic), c);
        }
      if (c.packed)
        while (auto m = c.packed->take()) {
          any = true;
          publish_image(node.image(*m, static_cast<int>(i), c.ros_topic), c);
        }
    }
    if (cloud_sub)
      while (auto m = cloud_sub->take()) {
        any = true;
        auto pc = node.scan(*m, cloud_topic);
        if (!pc) {
          h.add("rejected");
          h.report_error(pc.error().message);
        } else if (auto s = scan_pub->publish(*pc); !s) {
          h.report_error(s.message());
        } else {
          h.add("scans_in");
        }
      }
    if (!any) std::this_thread::sleep_for(1ms);
  }
  log().info("stopping");
  h.stop();
  return 0;
}
