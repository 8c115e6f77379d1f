// ROS 2 sensor messages (common/msg/ros2.hpp) -> our dataset events: the one
// conversion that ROS 2 bags (mcap_dataset.cpp) and the live ROS 2 input
// adapter (services/ros2_bridge) share (docs/ros2.md).
//
// Errors name `where` (a file and message, or a topic) and the problem; the
// caller decides whether to skip the message.
#pragma once

#include <string>

#include "common/core/result.hpp"
#include "common/dataset/dataset.hpp"
#include "common/msg/ros2.hpp"

namespace omnislam::dataset {

/// sensor_msgs/Image -> ImageEvent (camera_index 0: the caller sets it).
/// Encodings mono8, rgb8, bgr8, mono16 (and 8UC1 / 8UC3 as mono8 / bgr8);
/// little-endian data; step x height must equal the data size.
Result<ImageEvent> image_event(const ros2::Image& m, const std::string& where);

/// sensor_msgs/CompressedImage -> ImageEvent: PNG (size from its header) or
/// JPEG (recognised by its bytes, whatever `format` says).
Result<ImageEvent> image_event(const ros2::CompressedImage& m, const std::string& where);

/// sensor_msgs/PointCloud2 -> ScanEvent, any field layout: x, y, z of any
/// numeric datatype at any offset (float32 usual), optional "intensity" (or
/// "reflectivity"), "ring", and the point time as "time" (float seconds since
/// the sweep start, Velodyne), "t" (uint32 ns since the sweep start, Ouster)
/// or "timestamp" (float64 absolute seconds, Hesai / Livox). Rows are
/// row_step bytes apart (padding allowed). Little-endian data only.
Result<ScanEvent> scan_event(const ros2::PointCloud2& m, const std::string& where);

}  // namespace omnislam::dataset
