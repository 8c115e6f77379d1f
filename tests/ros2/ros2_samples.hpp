// Sample ROS 2 messages with distinct values in every field (sample k), for
// the DDS round trips of the ROS 2 room.
#pragma once

#include <cstdint>
#include <string>

#include "common/msg/ros2.hpp"

namespace omnislam::testing {

template <class T>
T make_ros2_sample(int k);

namespace ros2_detail {
namespace r = omnislam::ros2;
inline r::Header header(int k, const std::string& frame) {
  return r::make_header(1'700'000'000'000'000'000 + k * 1'000'003, frame + std::to_string(k));
}
inline r::Pose pose(int k) {
  r::Pose p;
  p.position().x(k + 0.5);
  p.position().y(-k * 0.25);
  p.position().z(1e-3 * k);
  p.orientation().x(0.1);
  p.orientation().y(0.2 * k);
  p.orientation().z(-0.3);
  p.orientation().w(0.9);
  return p;
}
inline std::array<double, 36> cov(int k) {
  std::array<double, 36> c{};
  for (int i = 0; i < 36; ++i) c[i] = (i % 7 == 0) ? 1.0 + k + i : 1e-4 * i - k;
  return c;
}
inline std::vector<std::uint8_t> bytes(std::size_t n, int k) {
  std::vector<std::uint8_t> b(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = static_cast<std::uint8_t>(i * 31 + k);
  return b;
}
inline r::TransformStamped transform(int k) {
  r::TransformStamped t;
  t.header(header(k, "parent"));
  t.child_frame_id("child_" + std::to_string(k));
  t.transform().translation().x(k);
  t.transform().translation().y(2.5);
  t.transform().translation().z(-k * 0.125);
  t.transform().rotation(pose(k).orientation());
  return t;
}
}  // namespace ros2_detail

template <>
inline ros2::Image make_ros2_sample<ros2::Image>(int k) {
  ros2::Image m;
  m.header(ros2_detail::header(k, "cam"));
  m.height(4 + k);
  m.width(7);
  m.encoding("rgb8");
  m.step(21);
  m.data(ros2_detail::bytes(21u * m.height(), k));
  return m;
}
template <>
inline ros2::CompressedImage make_ros2_sample<ros2::CompressedImage>(int k) {
  ros2::CompressedImage m;
  m.header(ros2_detail::header(k, "cam"));
  m.format(k % 2 ? "png" : "jpeg");
  m.data(ros2_detail::bytes(13u + k, k));
  return m;
}
template <>
inline ros2::CameraInfo make_ros2_sample<ros2::CameraInfo>(int k) {
  ros2::CameraInfo m;
  m.header(ros2_detail::header(k, "cam"));
  m.height(480);
  m.width(640 + k);
  m.distortion_model("plumb_bob");
  m.d({0.1 * k, -0.2, 0.001, 0.002, 0.0});
  for (int i = 0; i < 9; ++i) m.k()[i] = m.r()[i] = 10.0 * i + k;
  for (int i = 0; i < 12; ++i) m.p()[i] = -1.5 * i + k;
  m.binning_x(k);
  m.roi().width(3);
  m.roi().do_rectify(k % 2 == 1);
  return m;
}
template <>
inline ros2::PointCloud2 make_ros2_sample<ros2::PointCloud2>(int k) {
  ros2::PointCloud2 m;
  m.header(ros2_detail::header(k, "lidar"));
  m.height(1);
  m.width(5 + k);
  const char* names[] = {"x", "y", "z", "intensity"};
  for (int i = 0; i < 4; ++i) {
    ros2::PointField f;
    f.name(names[i]);
    f.offset(4 * i);
    f.datatype(static_cast<std::uint8_t>(ros2::PointFieldType::FLOAT32));
    f.count(1);
    m.fields().push_back(f);
  }
  m.point_step(16);
  m.row_step(16 * m.width());
  m.data(ros2_detail::bytes(m.row_step(), k));
  m.is_dense(k % 2 == 0);
  return m;
}
template <>
inline ros2::PoseStamped make_ros2_sample<ros2::PoseStamped>(int k) {
  ros2::PoseStamped m;
  m.header(ros2_detail::header(k, "map"));
  m.pose(ros2_detail::pose(k));
  return m;
}
template <>
inline ros2::PoseWithCovarianceStamped make_ros2_sample<ros2::PoseWithCovarianceStamped>(int k) {
  ros2::PoseWithCovarianceStamped m;
  m.header(ros2_detail::header(k, "map"));
  m.pose().pose(ros2_detail::pose(k));
  m.pose().covariance(ros2_detail::cov(k));
  return m;
}
template <>
inline ros2::TransformStamped make_ros2_sample<ros2::TransformStamped>(int k) {
  return ros2_detail::transform(k);
}
template <>
inline ros2::Odometry make_ros2_sample<ros2::Odometry>(int k) {
  ros2::Odometry m;
  m.header(ros2_detail::header(k, "odom"));
  m.child_frame_id("base_link");
  m.pose().pose(ros2_detail::pose(k));
  m.pose().covariance(ros2_detail::cov(k));
  m.twist().twist().linear().x(0.5 * k);
  m.twist().twist().angular().z(-0.25);
  m.twist().covariance(ros2_detail::cov(-k));
  return m;
}
template <>
inline ros2::TFMessage make_ros2_sample<ros2::TFMessage>(int k) {
  ros2::TFMessage m;
  for (int i = 0; i <= k + 1; ++i) m.transforms().push_back(ros2_detail::transform(10 * k + i));
  return m;
}

}  // namespace omnislam::testing
