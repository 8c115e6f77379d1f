#include "fusion/estimation/pose_guard.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "fusion/estimation/ransac_pose.hpp"

namespace omnislam::estimation {

std::string GuardCheck::describe() const {
  std::string s = fmt::format("{} of {} inliers ({:.0f} %, previous frame {})", num_inliers, num_associations,
                              100.0 * inlier_ratio, prev_inliers);
  if (gate_m > 0.0)
    s += fmt::format("; {:.2f} m / {:.3f} rad from the prediction (gate {:.2f} m / {:.3f} rad)", deviation_m,
                     deviation_rad, gate_m, gate_rad);
  return s;
}

GuardCheck check_pose(const PoseEstimate& est, std::size_t num_associations, std::size_t prev_inliers,
                      const std::optional<Eigen::Isometry3d>& T_pred, double dt_s, bool metric,
                      const OdometryOptions& o) {
  GuardCheck g;
  g.num_associations = num_associations;
  g.num_inliers = est.num_inliers;
  g.prev_inliers = prev_inliers;
  g.inlier_ratio = num_associations > 0 ? static_cast<double>(est.num_inliers) / static_cast<double>(num_associations)
                                        : 0.0;
  g.inlier_collapse =
      g.inlier_ratio < o.guard_min_inlier_ratio ||
      static_cast<double>(est.num_inliers) < o.guard_min_inlier_drop * static_cast<double>(prev_inliers);
  g.strong = g.inlier_ratio >= o.guard_jump_min_inlier_ratio;
  if (T_pred) {
    g.deviation_m = translation_error_m(*T_pred, est.T_world_rig);
    g.deviation_rad = rotation_error_rad(*T_pred, est.T_world_rig);
    g.gate_m = o.guard_min_jump_m + o.guard_max_accel_mps2 * dt_s * dt_s;
    g.gate_rad = o.guard_min_jump_rad + o.guard_max_angular_accel_radps2 * dt_s * dt_s;
    g.jump = (metric && g.deviation_m > g.gate_m) || g.deviation_rad > g.gate_rad;
  }
  return g;
}

std::optional<ResolvedPose> resolve_pose(const std::vector<BearingObservation>& obs, const RigExtrinsics& T_rig_cam,
                                         const std::vector<PoseStart>& starts, const OdometryOptions& options,
                                         std::uint64_t ransac_seed) {
  std::vector<PoseStart> all = starts;
  RansacPoseOptions ro = options.ransac;
  ro.seed = ransac_seed;
  ro.min_iterations = std::max(ro.min_iterations, std::min(ro.max_iterations, 100));  // from scratch: look around
  if (const auto rs = ransac_rig_pose(obs, T_rig_cam, ro); rs) all.push_back({"RANSAC", rs->T_world_rig});
  std::optional<ResolvedPose> best;
  std::size_t tried = 0;
  for (const PoseStart& s : all) {
    auto r = optimize_pose(obs, T_rig_cam, s.T_world_rig, options.pose);
    ++tried;
    if (!r) continue;
    if (!best || r->num_inliers > best->estimate.num_inliers) best = ResolvedPose{std::move(*r), s.name, 0};
  }
  if (best) best->tried = tried;
  return best;
}

Matrix6d degraded_covariance(const Matrix6d& covariance, const GuardCheck& check, const OdometryOptions& o) {
  Matrix6d c = o.guard_covariance_inflation * covariance;
  const double var_m = std::pow(std::max(check.gate_m, check.deviation_m), 2);
  const double var_rad = std::pow(std::max(check.gate_rad, check.deviation_rad), 2);
  for (int i = 0; i < 3; ++i) c(i, i) = std::max(c(i, i), var_m);
  for (int i = 3; i < 6; ++i) c(i, i) = std::max(c(i, i), var_rad);
  return c;
}

Matrix6d extrapolation_covariance(double dt_s, const OdometryOptions& o) {
  const double dt2 = dt_s * dt_s;
  const double s_m = 0.5 * o.reinit_accel_sigma_mps2 * dt2, s_rad = 0.5 * o.reinit_angular_accel_sigma_radps2 * dt2;
  Matrix6d c = Matrix6d::Zero();
  for (int i = 0; i < 3; ++i) c(i, i) = s_m * s_m;
  for (int i = 3; i < 6; ++i) c(i, i) = s_rad * s_rad;
  return c;
}

Matrix6d propagate_anchor_covariance(const Matrix6d& cov_anchor, const Eigen::Isometry3d& T_world_anchor,
                                     const Eigen::Isometry3d& T_world_rig) {
  const Matrix6d Ad = se3_adjoint(T_world_rig.inverse() * T_world_anchor);
  return Ad * cov_anchor * Ad.transpose();
}

bool beyond_noise_gates(const Matrix6d& c, const OdometryOptions& o, double* sigma_m, double* sigma_rad) {
  *sigma_m = std::sqrt(std::max({c(0, 0), c(1, 1), c(2, 2), 0.0}));
  *sigma_rad = std::sqrt(std::max({c(3, 3), c(4, 4), c(5, 5), 0.0}));
  return *sigma_m > o.guard_min_jump_m || *sigma_rad > o.guard_min_jump_rad;
}

}  // namespace omnislam::estimation
