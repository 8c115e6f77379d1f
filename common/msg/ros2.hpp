// ROS 2 message types on the DDS wire, without ROS (docs/ros2.md).
//
// The classes are generated from idl/ros2/ by fastddsgen at build time, like
// the contract's (common/msg/messages.hpp), and go through the same
// msg::encode / msg::decode (plain CDR) and the same typed Publisher /
// Subscriber over either DDS vendor. Here: their DDS type names (those ROS 2's
// rmw layers register, "sensor_msgs::msg::dds_::Image_"), short aliases in
// omnislam::ros2, and the conversions every adapter needs (topic names, stamps,
// point fields, quaternion defaults).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "common/core/result.hpp"
#include "common/msg/messages.hpp"
#include "ros2/builtin_interfaces.h"  // generated: idl/ros2/builtin_interfaces.idl
#include "ros2/geometry_msgs.h"       // generated: idl/ros2/geometry_msgs.idl
#include "ros2/nav_msgs.h"            // generated: idl/ros2/nav_msgs.idl
#include "ros2/sensor_msgs.h"         // generated: idl/ros2/sensor_msgs.idl
#include "ros2/std_msgs.h"            // generated: idl/ros2/std_msgs.idl
#include "ros2/tf2_msgs.h"            // generated: idl/ros2/tf2_msgs.idl

namespace omnislam::ros2 {

using Time = ::builtin_interfaces::msg::dds_::Time_;
using Header = ::std_msgs::msg::dds_::Header_;
using Image = ::sensor_msgs::msg::dds_::Image_;
using CompressedImage = ::sensor_msgs::msg::dds_::CompressedImage_;
using RegionOfInterest = ::sensor_msgs::msg::dds_::RegionOfInterest_;
using CameraInfo = ::sensor_msgs::msg::dds_::CameraInfo_;
using PointField = ::sensor_msgs::msg::dds_::PointField_;
using PointCloud2 = ::sensor_msgs::msg::dds_::PointCloud2_;
using Vector3 = ::geometry_msgs::msg::dds_::Vector3_;
using Point = ::geometry_msgs::msg::dds_::Point_;
using Quaternion = ::geometry_msgs::msg::dds_::Quaternion_;
using Pose = ::geometry_msgs::msg::dds_::Pose_;
using PoseStamped = ::geometry_msgs::msg::dds_::PoseStamped_;
using PoseWithCovariance = ::geometry_msgs::msg::dds_::PoseWithCovariance_;
using PoseWithCovarianceStamped = ::geometry_msgs::msg::dds_::PoseWithCovarianceStamped_;
using Twist = ::geometry_msgs::msg::dds_::Twist_;
using TwistWithCovariance = ::geometry_msgs::msg::dds_::TwistWithCovariance_;
using Transform = ::geometry_msgs::msg::dds_::Transform_;
using TransformStamped = ::geometry_msgs::msg::dds_::TransformStamped_;
using Odometry = ::nav_msgs::msg::dds_::Odometry_;
using TFMessage = ::tf2_msgs::msg::dds_::TFMessage_;

/// sensor_msgs/msg/PointField datatype constants (PointField.msg).
enum class PointFieldType : std::uint8_t {
  INT8 = 1, UINT8 = 2, INT16 = 3, UINT16 = 4, INT32 = 5, UINT32 = 6, FLOAT32 = 7, FLOAT64 = 8
};
/// Bytes of one element of `datatype`; 0 when it is not a PointFieldType.
int point_field_size(std::uint8_t datatype);

/// The DDS topic of ROS 2 topic `ros_name` ("/tf" or "tf" -> "rt/tf";
/// "/cam0/image_raw" -> "rt/cam0/image_raw"). Fails, naming the input, on a
/// name ROS 2 rejects: empty, "~" or "{}" substitutions (we have no node
/// namespace), characters other than [A-Za-z0-9_/], "//", a trailing '/',
/// a token starting with a digit.
Result<std::string> dds_topic(std::string_view ros_name);

/// int64 ns since the Unix epoch <-> builtin_interfaces/Time (sec may be
/// negative before 1970; nanosec is always 0 .. 999999999).
Time to_time(std::int64_t stamp_ns);
std::int64_t stamp_ns(const Time& t);

/// A header with `stamp_ns` and `frame_id`.
Header make_header(std::int64_t stamp_ns, const std::string& frame_id);

/// The identity rotation (the generated default is all zeros, ROS's is w = 1).
Quaternion identity_quaternion();

}  // namespace omnislam::ros2

namespace omnislam::msg {

#define OMNISLAM_ROS2_TYPE(PKG, T)                                 \
  template <>                                                      \
  struct TypeName<::PKG::msg::dds_::T##_> {                        \
    static constexpr const char* value = #PKG "::msg::dds_::" #T "_"; \
  };
OMNISLAM_ROS2_TYPE(sensor_msgs, Image)
OMNISLAM_ROS2_TYPE(sensor_msgs, CompressedImage)
OMNISLAM_ROS2_TYPE(sensor_msgs, CameraInfo)
OMNISLAM_ROS2_TYPE(sensor_msgs, PointCloud2)
OMNISLAM_ROS2_TYPE(geometry_msgs, PoseStamped)
OMNISLAM_ROS2_TYPE(geometry_msgs, PoseWithCovarianceStamped)
OMNISLAM_ROS2_TYPE(geometry_msgs, TransformStamped)
OMNISLAM_ROS2_TYPE(nav_msgs, Odometry)
OMNISLAM_ROS2_TYPE(tf2_msgs, TFMessage)
#undef OMNISLAM_ROS2_TYPE

/// Every ROS 2 type that is published on a topic here.
using Ros2TopicTypes =
    std::tuple<ros2::Image, ros2::CompressedImage, ros2::CameraInfo, ros2::PointCloud2,
               ros2::PoseStamped, ros2::PoseWithCovarianceStamped, ros2::TransformStamped,
               ros2::Odometry, ros2::TFMessage>;

}  // namespace omnislam::msg
