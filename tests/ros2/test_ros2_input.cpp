// omnislam-ros2-input as its own process (Cyclone DDS) fed by a stand-in
// driver here (Fast DDS) publishing ROS 2 sensor_msgs/Image,
// CompressedImage (PNG) and PointCloud2 (an Ouster-like layout) on rt/
// topics with ROS 2 sensor-data QoS: the calibration from --rig, and every
// image and scan on our topics equal to what Ros2Input makes in-process
// from the same messages (trace stage stamps aside), pixels and points
// equal to the driver's. Also --help and bad options.
// Domain: 202, or OMNISLAM_DOMAIN_ID + 2 (tests/transport/loopback.hpp).
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "common/camera/pinhole_radtan.hpp"
#include "common/camera/rig_io.hpp"
#include "common/core/subprocess.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/ros2_qos.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "services/ros2_bridge/ros2_input.hpp"
#include "tests/transport/loopback.hpp"

using namespace omnislam;
using namespace std::chrono_literals;
using transport::Publisher;
using transport::Subscriber;

namespace {

const std::string kInput = OMNISLAM_ROS2_INPUT;
const std::string kConfig = std::string(OMNISLAM_DEPLOY_DIR) + "/transport-loopback-fastdds.yaml";
constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;

template <class T>
auto must(Result<T> r) {
  EXPECT_TRUE(r.ok()) << r.message();
  return std::move(*r);
}
std::string tmp(const std::string& name) { return (std::filesystem::path(::testing::TempDir()) / name).string(); }

Rig rig() {
  Rig r;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  r.cameras.push_back({"front", Camera(PinholeRadtan<double>::make_default(), 32, 24), T});
  T.translation().x() = -0.2;
  r.cameras.push_back({"back", Camera(PinholeRadtan<double>::make_default(), 20, 10), T});
  r.lidar = RigLidar{"os_lidar", Eigen::Isometry3d::Identity()};
  return r;
}

ros2::Image rgb(int k) {
  ros2::Image m;
  m.header(ros2::make_header(kT0 + k * 100'000'000, "front_optical"));
  m.width(32);
  m.height(24);
  m.encoding("rgb8");
  m.step(96);
  std::vector<std::uint8_t> d(96 * 24);
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = static_cast<std::uint8_t>(i * 7 + k);
  m.data(d);
  return m;
}

ros2::CompressedImage png(int k) {
  cv::Mat img(10, 20, CV_8UC1);
  for (int r = 0; r < 10; ++r)
    for (int c = 0; c < 20; ++c) img.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(r * 20 + c + k);
  std::vector<std::uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(".png", img, bytes));
  ros2::CompressedImage m;
  m.header(ros2::make_header(kT0 + k * 100'000'000, "back_optical"));
  m.format("png");
  m.data(bytes);
  return m;
}

// Ouster-like: x y z float32 at 0 4 8, 4 bytes pad, intensity float32 @16,
// t uint32 ns @20, ring uint16 @24; point_step 32.
ros2::PointCloud2 cloud(int k) {
  ros2::PointCloud2 c;
  c.header(ros2::make_header(kT0 + k * 100'000'000 + 1, "os_lidar"));
  c.height(1);
  c.width(40);
  auto f = [](const char* n, std::uint32_t off, ros2::PointFieldType t) {
    ros2::PointField p;
    p.name(n);
    p.offset(off);
    p.datatype(static_cast<std::uint8_t>(t));
    p.count(1);
    return p;
  };
  using T = ros2::PointFieldType;
  c.fields({f("x", 0, T::FLOAT32), f("y", 4, T::FLOAT32), f("z", 8, T::FLOAT32), f("intensity", 16, T::FLOAT32),
            f("t", 20, T::UINT32), f("ring", 24, T::UINT16)});
  c.point_step(32);
  c.row_step(32 * 40);
  std::vector<std::uint8_t> d(32 * 40, 0);
  for (int i = 0; i < 40; ++i) {
    const float xyz[3] = {0.5f * i, -0.25f * i + k, 1.0f}, in = 3.0f * i;
    const std::uint32_t t = 2'500'000u * i;
    const std::uint16_t ring = static_cast<std::uint16_t>(i % 16);
    std::memcpy(&d[32 * i], xyz, 12);
    std::memcpy(&d[32 * i + 16], &in, 4);
    std::memcpy(&d[32 * i + 20], &t, 4);
    std::memcpy(&d[32 * i + 24], &ring, 2);
  }
  c.data(d);
  return c;
}

template <class M>
M without_stage_stamps(M m) {
  for (auto& s : m.trace().stages()) s.stamp_ns(0);
  return m;
}

}  // namespace

TEST(Ros2Input, AStandInDriverReachesOurTopicsThroughTheAdapter) {
  const int domain = fixtures::test_domain(202, 2);
  const std::string rig_file = tmp("omnislam_ros2_input_rig.yaml");
  ASSERT_TRUE(write_rig_yaml(rig(), rig_file).ok());
  Child input({kInput, "--config", kConfig, "--dds", "cyclone", "--domain", std::to_string(domain), "--rig", rig_file,
               "--image", "/front/image_raw", "--image", "/back/image_raw/compressed", "--cloud", "/os/points"},
              {}, tmp("omnislam_ros2_input.log"));
  ASSERT_TRUE(input.started()) << input.output();
  auto part = must(transport::create_participant(fixtures::loopback_config(transport::Backend::FastDds, domain)));
  const auto qos = transport::ros2_sensor_data_qos();
  auto front = must(Publisher<ros2::Image>::create(*part, "rt/front/image_raw", qos));
  auto back = must(Publisher<ros2::CompressedImage>::create(*part, "rt/back/image_raw/compressed", qos));
  auto points = must(Publisher<ros2::PointCloud2>::create(*part, "rt/os/points", qos));
  Subscriber<msg::Image>::Options many;
  many.queue_capacity = 64;
  auto cal_sub = must(Subscriber<msg::RigCalibration>::create(*part, topics::kRigCalibration, "calibration"));
  auto img0 = must(Subscriber<msg::Image>::create(*part, topics::camera_image(0), "sensor", many));
  auto img1 = must(Subscriber<msg::Image>::create(*part, topics::camera_image(1), "sensor", many));
  Subscriber<msg::PointCloud>::Options scans_opt;
  scans_opt.queue_capacity = 64;
  auto scans = must(Subscriber<msg::PointCloud>::create(*part, topics::kLidarScan, "sensor", scans_opt));
  ASSERT_TRUE(front->wait_for_readers(1, 60s)) << input.output();
  ASSERT_TRUE(back->wait_for_readers(1, 30s)) << input.output();
  ASSERT_TRUE(points->wait_for_readers(1, 30s)) << input.output();
  ASSERT_TRUE(img0->wait_for_writers(1, 30s) && img1->wait_for_writers(1, 30s) && scans->wait_for_writers(1, 30s))
      << input.output();

  // The calibration is the rig file's.
  auto cal = cal_sub->wait_take(20s);
  ASSERT_TRUE(cal.has_value()) << input.output();
  auto got_rig = must(msg::from_msg(*cal, "calibration"));
  ASSERT_EQ(got_rig.cameras.size(), 2u);
  EXPECT_EQ(got_rig.cameras[1].name, "back");
  EXPECT_NEAR(got_rig.cameras[1].T_rig_cam.translation().x(), -0.2, 1e-12);

  // Best effort: repeat a probe frame (stamp before the real ones) until it is through.
  bool warm = false;
  for (int i = 0; i < 100 && !warm; ++i) {
    ASSERT_TRUE(front->publish(rgb(-1)).ok());
    warm = img0->wait_take(150ms).has_value();
  }
  ASSERT_TRUE(warm) << "no image from the adapter in 15 s\n" << input.output();
  while (img0->wait_take(300ms)) {}

  // The reference: the same messages through Ros2Input here (with the probe's frame first).
  ros2bridge::Ros2Input reference(rig());
  ASSERT_TRUE(reference.image(rgb(-1), 0, "/front/image_raw").ok());
  const int kFrames = 4;
  std::vector<msg::Image> want0, want1;
  std::vector<msg::PointCloud> want_scans;
  for (int k = 0; k < kFrames; ++k) {
    ASSERT_TRUE(front->publish(rgb(k)).ok());
    ASSERT_TRUE(back->publish(png(k)).ok());
    ASSERT_TRUE(points->publish(cloud(k)).ok());
    want0.push_back(without_stage_stamps(must(reference.image(rgb(k), 0, "/front/image_raw"))));
    want1.push_back(without_stage_stamps(must(reference.image(png(k), 1, "/back/image_raw/compressed"))));
    want_scans.push_back(without_stage_stamps(must(reference.scan(cloud(k), "/os/points"))));
    std::this_thread::sleep_for(30ms);  // a driver's pace; keeps the best-effort stream in order
  }
  for (int k = 0; k < kFrames; ++k) {
    auto a = img0->wait_take(10s);
    auto b = img1->wait_take(10s);
    auto s = scans->wait_take(10s);
    ASSERT_TRUE(a && b && s) << "frame " << k << " incomplete\n" << input.output();
    EXPECT_TRUE(without_stage_stamps(*a) == want0[k]) << "camera 0 frame " << k;
    EXPECT_TRUE(without_stage_stamps(*b) == want1[k]) << "camera 1 frame " << k;
    EXPECT_TRUE(without_stage_stamps(*s) == want_scans[k]) << "scan " << k;
    // And against the driver's data directly.
    EXPECT_EQ(a->data(), rgb(k).data());
    EXPECT_EQ(b->encoding().to_string(), "png");
    EXPECT_EQ(b->data(), png(k).data());
    EXPECT_EQ(a->trace().exposure_ns(), kT0 + k * 100'000'000);
    EXPECT_EQ(a->trace().frame_seq(), b->trace().frame_seq());
    ASSERT_EQ(s->num_points(), 40u);
    EXPECT_EQ(s->xyz()[3 * 7 + 1], -0.25f * 7 + k);
    EXPECT_EQ(s->time_offset_ns()[39], 2'500'000 * 39);
    EXPECT_EQ(s->ring()[17], 1u);
    EXPECT_EQ(s->intensity()[5], 15.0f);
  }
  input.terminate();
  EXPECT_EQ(input.wait(20s), 0) << input.output();
}

TEST(Ros2Input, HelpAndBadOptions) {
  Child help({kInput, "--help"}, {}, tmp("omnislam_ros2_input_help.log"));
  ASSERT_EQ(help.wait(20s), 0) << help.output();
  for (const char* opt : {"--rig", "--image", "--cloud", "--reliable", "--domain"})
    EXPECT_NE(help.output().find(opt), std::string::npos) << opt;
  const std::string rig_file = tmp("omnislam_ros2_input_rig2.yaml");
  ASSERT_TRUE(write_rig_yaml(rig(), rig_file).ok());
  Child one({kInput, "--rig", rig_file, "--image", "/a"}, {}, tmp("omnislam_ros2_input_bad1.log"));
  EXPECT_EQ(one.wait(20s), 2);
  EXPECT_NE(one.output().find("1 topics for the 2 cameras"), std::string::npos) << one.output();
  Child bad({kInput, "--rig", rig_file, "--image", "/a", "--image", "/b c"}, {}, tmp("omnislam_ros2_input_bad2.log"));
  EXPECT_EQ(bad.wait(20s), 2);
  EXPECT_NE(bad.output().find("'/b c'"), std::string::npos) << bad.output();
  Child missing({kInput, "--rig", tmp("no_such_rig.yaml"), "--image", "/a"}, {}, tmp("omnislam_ros2_input_bad3.log"));
  EXPECT_EQ(missing.wait(20s), 2);
  EXPECT_NE(missing.output().find("no_such_rig.yaml"), std::string::npos) << missing.output();
}
