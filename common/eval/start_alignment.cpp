#include "common/eval/start_alignment.hpp"

#include <algorithm>
#include <cstdlib>

namespace omnislam::eval {

const StampedPose* StartAlignment::nearest(TimeNs stamp) const {
  const auto& p = ref_.poses;
  auto it = std::lower_bound(p.begin(), p.end(), stamp, [](const StampedPose& g, TimeNs s) { return g.stamp < s; });
  const StampedPose* best = nullptr;
  if (it != p.end()) best = &*it;
  if (it != p.begin() && (!best || std::llabs(std::prev(it)->stamp - stamp) < std::llabs(best->stamp - stamp)))
    best = &*std::prev(it);
  if (!best || std::llabs(best->stamp - stamp) > tolerance_ns_) return nullptr;
  return best;
}

std::optional<double> StartAlignment::add(TimeNs stamp, const Eigen::Isometry3d& T_world_rig) {
  const StampedPose* g = nearest(stamp);
  if (!g) return std::nullopt;
  if (!T_est_ref_) T_est_ref_ = T_world_rig * g->T_world_body.inverse();
  return ((*T_est_ref_ * g->T_world_body).translation() - T_world_rig.translation()).norm();
}

}  // namespace omnislam::eval
