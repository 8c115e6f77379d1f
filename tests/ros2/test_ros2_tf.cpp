// ROS 2 bags: T_rig_cam and T_rig_lidar from /tf_static (a chain of static
// transforms from the rig frame, default base_link, to each image's and the
// point cloud's header.frame_id), checked against poses worked out by hand;
// the rig frame option; a warning (identity, no LiDAR) only where the bag
// does not say. The bags are built here (tests/ros2/ros2_bag_writer.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "common/dataset/dataset.hpp"
#include "tests/ros2/ros2_bag_writer.hpp"

using namespace omnislam;

namespace {

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;

ros2::TransformStamped edge(const std::string& parent, const std::string& child, Eigen::Vector3d t,
                            Eigen::Quaterniond q) {
  ros2::TransformStamped e;
  e.header(ros2::make_header(kT0, parent));
  e.child_frame_id(child);
  e.transform().translation().x(t.x());
  e.transform().translation().y(t.y());
  e.transform().translation().z(t.z());
  e.transform().rotation().x(q.x());
  e.transform().rotation().y(q.y());
  e.transform().rotation().z(q.z());
  e.transform().rotation().w(q.w());
  return e;
}

ros2::Image image(const std::string& frame, std::int64_t t) {
  ros2::Image m;
  m.header(ros2::make_header(t, frame));
  m.height(2);
  m.width(3);
  m.encoding("mono8");
  m.step(3);
  m.data(std::vector<std::uint8_t>(6, 7));
  return m;
}

ros2::PointCloud2 cloud(const std::string& frame, std::int64_t t) {
  ros2::PointCloud2 m;
  m.header(ros2::make_header(t, frame));
  m.height(1);
  m.width(1);
  for (const char* n : {"x", "y", "z"}) {
    ros2::PointField f;
    f.name(n);
    f.offset(static_cast<std::uint32_t>(4 * m.fields().size()));
    f.datatype(static_cast<std::uint8_t>(ros2::PointFieldType::FLOAT32));
    f.count(1);
    m.fields().push_back(f);
  }
  m.point_step(12);
  m.row_step(12);
  m.data(std::vector<std::uint8_t>(12, 0));
  return m;
}

// base_link -> cam0_link: 0.1 0.2 0.3 m, yaw +90 deg; cam0_link -> cam0_optical:
// the ROS optical rotation (z forward = link x, x right = link -y, y down = link -z);
// base_link -> cam1: 1 m back, no rotation (a second /tf_static message);
// base_link -> velodyne: 1.5 m up, rolled 180 deg. cam2 has no transform.
std::string write_bag(const std::string& name, bool with_tf, bool damaged = false) {
  const std::string path = (std::filesystem::path(::testing::TempDir()) / name).string();
  omnislam::testing::Ros2BagWriter w(path);
  const double h = std::sqrt(0.5);
  if (with_tf) {
    ros2::TFMessage a;
    a.transforms().push_back(edge("base_link", "cam0_link", {0.1, 0.2, 0.3}, Eigen::Quaterniond(h, 0, 0, h)));
    a.transforms().push_back(edge("cam0_link", "cam0_optical", {0, 0, 0}, Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5)));
    a.transforms().push_back(edge("/base_link", "velodyne", {0, 0, 1.5}, Eigen::Quaterniond(0, 1, 0, 0)));
    if (damaged) a.transforms().push_back(edge("base_link", "cam2_optical", {0, 0, 0}, Eigen::Quaterniond(0, 0, 0, 0)));
    w.write("/tf_static", "tf2_msgs/msg/TFMessage", a, 1);
    ros2::TFMessage b;
    b.transforms().push_back(edge("base_link", "cam1", {-1, 0, 0}, Eigen::Quaterniond::Identity()));
    w.write("/tf_static", "tf2_msgs/msg/TFMessage", b, 2);
  }
  for (int k = 0; k < 2; ++k) {
    const std::int64_t t = kT0 + k * 100'000'000;
    w.write("/cam0/image_raw", "sensor_msgs/msg/Image", image("cam0_optical", t), 10 + k);
    w.write("/cam1/image_raw", "sensor_msgs/msg/Image", image("cam1", t), 10 + k);
    w.write("/cam2/image_raw", "sensor_msgs/msg/Image", image("cam2_optical", t), 10 + k);
    w.write("/points", "sensor_msgs/msg/PointCloud2", cloud("velodyne", t), 10 + k);
  }
  w.close();
  return path;
}

struct Opened {
  dataset::CalibrationEvent cal;
  std::vector<std::string> tf_warnings;  // warnings about tf / frames
};

Opened open(const std::string& path, const std::string& rig_frame = "base_link") {
  Opened o;
  dataset::DatasetOptions opt;
  opt.ros2_rig_frame = rig_frame;
  opt.on_warning = [&](const std::string& w) {
    if (w.find("CameraInfo") == std::string::npos) o.tf_warnings.push_back(w);
  };
  auto r = dataset::open_dataset(path, opt);
  EXPECT_TRUE(r.ok()) << r.message();
  if (!r) return o;
  auto e = (*r)->next();
  EXPECT_TRUE(e.ok() && *e && std::holds_alternative<dataset::CalibrationEvent>(**e));
  if (e.ok() && *e) o.cal = std::get<dataset::CalibrationEvent>(**e);
  // Every scan carries the LiDAR's name.
  while (auto n = (*r)->next()) {
    if (!*n) break;
    if (auto* s = std::get_if<dataset::ScanEvent>(&**n); s && o.cal.rig.lidar) {
      EXPECT_EQ(s->sensor_name, o.cal.rig.lidar->name);
    }
  }
  return o;
}

void expect_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const std::string& what) {
  EXPECT_LT((a - b).norm(), 1e-12) << what << ": " << a.transpose() << " vs " << b.transpose();
}

}  // namespace

TEST(Ros2BagTf, CameraAndLidarPosesComeFromTheStaticTransformChain) {
  const auto o = open(write_bag("omnislam_ros2_tf.mcap", true));
  ASSERT_EQ(o.cal.rig.cameras.size(), 3u);
  const auto& c0 = o.cal.rig.cameras[0];  // /cam0/image_raw (sorted topics)
  EXPECT_EQ(c0.name, "/cam0/image_raw");
  // By hand: the optical axis z of cam0 is cam0_link's x, which yaw +90 turns
  // into base_link's y; its x (right) is link -y -> base +x; its origin is the link's.
  expect_near(c0.T_rig_cam.linear() * Eigen::Vector3d::UnitZ(), {0, 1, 0}, "cam0 optical axis");
  expect_near(c0.T_rig_cam.linear() * Eigen::Vector3d::UnitX(), {1, 0, 0}, "cam0 x (right)");
  expect_near(c0.T_rig_cam.linear() * Eigen::Vector3d::UnitY(), {0, 0, -1}, "cam0 y (down)");
  expect_near(c0.T_rig_cam.translation(), {0.1, 0.2, 0.3}, "cam0 origin");
  // cam1 from the second /tf_static message.
  expect_near(o.cal.rig.cameras[1].T_rig_cam.translation(), {-1, 0, 0}, "cam1 origin");
  EXPECT_TRUE(o.cal.rig.cameras[1].T_rig_cam.linear().isIdentity(1e-12));
  // cam2: no transform -> identity, and one warning naming its topic and frame.
  EXPECT_TRUE(o.cal.rig.cameras[2].T_rig_cam.matrix().isIdentity(0));
  ASSERT_EQ(o.tf_warnings.size(), 1u) << ::testing::PrintToString(o.tf_warnings);
  EXPECT_NE(o.tf_warnings[0].find("/cam2/image_raw"), std::string::npos) << o.tf_warnings[0];
  EXPECT_NE(o.tf_warnings[0].find("'cam2_optical'"), std::string::npos) << o.tf_warnings[0];
  EXPECT_NE(o.tf_warnings[0].find("'base_link'"), std::string::npos) << o.tf_warnings[0];
  // The LiDAR (its parent written "/base_link" as converted bags do): rolled 180 deg, 1.5 m up.
  ASSERT_TRUE(o.cal.rig.lidar.has_value());
  EXPECT_EQ(o.cal.rig.lidar->name, "velodyne");
  expect_near(o.cal.rig.lidar->T_rig_lidar.translation(), {0, 0, 1.5}, "lidar origin");
  expect_near(o.cal.rig.lidar->T_rig_lidar.linear() * Eigen::Vector3d::UnitZ(), {0, 0, -1}, "lidar z");
  expect_near(o.cal.rig.lidar->T_rig_lidar.linear() * Eigen::Vector3d::UnitY(), {0, -1, 0}, "lidar y");
  EXPECT_NE(o.cal.lidar_source.find("/tf_static"), std::string::npos);
  EXPECT_EQ(o.cal.rig_frame, "tf frame 'base_link'");
}

TEST(Ros2BagTf, TheRigFrameIsAnOption) {
  const auto o = open(write_bag("omnislam_ros2_tf_velodyne.mcap", true), "velodyne");
  ASSERT_EQ(o.cal.rig.cameras.size(), 3u);
  // cam0's origin (0.1, 0.2, 0.3) in base_link, seen from the velodyne (at
  // 0 0 1.5, rolled 180 deg: y and z flip): (0.1, -0.2, 1.2).
  expect_near(o.cal.rig.cameras[0].T_rig_cam.translation(), {0.1, -0.2, 1.2}, "cam0 in velodyne");
  expect_near(o.cal.rig.cameras[0].T_rig_cam.linear() * Eigen::Vector3d::UnitZ(), {0, -1, 0}, "cam0 axis");
  ASSERT_TRUE(o.cal.rig.lidar.has_value());
  EXPECT_TRUE(o.cal.rig.lidar->T_rig_lidar.matrix().isIdentity(0));  // the rig frame itself
}

TEST(Ros2BagTf, WithoutTfStaticEverySensorIsNamedInAWarning) {
  const auto o = open(write_bag("omnislam_ros2_no_tf.mcap", false));
  ASSERT_EQ(o.cal.rig.cameras.size(), 3u);
  for (const auto& c : o.cal.rig.cameras) EXPECT_TRUE(c.T_rig_cam.matrix().isIdentity(0)) << c.name;
  EXPECT_FALSE(o.cal.rig.lidar.has_value());
  ASSERT_EQ(o.tf_warnings.size(), 4u) << ::testing::PrintToString(o.tf_warnings);
  for (const char* topic : {"/cam0/image_raw", "/cam1/image_raw", "/cam2/image_raw", "/points"}) {
    int n = 0;
    for (const auto& w : o.tf_warnings) n += w.find(topic) != std::string::npos && w.find("no /tf_static") != std::string::npos;
    EXPECT_EQ(n, 1) << topic;
  }
}

TEST(Ros2BagTf, ADamagedTransformIsSkippedWithAWarningNamingIt) {
  const auto o = open(write_bag("omnislam_ros2_tf_damaged.mcap", true, true));
  ASSERT_EQ(o.cal.rig.cameras.size(), 3u);
  expect_near(o.cal.rig.cameras[0].T_rig_cam.translation(), {0.1, 0.2, 0.3}, "cam0 origin");
  bool named = false;
  for (const auto& w : o.tf_warnings)
    named |= w.find("'base_link' -> 'cam2_optical'") != std::string::npos && w.find("zero rotation") != std::string::npos;
  EXPECT_TRUE(named) << ::testing::PrintToString(o.tf_warnings);
}
