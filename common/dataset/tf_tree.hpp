// A tree of static transforms as ROS 2 bags carry them on /tf_static
// (tf2_msgs/msg/TFMessage): each TransformStamped is an edge from
// header.frame_id (parent) to child_frame_id, p_parent = T_parent_child * p_child.
// lookup(a, b) gives T_a_b for any two frames of one tree (b's pose in a).
#pragma once

#include <map>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "common/core/result.hpp"
#include "common/msg/ros2.hpp"

namespace omnislam::dataset {

class TfTree {
 public:
  /// Adds one edge (a later edge for the same child replaces the earlier one,
  /// as tf does). Fails, naming `what` and the frames, on empty frame ids, a
  /// frame that is its own parent, non-finite numbers or a zero quaternion.
  Status add(const ros2::TransformStamped& t, const std::string& what);
  /// T_target_source, or nullopt when the frames are not in one tree.
  std::optional<Eigen::Isometry3d> lookup(const std::string& target, const std::string& source) const;
  bool empty() const { return parent_of_.empty(); }
  std::size_t size() const { return parent_of_.size(); }

  /// A tf frame id without the leading '/' some converted bags keep.
  static std::string frame(const std::string& id);

 private:
  struct Edge {
    std::string parent;
    Eigen::Isometry3d T_parent_child;
  };
  /// The root of `frame` and T_root_frame (nullopt on a cycle).
  std::optional<std::pair<std::string, Eigen::Isometry3d>> to_root(const std::string& frame) const;
  std::map<std::string, Edge> parent_of_;  // child -> edge
};

}  // namespace omnislam::dataset
