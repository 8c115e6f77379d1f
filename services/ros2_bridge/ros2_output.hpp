// Our estimator output as ROS 2 messages (docs/ros2.md "Output"): the message
// logic of omnislam-ros2-bridge, without DDS, so that tests drive exactly
// what the service publishes.
//
//   RigPose   -> nav_msgs/Odometry (odom -> base_link, covariance from ours)
//             -> tf2_msgs/TFMessage (map -> odom identity, odom -> base_link)
//   MapPoints -> sensor_msgs/PointCloud2 in map (the whole local map: full
//                snapshots replace it, deltas update it)
//
// Frames: our world frame is both `map` and `odom` (no loop closure yet, so
// map -> odom stays the identity); our rig frame is `base_link` (a ROS 2 bag
// replayed with its /tf_static has its cameras placed in that frame).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "common/core/result.hpp"
#include "common/msg/map_state.hpp"
#include "common/msg/messages.hpp"
#include "common/msg/ros2.hpp"

namespace omnislam::ros2bridge {

struct OutputOptions {
  std::string map_frame = "map";         ///< --map-frame: tf frame of our world (the map)
  std::string odom_frame = "odom";       ///< --odom-frame: Odometry's header.frame_id
  std::string base_frame = "base_link";  ///< --base-frame: tf frame of our rig
  /// Variance put on the diagonal for what we do not know [m^2 or rad^2]: the
  /// whole pose when lost, the position when up to scale, the twist always.
  double unknown_variance = 1e6;
  /// Rejects empty or equal frame names and a variance that is not > 0, naming the option.
  Status validate() const;
};

/// Row-major 6x6 covariance of ours (right perturbation T * exp(rho, phi), in
/// the rig frame) as ROS's pose covariance (x, y, z, rotation about the
/// parent's X, Y, Z: in the parent frame): J S J^T with J = diag(R, R),
/// R = the rotation of T_world_rig.
std::array<double, 36> ros_pose_covariance(const msg::RigPose& pose);

class Ros2Output {
 public:
  explicit Ros2Output(OutputOptions options) : options_(std::move(options)) {}

  /// nav_msgs/Odometry for a pose, stamped with its exposure time; nullopt
  /// while initialising (no pose yet). Covariance: ours converted while
  /// tracking (METRIC, RELOCALISED, DEGRADED: ours is already inflated);
  /// UP_TO_SCALE: the position's rows and columns replaced by
  /// unknown_variance on the diagonal; LOST: the whole diagonal
  /// unknown_variance (the pose is only the last prediction). Twist: not
  /// estimated, zero with unknown_variance on the diagonal.
  std::optional<ros2::Odometry> odometry(const msg::RigPose& pose) const;

  /// tf for a pose: map -> odom (identity) and odom -> base_link; nullopt
  /// while initialising.
  std::optional<ros2::TFMessage> tf(const msg::RigPose& pose) const;

  /// Applies a MapPoints message (full snapshot or changes) to the map kept
  /// here and returns the whole map as a PointCloud2 in map_frame: fields x,
  /// y, z, sigma (float32, offsets 0, 4, 8, 12), points by id, height 1.
  ros2::PointCloud2 map_cloud(const msg::MapPoints& points);

  std::size_t map_size() const { return map_.size(); }
  const OutputOptions& options() const { return options_; }

 private:
  OutputOptions options_;
  msg::MapState map_;
};

}  // namespace omnislam::ros2bridge
