// T_world_rig at any time from a history of poses (e.g. the optimiser's
// RigPose messages): linear interpolation of the translation and slerp of
// the rotation between the two poses around t; constant-velocity
// extrapolation from the two newest (oldest) poses beyond the ends, at most
// max_extrapolation_ns; one pose only = a rig at rest. An empty history
// knows nothing (callers then do no de-skew).
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

#include <Eigen/Geometry>

#include "common/core/result.hpp"
#include "common/core/time.hpp"

namespace omnislam::depth {

class PoseHistory {
 public:
  explicit PoseHistory(std::int64_t max_extrapolation_ns = 200'000'000, std::size_t capacity = 400)
      : max_extrapolation_ns_(max_extrapolation_ns), capacity_(capacity) {}

  /// Inserts in time order (a pose at an existing time replaces it); the
  /// oldest poses beyond `capacity` are dropped. Rejects a non-finite pose or
  /// a rotation that is not orthonormal.
  Status add(TimeNs t, const Eigen::Isometry3d& T_world_rig);
  bool empty() const { return poses_.empty(); }
  std::size_t size() const { return poses_.size(); }
  void clear() { poses_.clear(); }

  /// T_world_rig(t); nullopt when empty or t is farther than
  /// max_extrapolation_ns outside the known interval.
  std::optional<Eigen::Isometry3d> at(TimeNs t) const;
  /// The rig motion T_rig(a)_rig(b) = T_world_rig(a)^-1 * T_world_rig(b)
  /// (maps points measured at b into the rig frame at a); nullopt as at().
  std::optional<Eigen::Isometry3d> relative(TimeNs a, TimeNs b) const;

 private:
  struct Stamped {
    TimeNs t;
    Eigen::Quaterniond q;
    Eigen::Vector3d p;
  };
  static Eigen::Isometry3d blend(const Stamped& a, const Stamped& b, double s);

  std::int64_t max_extrapolation_ns_;
  std::size_t capacity_;
  std::deque<Stamped> poses_;
};

}  // namespace omnislam::depth
