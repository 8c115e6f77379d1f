// Aligning an estimated trajectory to the reference: Umeyama (1991)
// least-squares similarity / rigid transform between two point sets.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/core/result.hpp"

namespace omnislam::eval {

enum class AlignMode {
  none,  ///< identity
  se3,   ///< rotation + translation (Umeyama without scale)
  sim3,  ///< rotation + translation + scale (Umeyama with scale)
  /// The first matched pose pair: T = T_ref_0 * T_est_0^-1, no scale (evo's
  /// --align_origin). Right for a metric estimate whose world is its first
  /// pose, and for short straight runs where Umeyama's rotation about the
  /// line is undetermined.
  origin,
};

const char* to_string(AlignMode mode);
Result<AlignMode> parse_align_mode(const std::string& name);

/// p_ref = scale * R_ref_est * p_est + t_ref_est.
struct Sim3 {
  Eigen::Matrix3d R_ref_est = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_ref_est = Eigen::Vector3d::Zero();
  double scale = 1.0;

  Eigen::Vector3d apply(const Eigen::Vector3d& p_est) const { return scale * R_ref_est * p_est + t_ref_est; }
  /// Pose of the body in the reference world: rotation R*R_est, position apply(t_est).
  Eigen::Isometry3d apply(const Eigen::Isometry3d& T_est_body) const;
  Eigen::Matrix4d matrix() const;  ///< [sR t; 0 1]
};

/// Least-squares (scale,) R, t with dst ≈ scale * R * src + t over all points.
/// Errors: different sizes, fewer than 3 points, or points on a line
/// (covariance rank < 2), where the rotation is not determined.
Result<Sim3> umeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                     bool with_scale);

/// ok when n_to_align is -1 (all) or > 0.
Status check_n_to_align(long n_to_align);

/// The alignment that maps the first estimated pose onto the first reference pose (AlignMode::origin).
Sim3 align_origin(const Eigen::Isometry3d& T_world_ref_0, const Eigen::Isometry3d& T_world_est_0);

/// Alignment of the estimate positions onto the reference positions using the
/// first `n_to_align` pairs (all when < 0). `none` gives the identity;
/// `origin` is an error here (it needs poses: align_origin).
Result<Sim3> align_positions(const std::vector<Eigen::Vector3d>& p_ref,
                             const std::vector<Eigen::Vector3d>& p_est, AlignMode mode,
                             long n_to_align = -1);

}  // namespace omnislam::eval
