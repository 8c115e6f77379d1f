// The round trip: a stand-in ROS 2 driver (this test, Fast DDS)
// publishes a rendered sequence (omnislam-simulate, ladybug5 x0.25 with a
// 32-beam LiDAR) as ROS 2 sensor_msgs/Image and PointCloud2 on rt/ topics;
// omnislam-ros2-input (Cyclone DDS) turns them into our topics; the pipeline
// services (trackers, depth registration, budget manager, pose optimiser:
// the lockstep settings of deploy/launch/pipeline.yaml) run as processes.
// The driver sends frame k+1 only after the pose of frame k (as the lockstep
// replayer does). Every pose must equal, bit for bit, the in-process run of
// the same sequence from our native dataset reader (services/pipeline): the
// ROS 2 path changes nothing the estimator sees.
// Domain: 203, or OMNISLAM_DOMAIN_ID + 3 (tests/transport/loopback.hpp).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <set>

#include "common/camera/rig_io.hpp"
#include "common/dataset/dataset.hpp"
#include "common/msg/ros2.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/ros2_qos.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "services/sensor_replayer/image_wire.hpp"
#include "tests/integration/pipeline_fixture.hpp"
#include "tests/transport/loopback.hpp"

using namespace omnislam;
using namespace std::chrono_literals;
using transport::Publisher;
using transport::Subscriber;

namespace {

template <class T>
auto must(Result<T> r) {
  EXPECT_TRUE(r.ok()) << r.message();
  return std::move(*r);
}
std::string tmp(const std::string& name) { return (std::filesystem::path(::testing::TempDir()) / name).string(); }

// The driver's messages, from our dataset events (pixels as the replayer puts them on the wire).
ros2::Image ros_image(const dataset::ImageEvent& e) {
  ros2::Image m;
  m.header(ros2::make_header(e.stamp_ns, "cam" + std::to_string(e.camera_index)));
  m.width(e.width);
  m.height(e.height);
  m.encoding(e.encoding);
  m.step(e.step);
  m.data(e.data);
  return m;
}
// x y z intensity float32 @0 4 8 12, ring uint16 @16, t uint32 ns @20 (Ouster-like).
ros2::PointCloud2 ros_cloud(const dataset::ScanEvent& s) {
  ros2::PointCloud2 c;
  c.header(ros2::make_header(s.stamp_ns, "lidar"));
  c.height(1);
  c.width(static_cast<std::uint32_t>(s.num_points()));
  auto f = [](const char* n, std::uint32_t off, ros2::PointFieldType t) {
    ros2::PointField p;
    p.name(n);
    p.offset(off);
    p.datatype(static_cast<std::uint8_t>(t));
    p.count(1);
    return p;
  };
  using T = ros2::PointFieldType;
  c.fields({f("x", 0, T::FLOAT32), f("y", 4, T::FLOAT32), f("z", 8, T::FLOAT32)});
  if (!s.intensity.empty()) c.fields().push_back(f("intensity", 12, T::FLOAT32));
  if (!s.ring.empty()) c.fields().push_back(f("ring", 16, T::UINT16));
  if (!s.time_offset_ns.empty()) c.fields().push_back(f("t", 20, T::UINT32));
  c.point_step(24);
  c.row_step(24 * c.width());
  std::vector<std::uint8_t> d(c.row_step(), 0);
  for (std::size_t i = 0; i < s.num_points(); ++i) {
    std::memcpy(&d[24 * i], &s.xyz[3 * i], 12);
    if (!s.intensity.empty()) std::memcpy(&d[24 * i + 12], &s.intensity[i], 4);
    if (!s.ring.empty()) std::memcpy(&d[24 * i + 16], &s.ring[i], 2);
    if (!s.time_offset_ns.empty()) {
      EXPECT_GE(s.time_offset_ns[i], 0);  // the simulator's sweep: uint32 ns since its start
      const auto t = static_cast<std::uint32_t>(s.time_offset_ns[i]);
      std::memcpy(&d[24 * i + 20], &t, 4);
    }
  }
  c.data(std::move(d));
  return c;
}

}  // namespace

TEST(Ros2RoundTrip, ARos2DriverThroughTheAdapterGivesTheNativePosesBitForBit) {
  const std::string dataset = integration::simulate(tmp("omnislam_ros2_roundtrip_seq"), 0.8, 5);
  ASSERT_TRUE(std::filesystem::exists(dataset + "/rig.yaml"));
  const auto reference = integration::reference_poses(dataset);
  ASSERT_GE(reference.size(), 5u);
  // Not a trivial reference: tracking metric (LiDAR) and moving.
  int metric = 0;
  for (const auto& [k, p] : reference) metric += p.state == msg::TRACKING_METRIC;
  EXPECT_GE(metric, 3);
  const auto& first = reference.begin()->second;
  const auto& last = reference.rbegin()->second;
  EXPECT_GT(std::abs(last.t[0] - first.t[0]) + std::abs(last.t[1] - first.t[1]) + std::abs(last.t[2] - first.t[2]), 1e-3);

  auto rig = must(read_rig_yaml(dataset + "/rig.yaml"));
  const int cams = static_cast<int>(rig.cameras.size());
  ASSERT_TRUE(rig.lidar.has_value());
  const int domain = fixtures::test_domain(203, 3);
  const std::string config = std::string(OMNISLAM_DEPLOY_DIR) + "/transport-loopback-fastdds.yaml";
  auto service = [&](std::vector<std::string> argv, const std::string& name, const std::string& dds = "fastdds") {
    argv.insert(argv.end(), {"--config", config, "--dds", dds, "--domain", std::to_string(domain)});
    return std::make_unique<Child>(argv, std::vector<std::string>{}, tmp("omnislam_ros2_rt_" + name + ".log"));
  };
  std::vector<std::string> input_argv = {OMNISLAM_BIN "/omnislam-ros2-input", "--rig", dataset + "/rig.yaml",
                                         "--cloud", "/lidar/points", "--reliable"};
  for (int i = 0; i < cams; ++i) input_argv.insert(input_argv.end(), {"--image", "/cam" + std::to_string(i) + "/image_raw"});
  std::vector<std::unique_ptr<Child>> procs;
  procs.push_back(service(input_argv, "input", "cyclone"));
  for (int i = 0; i < cams; ++i)
    procs.push_back(service({OMNISLAM_BIN "/omnislam-tracker", "--camera", std::to_string(i)}, "tracker" + std::to_string(i)));
  procs.push_back(service({OMNISLAM_BIN "/omnislam-depth-registration", "--wait-for-scan-ms", "1000", "--pose-wait-ms", "1000"}, "depth"));
  procs.push_back(service({OMNISLAM_BIN "/omnislam-budget-manager", "--feedback-wait-ms", "100", "--frame-wait-ms", "5000"}, "budget"));
  procs.push_back(service({OMNISLAM_BIN "/omnislam-pose-optimiser"}, "optimiser"));
  auto outputs = [&] {
    std::string s;
    for (auto& p : procs) s += p->output().substr(0, 3000) + "\n----\n";
    return s;
  };
  for (auto& p : procs) ASSERT_TRUE(p->started()) << p->output();

  auto part = must(transport::create_participant(fixtures::loopback_config(transport::Backend::FastDds, domain)));
  std::vector<std::unique_ptr<Publisher<ros2::Image>>> image_pubs;
  for (int i = 0; i < cams; ++i)
    image_pubs.push_back(must(Publisher<ros2::Image>::create(*part, "rt/cam" + std::to_string(i) + "/image_raw",
                                                              transport::ros2_default_qos())));
  auto cloud_pub = must(Publisher<ros2::PointCloud2>::create(*part, "rt/lidar/points", transport::ros2_default_qos()));
  Subscriber<msg::RigPose>::Options many;
  many.queue_capacity = 1000;
  auto pose_sub = must(Subscriber<msg::RigPose>::create(*part, topics::kRigPose, "state", many));
  Subscriber<msg::Health>::Options hopt;
  hopt.queue_capacity = 1000;
  auto health = must(Subscriber<msg::Health>::create(*part, topics::kHealth, "health", hopt));

  // Start when every service reports OK (it has the calibration and its readers), as the launcher does.
  std::set<std::string> ok;
  const auto until = std::chrono::steady_clock::now() + 120s;
  while (static_cast<int>(ok.size()) < cams + 4 && std::chrono::steady_clock::now() < until) {
    if (auto h = health->wait_take(200ms)) {
      if (h->state() == msg::SERVICE_OK) ok.insert(h->service().to_string());
      else ok.erase(h->service().to_string());
    }
  }
  ASSERT_EQ(static_cast<int>(ok.size()), cams + 4) << ::testing::PrintToString(ok) << "\n" << outputs();
  for (auto& p : image_pubs) ASSERT_TRUE(p->wait_for_readers(1, 30s));
  ASSERT_TRUE(cloud_pub->wait_for_readers(1, 30s));
  std::this_thread::sleep_for(500ms);  // discovery of the reliable readers settles (the replayer's match_settle)

  // The driver: dataset order, frame by frame; frame k+1 after frame k's pose.
  auto ds = must(dataset::open_dataset(dataset));
  std::map<std::uint64_t, integration::PoseRecord> got;
  std::int64_t frame_stamp = 0;
  std::uint64_t frame = 0;
  bool open = false;
  auto wait_pose = [&](std::uint64_t k) {
    const auto end = std::chrono::steady_clock::now() + 30s;
    while (!got.count(k) && std::chrono::steady_clock::now() < end)
      if (auto p = pose_sub->wait_take(100ms)) got[p->trace().frame_seq()] = integration::record_of(*p);
    return got.count(k) > 0;
  };
  while (true) {
    auto e = ds->next();
    ASSERT_TRUE(e.ok()) << e.message();
    if (!*e) break;
    if (auto* im = std::get_if<dataset::ImageEvent>(&**e)) {
      if (open && im->stamp_ns != frame_stamp) {
        ASSERT_TRUE(wait_pose(frame)) << "no pose for frame " << frame << "\n" << outputs();
        ++frame;
      }
      open = true;
      frame_stamp = im->stamp_ns;
      ASSERT_TRUE(replay::encode_for_wire(*im, "raw").ok());
      ASSERT_TRUE(image_pubs[im->camera_index]->publish(ros_image(*im)).ok());
    } else if (auto* sc = std::get_if<dataset::ScanEvent>(&**e)) {
      ASSERT_TRUE(cloud_pub->publish(ros_cloud(*sc)).ok());
    }
  }
  if (open) {
    ASSERT_TRUE(wait_pose(frame)) << "no pose for the last frame\n" << outputs();
  }
  for (auto& p : procs) p->terminate();
  for (auto& p : procs) (void)p->wait(20s);
  EXPECT_EQ(integration::compare_exactly(reference, got, "ROS 2 round trip"), 0) << outputs();
}
