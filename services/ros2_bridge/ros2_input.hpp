// Live ROS 2 sensor topics as our sensor messages (docs/ros2.md "Input"): the
// message logic of omnislam-ros2-input, without DDS, so that tests drive
// exactly what the service publishes.
//
//   sensor_msgs/Image, CompressedImage (camera i) -> msg::Image on omnislam/cam/<i>/image
//   sensor_msgs/PointCloud2 (any field layout)    -> msg::PointCloud on omnislam/lidar/scan
//
// The conversion is the one ROS 2 bags use (common/dataset/ros2_convert.hpp);
// every message gets trace.exposure_ns = header.stamp, trace.frame_seq = the
// rig frame (images with the same stamp are one frame, dataset::FrameCounter)
// and a "ros2_input" trace stage. Not thread-safe: one thread feeds it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/camera/rig.hpp"
#include "common/core/result.hpp"
#include "common/dataset/convert.hpp"
#include "common/msg/messages.hpp"
#include "common/msg/ros2.hpp"

namespace omnislam::ros2bridge {

class Ros2Input {
 public:
  /// `rig`: the calibration the images must fit (one camera per image topic).
  explicit Ros2Input(Rig rig) : rig_(std::move(rig)), image_seq_(rig_.cameras.size(), 0) {}

  /// Camera `camera`'s image; an error (naming `topic` and the problem) for an
  /// unsupported encoding, inconsistent sizes, or a size other than the rig's camera.
  Result<msg::Image> image(const ros2::Image& m, int camera, const std::string& topic);
  Result<msg::Image> image(const ros2::CompressedImage& m, int camera, const std::string& topic);
  /// A LiDAR sweep; an error naming `topic` when it has no x, y, z or its data is short.
  Result<msg::PointCloud> scan(const ros2::PointCloud2& m, const std::string& topic);

  const Rig& rig() const { return rig_; }

 private:
  Result<msg::Image> finish(Result<dataset::ImageEvent> e, int camera, const std::string& topic);
  Rig rig_;
  std::vector<std::uint64_t> image_seq_;
  std::uint64_t scan_seq_ = 0;
  dataset::FrameCounter frames_;
};

}  // namespace omnislam::ros2bridge
