#include "common/dataset/tf_tree.hpp"

#include <cmath>

namespace omnislam::dataset {

std::string TfTree::frame(const std::string& id) {
  return !id.empty() && id.front() == '/' ? id.substr(1) : id;
}

Status TfTree::add(const ros2::TransformStamped& t, const std::string& what) {
  const std::string parent = frame(t.header().frame_id()), child = frame(t.child_frame_id());
  const std::string edge = what + ": transform '" + parent + "' -> '" + child + "'";
  if (parent.empty() || child.empty()) return fail(edge + ": empty frame id");
  if (parent == child) return fail(edge + ": a frame cannot be its own parent");
  const auto& tr = t.transform().translation();
  const auto& q = t.transform().rotation();
  const Eigen::Vector3d p(tr.x(), tr.y(), tr.z());
  const Eigen::Quaterniond rot(q.w(), q.x(), q.y(), q.z());
  if (!p.allFinite() || !rot.coeffs().allFinite()) return fail(edge + ": not a finite number");
  if (rot.norm() < 1e-6) return fail(edge + ": zero rotation quaternion");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rot.normalized().toRotationMatrix();
  T.translation() = p;
  parent_of_[child] = Edge{parent, T};
  return {};
}

std::optional<std::pair<std::string, Eigen::Isometry3d>> TfTree::to_root(const std::string& f) const {
  std::string at = f;
  Eigen::Isometry3d T_root_f = Eigen::Isometry3d::Identity();
  for (std::size_t steps = 0; steps <= parent_of_.size(); ++steps) {
    auto it = parent_of_.find(at);
    if (it == parent_of_.end()) return std::make_pair(at, T_root_f);
    T_root_f = it->second.T_parent_child * T_root_f;
    at = it->second.parent;
  }
  return std::nullopt;  // more steps than edges: a cycle
}

std::optional<Eigen::Isometry3d> TfTree::lookup(const std::string& target, const std::string& source) const {
  const auto a = to_root(frame(target)), b = to_root(frame(source));
  if (!a || !b || a->first != b->first) return std::nullopt;
  return a->second.inverse() * b->second;
}

}  // namespace omnislam::dataset
