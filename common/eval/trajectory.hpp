// A trajectory as the evaluation sees it: poses of a body in a world frame,
// each with an optional time stamp.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "common/core/time.hpp"

namespace omnislam::eval {

/// One pose: the body (camera, rig, IMU...) expressed in the trajectory's
/// world frame, i.e. p_world = T_world_body * p_body.
struct StampedPose {
  TimeNs stamp = 0;  ///< ns; 0 for every pose when the trajectory has no time
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
};

struct Trajectory {
  std::string source;              ///< file it was read from (for messages)
  bool has_stamps = false;         ///< false: KITTI file without times file
  std::vector<StampedPose> poses;  ///< in file order; stamps strictly increasing
  std::size_t dropped_duplicates = 0;  ///< poses dropped for a repeated stamp (if allowed)
  /// What the reader could not use and went past (a damaged chunk, a file cut
  /// short, a skipped line): the trajectory is what remained. Shown with the
  /// result, never dropped silently.
  std::vector<std::string> warnings = {};

  std::size_t size() const { return poses.size(); }
  bool empty() const { return poses.empty(); }
};

}  // namespace omnislam::eval
