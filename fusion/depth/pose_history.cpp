#include "fusion/depth/pose_history.hpp"

#include <algorithm>
#include <cmath>

namespace omnislam::depth {

Status PoseHistory::add(TimeNs t, const Eigen::Isometry3d& T_world_rig) {
  const Eigen::Matrix3d R = T_world_rig.linear();
  if (!T_world_rig.matrix().allFinite()) return fail("pose at " + std::to_string(t) + " ns is not finite");
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    return fail("pose at " + std::to_string(t) + " ns: rotation is not orthonormal");
  Stamped s{t, Eigen::Quaterniond(R).normalized(), T_world_rig.translation()};
  auto it = std::lower_bound(poses_.begin(), poses_.end(), t,
                             [](const Stamped& a, TimeNs v) { return a.t < v; });
  if (it != poses_.end() && it->t == t) {
    *it = s;
  } else {
    poses_.insert(it, s);
  }
  while (poses_.size() > std::max<std::size_t>(capacity_, 2)) poses_.pop_front();
  return {};
}

Eigen::Isometry3d PoseHistory::blend(const Stamped& a, const Stamped& b, double s) {
  // q(s) = q_a * (q_a^-1 q_b)^s; s outside [0, 1] extrapolates at constant rate.
  Eigen::AngleAxisd rel(a.q.conjugate() * b.q);
  double angle = rel.angle();
  Eigen::Vector3d axis = rel.axis();
  if (angle > M_PI) {  // shortest way round
    angle = 2 * M_PI - angle;
    axis = -axis;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (a.q * Eigen::Quaterniond(Eigen::AngleAxisd(s * angle, axis))).normalized().toRotationMatrix();
  T.translation() = a.p + s * (b.p - a.p);
  return T;
}

std::optional<Eigen::Isometry3d> PoseHistory::at(TimeNs t) const {
  if (poses_.empty()) return std::nullopt;
  const Stamped& first = poses_.front();
  const Stamped& last = poses_.back();
  if (t < first.t - max_extrapolation_ns_ || t > last.t + max_extrapolation_ns_) return std::nullopt;
  if (poses_.size() == 1) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = first.q.toRotationMatrix();
    T.translation() = first.p;
    return T;
  }
  auto it = std::lower_bound(poses_.begin(), poses_.end(), t,
                             [](const Stamped& a, TimeNs v) { return a.t < v; });
  std::size_t i1;
  if (it == poses_.begin()) i1 = 1;
  else if (it == poses_.end()) i1 = poses_.size() - 1;
  else i1 = static_cast<std::size_t>(it - poses_.begin());
  const Stamped& a = poses_[i1 - 1];
  const Stamped& b = poses_[i1];
  const double s = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  return blend(a, b, s);
}

std::optional<Eigen::Isometry3d> PoseHistory::relative(TimeNs a, TimeNs b) const {
  auto Ta = at(a);
  auto Tb = at(b);
  if (!Ta || !Tb) return std::nullopt;
  return Ta->inverse() * (*Tb);
}

}  // namespace omnislam::depth
