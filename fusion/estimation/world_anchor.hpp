// WorldAnchor: one published world across map restarts.
//
// A map restart (a new calibration in a running optimiser, or a new
// optimiser process continuing its killed predecessor's trajectory, see
// resume()) starts a new odometry; its world is its rig at its
// initialising frame. The anchor T_world_odom maps it into the published
// world: after restart(), the frames until (and including) the new
// odometry's initialising one are anchored at the constant-velocity
// prediction (MotionModel, extrapolated at most max_extrapolation_s) from
// the last two published poses (all but initialising ones: tracking,
// degraded and lost poses are all what subscribers got), so the published
// trajectory, keyframes and map points stay continuous. The anchored pose
// is only as good as that prediction: it carries the last published pose's
// covariance carried to it plus the extrapolation's (pose_guard.hpp,
// extrapolation_covariance), and so does every later pose of the new map
// (covariance()). Used by the pose
// optimiser node (services/pose_optimiser), kept here with the estimator.
#pragma once

#include <algorithm>
#include <vector>

#include <Eigen/Geometry>

#include "common/core/time.hpp"
#include "fusion/estimation/motion_model.hpp"
#include "fusion/estimation/odometry_options.hpp"
#include "fusion/estimation/pose_guard.hpp"

namespace omnislam::estimation {

class WorldAnchor {
 public:
  /// The odometry restarts: anchor its next frames at the prediction.
  void restart() { pending_ = true; }

  /// A new process continues a published trajectory: its last pose, the
  /// last poses that feed the prediction (older first, at most two) and the
  /// newer one's covariance, as the previous process saved them; then restart().
  void resume(const Eigen::Isometry3d& last_T_world_rig, const Matrix6d& last_covariance,
              const std::vector<MotionModel::StampedPose>& recent) {
    last_T_world_rig_ = last_T_world_rig;
    last_covariance_ = last_covariance;
    recent_.reset();
    for (const auto& [stamp_ns, T] : recent) recent_.push(stamp_ns, T);
    restart();
  }

  /// A frame the odometry processed, pose T_odom_rig (its world): while a
  /// restart is pending, re-anchors at the prediction (until the odometry
  /// is no longer initialising). Call before publish().
  void anchor(TimeNs stamp_ns, const Eigen::Isometry3d& T_odom_rig, bool initialising,
              const OdometryOptions& o = {}) {
    if (!pending_) return;
    const Eigen::Isometry3d T_world_rig_pred =
        recent_.empty() ? last_T_world_rig_ : recent_.predict(stamp_ns, o.max_extrapolation_s);
    T_world_odom_ = T_world_rig_pred * T_odom_rig.inverse();
    T_world_anchor_ = T_world_rig_pred;
    const Eigen::Isometry3d T_world_from = recent_.empty() ? last_T_world_rig_ : recent_.last()->second;
    covariance_ = propagate_anchor_covariance(last_covariance_, T_world_from, T_world_rig_pred) +
                  extrapolation_covariance(std::min(recent_.dt_s(stamp_ns), o.max_extrapolation_s), o);
    anchored_ = true;
    if (!initialising) pending_ = false;
  }

  /// The published pose of T_odom_rig; `predictable` (every published
  /// pose but an initialising one) feeds the prediction, with its published covariance.
  Eigen::Isometry3d publish(TimeNs stamp_ns, const Eigen::Isometry3d& T_odom_rig, bool predictable,
                            const Matrix6d& covariance = Matrix6d::Zero()) {
    const Eigen::Isometry3d T_world_rig = T_world_odom_ * T_odom_rig;
    last_T_world_rig_ = T_world_rig;
    if (predictable) {
      recent_.push(stamp_ns, T_world_rig);
      last_covariance_ = covariance;
    }
    return T_world_rig;
  }

  /// The anchor's uncertainty carried to T_world_rig (a pose of the current
  /// map): a rigid error of the whole map. Zero before the first restart.
  Matrix6d covariance(const Eigen::Isometry3d& T_world_rig) const {
    return propagate_anchor_covariance(covariance_, T_world_anchor_, T_world_rig);
  }

  /// Anchored after a restart (else T_world_odom is the identity and covariance() zero).
  bool anchored() const { return anchored_; }
  /// The last published pose in the odometry's world (to hold it when the odometry fails).
  Eigen::Isometry3d last_T_odom_rig() const { return T_world_odom_.inverse() * last_T_world_rig_; }
  const Eigen::Isometry3d& last_T_world_rig() const { return last_T_world_rig_; }
  const Eigen::Isometry3d& T_world_odom() const { return T_world_odom_; }
  const MotionModel& recent() const { return recent_; }
  const Matrix6d& last_covariance() const { return last_covariance_; }

 private:
  Eigen::Isometry3d T_world_odom_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d last_T_world_rig_ = Eigen::Isometry3d::Identity();
  bool pending_ = false;  // after a restart, until the new odometry initialises
  bool anchored_ = false;
  MotionModel recent_;    // the last two published poses that feed the prediction
  Matrix6d last_covariance_ = Matrix6d::Zero();  // of the newer one
  Eigen::Isometry3d T_world_anchor_ = Eigen::Isometry3d::Identity();  // the prediction the map is anchored at
  Matrix6d covariance_ = Matrix6d::Zero();  // its uncertainty (right perturbation)
};

}  // namespace omnislam::estimation
