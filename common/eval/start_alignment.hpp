// A reference trajectory shown beside a running estimate: the estimate's
// world frame (the rig at its first pose) is put onto the reference at the
// first tracked pose that has a reference pose close in time, and stays so.
// The error it gives grows with the drift; it is not the ATE (which
// omnislam-evaluate computes after the run with a whole-trajectory
// alignment). Used by the launcher's progress line (tools/launch) and the
// live view's ground truth (services/live_bridge).
#pragma once

#include <optional>

#include <Eigen/Geometry>

#include "common/eval/trajectory.hpp"

namespace omnislam::eval {

class StartAlignment {
 public:
  /// `reference` must outlive this object; its poses sorted by stamp.
  explicit StartAlignment(const Trajectory& reference, TimeNs tolerance_ns = 5'000'000)
      : ref_(reference), tolerance_ns_(tolerance_ns) {}

  /// The reference pose nearest to `stamp` within the tolerance, else nullptr.
  const StampedPose* nearest(TimeNs stamp) const;

  /// A tracked estimate pose (T_world_rig at `stamp`, a metric or relocalised
  /// state: the caller decides). The first one with a reference pose near
  /// fixes the alignment. Returns the start-aligned position error [m] when
  /// the pose has a reference pose near.
  std::optional<double> add(TimeNs stamp, const Eigen::Isometry3d& T_world_rig);

  /// T_est_ref: reference coordinates -> the estimate's world, once aligned.
  const std::optional<Eigen::Isometry3d>& T_est_ref() const { return T_est_ref_; }
  /// A new run: align again at its first tracked pose.
  void reset() { T_est_ref_.reset(); }

 private:
  const Trajectory& ref_;
  TimeNs tolerance_ns_;
  std::optional<Eigen::Isometry3d> T_est_ref_;
};

}  // namespace omnislam::eval
