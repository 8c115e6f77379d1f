// Pairing reference and estimate poses, by time stamp or by index.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "common/eval/trajectory.hpp"

namespace omnislam::eval {

struct AssociationOptions {
  double t_max_diff_s = 0.01;  ///< max |t_ref - (t_est + t_offset)| for a match, s
  double t_offset_s = 0.0;     ///< added to every estimate stamp before matching, s

  /// Error naming the bad option, or ok.
  Status validate() const;
};

/// Index pairs into the reference and the estimate, in time order.
struct Association {
  std::vector<std::size_t> ref_index;
  std::vector<std::size_t> est_index;
  std::size_t max_possible = 0;  ///< poses in the shorter trajectory
  bool by_time = true;           ///< false: matched by index (no stamps)

  std::size_t size() const { return ref_index.size(); }
};

/// Same rule as evo's `associate_trajectories`: every pose of the shorter
/// trajectory (the reference when both are as long) takes the pose of the
/// other whose shifted stamp is nearest (the earlier one on a tie), kept when
/// the difference is <= t_max_diff. A pose of the longer trajectory may be
/// taken more than once. Without stamps on either side, poses are paired by
/// index and both trajectories must have the same number of poses.
/// Errors: no match at all, or index pairing of different lengths.
Result<Association> associate(const Trajectory& ref, const Trajectory& est,
                              const AssociationOptions& options);

/// The associated poses side by side (same length, same order).
struct PosePairs {
  std::vector<TimeNs> stamps;  ///< reference stamps (0 when matched by index)
  std::vector<Eigen::Isometry3d> T_world_ref;
  std::vector<Eigen::Isometry3d> T_world_est;

  std::size_t size() const { return stamps.size(); }
};

PosePairs take_pairs(const Trajectory& ref, const Trajectory& est, const Association& association);

}  // namespace omnislam::eval
