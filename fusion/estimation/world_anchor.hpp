// WorldAnchor: one published world across map restarts.
//
// A new calibration restarts the odometry; its world is its rig at its
// initialising frame. The anchor T_world_odom maps it into the published
// world: after restart(), the frames until (and including) the new
// odometry's initialising one are anchored at the constant-velocity
// prediction (MotionModel) of the last two published tracking poses, so the
// trajectory, keyframes and map points stay continuous. Used by the pose
// optimiser node (services/pose_optimiser), kept here with the estimator.
#pragma once

#include <Eigen/Geometry>

#include "common/core/time.hpp"
#include "fusion/estimation/motion_model.hpp"

namespace omnislam::estimation {

class WorldAnchor {
 public:
  /// The odometry restarts: anchor its next frames at the prediction.
  void restart() { pending_ = true; }

  /// A frame the odometry processed, pose T_odom_rig (its world): while a
  /// restart is pending, re-anchors at the prediction (until the odometry
  /// is no longer initialising). Call before publish().
  void anchor(TimeNs stamp_ns, const Eigen::Isometry3d& T_odom_rig, bool initialising) {
    if (!pending_) return;
    const Eigen::Isometry3d T_world_rig_pred = tracked_.empty() ? last_T_world_rig_ : tracked_.predict(stamp_ns);
    T_world_odom_ = T_world_rig_pred * T_odom_rig.inverse();
    if (!initialising) pending_ = false;
  }

  /// The published pose of T_odom_rig; a tracking pose feeds the prediction.
  Eigen::Isometry3d publish(TimeNs stamp_ns, const Eigen::Isometry3d& T_odom_rig, bool tracking) {
    const Eigen::Isometry3d T_world_rig = T_world_odom_ * T_odom_rig;
    last_T_world_rig_ = T_world_rig;
    if (tracking) tracked_.push(stamp_ns, T_world_rig);
    return T_world_rig;
  }

  /// The last published pose in the odometry's world (to hold it when the odometry fails).
  Eigen::Isometry3d last_T_odom_rig() const { return T_world_odom_.inverse() * last_T_world_rig_; }
  const Eigen::Isometry3d& T_world_odom() const { return T_world_odom_; }

 private:
  Eigen::Isometry3d T_world_odom_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d last_T_world_rig_ = Eigen::Isometry3d::Identity();
  bool pending_ = false;  // after a restart, until the new odometry initialises
  MotionModel tracked_;   // the last two published tracking poses
};

}  // namespace omnislam::estimation
