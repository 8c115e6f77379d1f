// Small SE(3) / SO(3) helpers (Eigen only) for the estimator.
//
// Convention everywhere in fusion/estimation (same as RigPose.covariance in
// idl/omnislam/state.idl): a pose T_world_rig is perturbed on the RIGHT,
//   T = T_hat * Exp(delta),  delta = (rho [m], phi [rad]) in the rig frame,
// with Exp the SE(3) exponential of the twist (rho, phi):
//   Exp(delta) = [ Exp_so3(phi)   J_l(phi) rho ]
//                [ 0              1            ].
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace omnislam::estimation {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

/// Rodrigues: rotation matrix of the rotation vector phi [rad].
inline Eigen::Matrix3d so3_exp(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  if (a < 1e-12) return Eigen::Matrix3d::Identity() + skew(phi);
  return Eigen::AngleAxisd(a, phi / a).toRotationMatrix();
}

/// Rotation vector of R (angle in [0, pi]).
inline Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

/// Left Jacobian of SO(3) at phi.
inline Eigen::Matrix3d so3_left_jacobian(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  const Eigen::Matrix3d K = skew(phi);
  if (a < 1e-8) return Eigen::Matrix3d::Identity() + 0.5 * K;
  const double a2 = a * a;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(a)) / a2 * K +
         (a - std::sin(a)) / (a2 * a) * K * K;
}

/// SE(3) exponential of delta = (rho, phi).
inline Eigen::Isometry3d se3_exp(const Vector6d& delta) {
  const Eigen::Vector3d rho = delta.head<3>(), phi = delta.tail<3>();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = so3_exp(phi);
  T.translation() = so3_left_jacobian(phi) * rho;
  return T;
}

/// SE(3) logarithm, (rho, phi).
inline Vector6d se3_log(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d phi = so3_log(T.linear());
  Vector6d d;
  d.head<3>() = so3_left_jacobian(phi).inverse() * T.translation();
  d.tail<3>() = phi;
  return d;
}

/// The adjoint of T for delta = (rho, phi): T Exp(delta) T^-1 = Exp(Ad_T delta),
/// Ad_T = [R, [t]x R; 0, R]. A right perturbation of T_a seen at T_b = T_a T_ab
/// is delta_b = Ad_{T_ab^-1} delta_a (covariance Ad S Ad^T).
inline Matrix6d se3_adjoint(const Eigen::Isometry3d& T) {
  Matrix6d A = Matrix6d::Zero();
  const Eigen::Matrix3d R = T.linear();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = skew(T.translation()) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

/// T * Exp(delta): the right perturbation of the covariance convention.
inline Eigen::Isometry3d plus_right(const Eigen::Isometry3d& T, const Vector6d& delta) {
  return T * se3_exp(delta);
}

/// delta with T_b = T_a * Exp(delta), i.e. Log(T_a^-1 T_b).
inline Vector6d minus_right(const Eigen::Isometry3d& T_b, const Eigen::Isometry3d& T_a) {
  return se3_log(T_a.inverse() * T_b);
}

/// Angle between two (not necessarily unit) directions [rad], stable at 0 and pi.
inline double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// Rotation angle of T_a^-1 T_b [rad] and translation distance [m].
inline double rotation_error_rad(const Eigen::Isometry3d& T_a, const Eigen::Isometry3d& T_b) {
  return Eigen::AngleAxisd(T_a.linear().transpose() * T_b.linear()).angle();
}
inline double translation_error_m(const Eigen::Isometry3d& T_a, const Eigen::Isometry3d& T_b) {
  return (T_a.translation() - T_b.translation()).norm();
}

/// Orthonormal basis (columns) of the tangent plane at the unit vector b,
/// right-handed with b: e1 x e2 = b. Defined everywhere on the sphere.
inline Eigen::Matrix<double, 3, 2> tangent_basis(const Eigen::Vector3d& b) {
  // Pick the axis least aligned with b.
  Eigen::Vector3d a = Eigen::Vector3d::UnitX();
  if (std::abs(b.y()) < std::abs(b.x()) && std::abs(b.y()) <= std::abs(b.z()))
    a = Eigen::Vector3d::UnitY();
  else if (std::abs(b.z()) < std::abs(b.x()) && std::abs(b.z()) < std::abs(b.y()))
    a = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d e1 = b.cross(a).normalized();
  const Eigen::Vector3d e2 = b.cross(e1);
  Eigen::Matrix<double, 3, 2> E;
  E.col(0) = e1;
  E.col(1) = e2;
  return E;
}

}  // namespace omnislam::estimation
