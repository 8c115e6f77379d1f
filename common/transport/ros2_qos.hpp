// The QoS that ROS 2 nodes use (rclcpp's presets), as our QoS profiles, for
// readers and writers of ROS 2 topics (docs/ros2.md "QoS").
#pragma once

#include "common/transport/qos.hpp"

namespace omnislam::transport {

/// rclcpp::SensorDataQoS: best effort, volatile, keep last 5 (camera and LiDAR drivers).
inline QosProfile ros2_sensor_data_qos() {
  return {"ros2_sensor_data", Reliability::BestEffort, Durability::Volatile, History::KeepLast, 5};
}
/// The rclcpp default (rclcpp::QoS(10)): reliable, volatile, keep last 10 (odometry, poses).
inline QosProfile ros2_default_qos() {
  return {"ros2_default", Reliability::Reliable, Durability::Volatile, History::KeepLast, 10};
}
/// tf2_ros::TransformBroadcaster / DynamicBroadcasterQoS: reliable, volatile, keep last 100 (/tf).
inline QosProfile ros2_tf_qos() {
  return {"ros2_tf", Reliability::Reliable, Durability::Volatile, History::KeepLast, 100};
}
/// Latched data (tf2_ros::StaticBroadcasterQoS, maps): reliable, transient local, keep last 1;
/// volatile readers match it too (rviz's default).
inline QosProfile ros2_latched_qos() {
  return {"ros2_latched", Reliability::Reliable, Durability::TransientLocal, History::KeepLast, 1};
}

}  // namespace omnislam::transport
