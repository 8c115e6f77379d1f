#include "common/eval/associate.hpp"

#include <algorithm>
#include <cmath>

namespace omnislam::eval {
namespace {

/// Index of the stamp in sorted `stamps` nearest to `t` (earlier on a tie).
std::size_t nearest(const std::vector<TimeNs>& stamps, TimeNs t) {
  auto it = std::lower_bound(stamps.begin(), stamps.end(), t);
  if (it == stamps.end()) return stamps.size() - 1;
  const std::size_t after = static_cast<std::size_t>(it - stamps.begin());
  if (after == 0) return 0;
  const TimeNs d_before = t - stamps[after - 1];
  const TimeNs d_after = stamps[after] - t;
  return d_before <= d_after ? after - 1 : after;
}

std::vector<TimeNs> stamps_of(const Trajectory& trajectory, TimeNs shift) {
  std::vector<TimeNs> stamps;
  stamps.reserve(trajectory.size());
  for (const auto& pose : trajectory.poses) stamps.push_back(pose.stamp + shift);
  return stamps;
}

}  // namespace

Status AssociationOptions::validate() const {
  if (!std::isfinite(t_max_diff_s) || t_max_diff_s < 0.0)
    return fail("t_max_diff must be a finite number >= 0 s, got " + std::to_string(t_max_diff_s));
  if (!std::isfinite(t_offset_s)) return fail("t_offset must be a finite number of seconds");
  return ok_status();
}

Result<Association> associate(const Trajectory& ref, const Trajectory& est,
                              const AssociationOptions& options) {
  if (Status s = options.validate(); !s) return s.error();
  if (ref.empty()) return fail(ref.source + ": no poses");
  if (est.empty()) return fail(est.source + ": no poses");
  Association association;
  association.max_possible = std::min(ref.size(), est.size());

  if (!ref.has_stamps || !est.has_stamps) {
    if (ref.size() != est.size()) {
      return fail("association by index (" + std::string(!ref.has_stamps ? ref.source : est.source) +
                  " has no time stamps) needs the same number of poses, but " + ref.source + " has " +
                  std::to_string(ref.size()) + " and " + est.source + " has " +
                  std::to_string(est.size()) + "; give the KITTI times file with --kitti-times");
    }
    association.by_time = false;
    for (std::size_t k = 0; k < ref.size(); ++k) {
      association.ref_index.push_back(k);
      association.est_index.push_back(k);
    }
    return association;
  }

  const TimeNs offset = s_to_ns(options.t_offset_s);
  const TimeNs max_diff = s_to_ns(options.t_max_diff_s);
  const bool est_is_longer = est.size() > ref.size();
  // Iterate over the shorter one, search in the longer one; the offset moves
  // the estimate, whichever side it is on.
  const Trajectory& shorter = est_is_longer ? ref : est;
  const Trajectory& longer = est_is_longer ? est : ref;
  const TimeNs shorter_shift = est_is_longer ? 0 : offset;
  const std::vector<TimeNs> longer_stamps = stamps_of(longer, est_is_longer ? offset : 0);
  for (std::size_t i = 0; i < shorter.size(); ++i) {
    const TimeNs t = shorter.poses[i].stamp + shorter_shift;
    const std::size_t j = nearest(longer_stamps, t);
    const TimeNs diff = longer_stamps[j] > t ? longer_stamps[j] - t : t - longer_stamps[j];
    if (diff > max_diff) continue;
    association.ref_index.push_back(est_is_longer ? i : j);
    association.est_index.push_back(est_is_longer ? j : i);
  }
  if (association.size() == 0) {
    return fail("no matching time stamps between " + ref.source + " and " + est.source +
                " with t_max_diff " + std::to_string(options.t_max_diff_s) + " s and t_offset " +
                std::to_string(options.t_offset_s) + " s (reference " +
                std::to_string(ns_to_s(ref.poses.front().stamp)) + ".." +
                std::to_string(ns_to_s(ref.poses.back().stamp)) + " s, estimate " +
                std::to_string(ns_to_s(est.poses.front().stamp)) + ".." +
                std::to_string(ns_to_s(est.poses.back().stamp)) + " s)");
  }
  return association;
}

PosePairs take_pairs(const Trajectory& ref, const Trajectory& est, const Association& association) {
  PosePairs pairs;
  for (std::size_t k = 0; k < association.size(); ++k) {
    const auto& r = ref.poses[association.ref_index[k]];
    pairs.stamps.push_back(association.by_time ? r.stamp : 0);
    pairs.T_world_ref.push_back(r.T_world_body);
    pairs.T_world_est.push_back(est.poses[association.est_index[k]].T_world_body);
  }
  return pairs;
}

}  // namespace omnislam::eval
