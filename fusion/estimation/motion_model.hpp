// MotionModel: the estimator's one pose predictor (constant velocity on
// SE(3), right perturbation, se3.hpp), used by PanoramicOdometry (prediction,
// extrapolation while lost, the turn-entry gate) and by the pose optimiser
// node (anchoring a new map after a recalibration).
//
// It keeps the last two accepted poses (stamp_ns, T_world_rig). With both,
// the body twist v = Log(T_prev^-1 T_last) / dt_prev (per ns) is applied on
// the right: T(stamp) = T_last Exp(v (stamp - t_last)). With one pose it
// holds it; with none it returns the identity.
#pragma once

#include <limits>
#include <optional>
#include <utility>

#include <Eigen/Geometry>

#include "common/core/time.hpp"
#include "fusion/estimation/se3.hpp"

namespace omnislam::estimation {

class MotionModel {
 public:
  using StampedPose = std::pair<TimeNs, Eigen::Isometry3d>;  ///< (stamp_ns, T_world_rig)

  /// Appends an accepted pose (the older of the two drops out).
  void push(TimeNs stamp_ns, const Eigen::Isometry3d& T_world_rig);
  /// Replaces both poses (e.g. a two-view initialisation: reference + current).
  void set(const std::optional<StampedPose>& prev, const std::optional<StampedPose>& last);
  void reset() { prev_.reset(), last_.reset(); }
  /// Left-multiplies both poses by T_corr (a bundle adjustment's correction of the world).
  void correct(const Eigen::Isometry3d& T_corr);

  bool empty() const { return !last_.has_value(); }
  const std::optional<StampedPose>& last() const { return last_; }
  const std::optional<StampedPose>& prev() const { return prev_; }

  /// Constant-velocity pose at stamp_ns, extrapolated at most max_dt_s
  /// beyond the last pose (then held). Identity without a pose; the last
  /// pose with one pose or a non-positive interval between the two.
  Eigen::Isometry3d predict(TimeNs stamp_ns, double max_dt_s = std::numeric_limits<double>::infinity()) const;
  /// Constant position: the last pose (identity without one).
  Eigen::Isometry3d hold() const { return last_ ? last_->second : Eigen::Isometry3d::Identity(); }
  /// Interval between the last pose and stamp_ns [s] (0 without a pose).
  double dt_s(TimeNs stamp_ns) const { return last_ ? ns_to_s(stamp_ns - last_->first) : 0.0; }

 private:
  std::optional<StampedPose> prev_, last_;
};

}  // namespace omnislam::estimation
