#include "fusion/estimation/motion_model.hpp"

#include <algorithm>

namespace omnislam::estimation {

void MotionModel::push(TimeNs stamp_ns, const Eigen::Isometry3d& T_world_rig) {
  prev_ = last_;
  last_ = StampedPose{stamp_ns, T_world_rig};
}

void MotionModel::set(const std::optional<StampedPose>& prev, const std::optional<StampedPose>& last) {
  prev_ = prev;
  last_ = last;
}

void MotionModel::correct(const Eigen::Isometry3d& T_corr) {
  if (last_) last_->second = T_corr * last_->second;
  if (prev_) prev_->second = T_corr * prev_->second;
}

Eigen::Isometry3d MotionModel::predict(TimeNs stamp_ns, double max_dt_s) const {
  if (!last_) return Eigen::Isometry3d::Identity();
  if (!prev_) return last_->second;
  // In ns (not s): the odometry's numbers since the first seed, bit for bit.
  const double dt_prev_ns = static_cast<double>(last_->first - prev_->first);
  const double dt_ns = std::min(static_cast<double>(stamp_ns - last_->first), max_dt_s * 1e9);
  if (!(dt_prev_ns > 0.0)) return last_->second;
  const Vector6d v_per_ns = minus_right(last_->second, prev_->second) / dt_prev_ns;
  return plus_right(last_->second, v_per_ns * dt_ns);
}

}  // namespace omnislam::estimation
