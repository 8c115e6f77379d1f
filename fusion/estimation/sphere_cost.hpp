// Internal header (includes Ceres): sphere reprojection cost functors.
// Public fusion/estimation headers never include this file.
//
// Parameter blocks (all double):
//   pose     [7] = T_rig_world as (q_x, q_y, q_z, q_w, t_x, t_y, t_z), Eigen's
//                  quaternion order; manifold: ProductManifold of
//                  EigenQuaternionManifold and EuclideanManifold<3>
//                  (see pose_manifold()).
//   p_world  [3] = the map point (bundle adjustment only; the pose-only
//                  functors hold it as a constant).
//
// Residual kinds (on unit vectors b = observed, u = predicted direction):
//   kChord   (3): r (b - u). The first seed's sphere distance with radius r:
//                 |.| = 2 r sin(theta/2); rank 2 (only 2 DoF).
//   kTangent (2): sqrt(2 / (1 + b.u)) * E_b^T u, E_b = tangent_basis(b):
//                 the chord expressed in b's tangent plane. Its norm is
//                 2 sin(theta/2) ~ theta (the chord length: the same cost as
//                 kChord, with 2 DoF), monotonic over [0, pi] with a
//                 derivative <= 1, so a far outlier's pull stays bounded
//                 under a robust loss. Default.
// Both are divided by sigma [rad] (whitened), so a robust loss scale in
// radians becomes scale / sigma.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "fusion/estimation/se3.hpp"

namespace omnislam::estimation {

enum class ResidualKind { tangent, chord };

template <int kResiduals>
struct SphereResidual {
  static_assert(kResiduals == 2 || kResiduals == 3);
  // b (unit), its tangent basis, sphere radius, 1/sigma.
  template <class T>
  static void eval(const Eigen::Vector3d& b, const Eigen::Matrix<double, 3, 2>& E, double radius,
                   double inv_sigma, const Eigen::Matrix<T, 3, 1>& p, T* residual) {
    const Eigen::Matrix<T, 3, 1> u = p / p.norm();
    if constexpr (kResiduals == 3) {
      for (int k = 0; k < 3; ++k) residual[k] = T(radius * inv_sigma) * (T(b[k]) - u[k]);
    } else {
      using std::sqrt;
      const T c = T(1.0) + T(b[0]) * u[0] + T(b[1]) * u[1] + T(b[2]) * u[2];
      const T s = T(inv_sigma) * sqrt(T(2.0) / c);
      for (int k = 0; k < 2; ++k)
        residual[k] = s * (T(E(0, k)) * u[0] + T(E(1, k)) * u[1] + T(E(2, k)) * u[2]);
    }
  }
};

/// The first seed's model: one panoramic centre at the rig origin. The
/// observed bearing is rotated into the rig frame, X_s = r R_rig_cam b_cam,
/// and compared with r p_rig / |p_rig|, p_rig = T_rig_world X_w. The
/// lever arm t_rig_cam is ignored (that is the model's approximation).
template <int kResiduals>
struct SingleCentreSphereCost {
  SingleCentreSphereCost(const Eigen::Vector3d& bearing_cam, const Eigen::Isometry3d& T_rig_cam,
                         const Eigen::Vector3d& p_world, double sigma_rad, double radius)
      : b_rig((T_rig_cam.linear() * bearing_cam).normalized()),
        E(tangent_basis(b_rig)),
        p_world(p_world),
        radius(radius),
        inv_sigma(1.0 / sigma_rad) {}

  template <class T>
  Eigen::Matrix<T, 3, 1> p_rig(const T* pose, const Eigen::Matrix<T, 3, 1>& X) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(pose);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(pose + 4);
    return q * X + t;
  }
  template <class T>
  bool operator()(const T* pose, T* residual) const {
    SphereResidual<kResiduals>::eval(b_rig, E, radius, inv_sigma,
                                     p_rig(pose, p_world.cast<T>().eval()), residual);
    return true;
  }
  template <class T>
  bool operator()(const T* pose, const T* point, T* residual) const {
    SphereResidual<kResiduals>::eval(b_rig, E, radius, inv_sigma,
                                     p_rig(pose, Eigen::Map<const Eigen::Matrix<T, 3, 1>>(point).eval()),
                                     residual);
    return true;
  }

  /// Pose-only: parameter block pose[7].
  static ceres::CostFunction* Create(const Eigen::Vector3d& bearing_cam,
                                     const Eigen::Isometry3d& T_rig_cam,
                                     const Eigen::Vector3d& p_world, double sigma_rad,
                                     double radius = 1.0) {
    return new ceres::AutoDiffCostFunction<SingleCentreSphereCost, kResiduals, 7>(
        new SingleCentreSphereCost(bearing_cam, T_rig_cam, p_world, sigma_rad, radius));
  }
  /// With the point as a parameter: blocks pose[7], p_world[3].
  static ceres::CostFunction* CreateWithPoint(const Eigen::Vector3d& bearing_cam,
                                              const Eigen::Isometry3d& T_rig_cam, double sigma_rad,
                                              double radius = 1.0) {
    return new ceres::AutoDiffCostFunction<SingleCentreSphereCost, kResiduals, 7, 3>(
        new SingleCentreSphereCost(bearing_cam, T_rig_cam, Eigen::Vector3d::Zero(), sigma_rad,
                                   radius));
  }

  Eigen::Vector3d b_rig;
  Eigen::Matrix<double, 3, 2> E;
  Eigen::Vector3d p_world;
  double radius;
  double inv_sigma;
};

/// The rigorous model (default): every ray starts at its own camera centre,
///   p_cam = T_cam_rig T_rig_world X_w,  compared with bearing_cam.
template <int kResiduals>
struct MultiCentreSphereCost {
  MultiCentreSphereCost(const Eigen::Vector3d& bearing_cam, const Eigen::Isometry3d& T_rig_cam,
                        const Eigen::Vector3d& p_world, double sigma_rad)
      : b_cam(bearing_cam.normalized()),
        E(tangent_basis(b_cam)),
        R_cam_rig(T_rig_cam.linear().transpose()),
        t_cam_rig(-(T_rig_cam.linear().transpose() * T_rig_cam.translation())),
        p_world(p_world),
        inv_sigma(1.0 / sigma_rad) {}

  template <class T>
  Eigen::Matrix<T, 3, 1> p_cam(const T* pose, const Eigen::Matrix<T, 3, 1>& X) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(pose);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(pose + 4);
    const Eigen::Matrix<T, 3, 1> p_rig = q * X + t;
    return R_cam_rig.cast<T>() * p_rig + t_cam_rig.cast<T>();
  }
  template <class T>
  bool operator()(const T* pose, T* residual) const {
    SphereResidual<kResiduals>::eval(b_cam, E, 1.0, inv_sigma, p_cam(pose, p_world.cast<T>().eval()),
                                     residual);
    return true;
  }
  template <class T>
  bool operator()(const T* pose, const T* point, T* residual) const {
    SphereResidual<kResiduals>::eval(b_cam, E, 1.0, inv_sigma,
                                     p_cam(pose, Eigen::Map<const Eigen::Matrix<T, 3, 1>>(point).eval()),
                                     residual);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& bearing_cam,
                                     const Eigen::Isometry3d& T_rig_cam,
                                     const Eigen::Vector3d& p_world, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<MultiCentreSphereCost, kResiduals, 7>(
        new MultiCentreSphereCost(bearing_cam, T_rig_cam, p_world, sigma_rad));
  }
  static ceres::CostFunction* CreateWithPoint(const Eigen::Vector3d& bearing_cam,
                                              const Eigen::Isometry3d& T_rig_cam, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<MultiCentreSphereCost, kResiduals, 7, 3>(
        new MultiCentreSphereCost(bearing_cam, T_rig_cam, Eigen::Vector3d::Zero(), sigma_rad));
  }

  Eigen::Vector3d b_cam;
  Eigen::Matrix<double, 3, 2> E;
  Eigen::Matrix3d R_cam_rig;
  Eigen::Vector3d t_cam_rig;
  Eigen::Vector3d p_world;
  double inv_sigma;
};

/// The multi-centre tangent residual and its analytic Jacobians, shared by
/// the pose-only and the pose + point costs below. `x` is the pose block
/// (quaternion x y z w, translation), X the world point; J_pose (2x7 ambient,
/// row-major) and J_point (2x3, row-major) may be null.
inline bool multi_centre_tangent(const Eigen::Vector3d& b_cam, const Eigen::Matrix<double, 3, 2>& E,
                                 const Eigen::Matrix3d& R_cam_rig, const Eigen::Vector3d& t_cam_rig, double inv_sigma,
                                 const double* x, const Eigen::Vector3d& X, double* residuals, double* J_pose,
                                 double* J_point) {
  const Eigen::Quaterniond q(x[3], x[0], x[1], x[2]);
  const Eigen::Map<const Eigen::Vector3d> t(x + 4);
  const Eigen::Vector3d RX = q * X;
  const Eigen::Vector3d p = R_cam_rig * (RX + t) + t_cam_rig;
  const double n = p.norm();
  if (!(n > 0.0)) return false;
  const Eigen::Vector3d u = p / n;
  const double c = 1.0 + b_cam.dot(u);
  if (!(c > 1e-12)) return false;
  const double s = inv_sigma * std::sqrt(2.0 / c);
  const Eigen::Vector2d Etu = E.transpose() * u;
  Eigen::Map<Eigen::Vector2d> r_out(residuals);
  r_out = s * Etu;
  if (!J_pose && !J_point) return true;
  const Eigen::Matrix<double, 2, 3> dr_du = s * E.transpose() - (s / (2.0 * c)) * Etu * b_cam.transpose();
  const Eigen::Matrix<double, 2, 3> dr_dprig = dr_du * ((Eigen::Matrix3d::Identity() - u * u.transpose()) / n) * R_cam_rig;
  if (J_pose) {
    const Eigen::Matrix<double, 2, 3> J_alpha = -2.0 * dr_dprig * skew(RX);
    // P_q (4x3, rows x y z w): d(delta (x) q)/d delta = [q_w I - [q_v]x ; -q_v^T].
    const Eigen::Vector3d qv(x[0], x[1], x[2]);
    Eigen::Matrix<double, 4, 3> P_q;
    P_q.topRows<3>() = x[3] * Eigen::Matrix3d::Identity() - skew(qv);
    P_q.row(3) = -qv.transpose();
    Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(J_pose);
    J.leftCols<4>() = J_alpha * P_q.transpose();
    J.rightCols<3>() = dr_dprig;
  }
  if (J_point) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> JX(J_point);
    JX = dr_dprig * q.toRotationMatrix();
  }
  return true;
}

/// The default pose-only residual (multi-centre, tangent) with an analytic
/// Jacobian (the optimiser's hot path; autodiff costs about twice as much).
/// With p = p_cam, u = p/|p|, c = 1 + b.u, s = sqrt(2/c)/sigma:
///   r = s E^T u,
///   dr/du = s E^T - (s / 2c) (E^T u) b^T,   du/dp = (I - u u^T)/|p|,
///   dp/d(alpha, beta) = R_cam_rig [-2 [R_rig_world X]x, I]
/// in Ceres' tangent (q' = Exp(2 alpha) q, t' = t + beta). Ceres wants the
/// Jacobian w.r.t. the 7 ambient coordinates and multiplies it by the
/// manifold's PlusJacobian P; P has orthonormal columns for a unit
/// quaternion, so J_ambient = J_tangent P^T gives J_ambient P = J_tangent.
class MultiCentreTangentCost final : public ceres::SizedCostFunction<2, 7> {
 public:
  MultiCentreTangentCost(const Eigen::Vector3d& bearing_cam, const Eigen::Isometry3d& T_rig_cam,
                         const Eigen::Vector3d& p_world, double sigma_rad)
      : b_cam_(bearing_cam.normalized()),
        E_(tangent_basis(b_cam_)),
        R_cam_rig_(T_rig_cam.linear().transpose()),
        t_cam_rig_(-(T_rig_cam.linear().transpose() * T_rig_cam.translation())),
        p_world_(p_world),
        inv_sigma_(1.0 / sigma_rad) {}

  static ceres::CostFunction* Create(const Eigen::Vector3d& bearing_cam, const Eigen::Isometry3d& T_rig_cam,
                                     const Eigen::Vector3d& p_world, double sigma_rad) {
    return new MultiCentreTangentCost(bearing_cam, T_rig_cam, p_world, sigma_rad);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    return multi_centre_tangent(b_cam_, E_, R_cam_rig_, t_cam_rig_, inv_sigma_, parameters[0], p_world_, residuals,
                                jacobians ? jacobians[0] : nullptr, nullptr);
  }

 private:
  Eigen::Vector3d b_cam_;
  Eigen::Matrix<double, 3, 2> E_;
  Eigen::Matrix3d R_cam_rig_;
  Eigen::Vector3d t_cam_rig_;
  Eigen::Vector3d p_world_;
  double inv_sigma_;
};

/// The same residual with the point as a parameter too (bundle adjustment):
/// blocks pose[7], p_world[3]; dr/dX = dr/dp_rig R_rig_world. Analytic for
/// the same reason (the BA's residuals were most of its time with autodiff).
class MultiCentreTangentPointCost final : public ceres::SizedCostFunction<2, 7, 3> {
 public:
  MultiCentreTangentPointCost(const Eigen::Vector3d& bearing_cam, const Eigen::Isometry3d& T_rig_cam, double sigma_rad)
      : b_cam_(bearing_cam.normalized()),
        E_(tangent_basis(b_cam_)),
        R_cam_rig_(T_rig_cam.linear().transpose()),
        t_cam_rig_(-(T_rig_cam.linear().transpose() * T_rig_cam.translation())),
        inv_sigma_(1.0 / sigma_rad) {}

  static ceres::CostFunction* Create(const Eigen::Vector3d& bearing_cam, const Eigen::Isometry3d& T_rig_cam,
                                     double sigma_rad) {
    return new MultiCentreTangentPointCost(bearing_cam, T_rig_cam, sigma_rad);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    return multi_centre_tangent(b_cam_, E_, R_cam_rig_, t_cam_rig_, inv_sigma_, parameters[0],
                                Eigen::Map<const Eigen::Vector3d>(parameters[1]), residuals,
                                jacobians ? jacobians[0] : nullptr, jacobians ? jacobians[1] : nullptr);
  }

 private:
  Eigen::Vector3d b_cam_;
  Eigen::Matrix<double, 3, 2> E_;
  Eigen::Matrix3d R_cam_rig_;
  Eigen::Vector3d t_cam_rig_;
  double inv_sigma_;
};

/// Range prior on a point (bundle adjustment / LiDAR): (|p_cam| - range) / sigma,
/// p_cam = T_cam_rig T_rig_world X_w. Blocks pose[7], p_world[3].
struct RangePriorCost {
  RangePriorCost(const Eigen::Isometry3d& T_rig_cam, double range_m, double sigma_m)
      : R_cam_rig(T_rig_cam.linear().transpose()),
        t_cam_rig(-(T_rig_cam.linear().transpose() * T_rig_cam.translation())),
        range_m(range_m),
        inv_sigma(1.0 / sigma_m) {}
  template <class T>
  bool operator()(const T* pose, const T* point, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(pose);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(pose + 4);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> X(point);
    const Eigen::Matrix<T, 3, 1> p_cam = R_cam_rig.cast<T>() * (q * X + t) + t_cam_rig.cast<T>();
    residual[0] = (p_cam.norm() - T(range_m)) * T(inv_sigma);
    return true;
  }
  static ceres::CostFunction* Create(const Eigen::Isometry3d& T_rig_cam, double range_m,
                                     double sigma_m) {
    return new ceres::AutoDiffCostFunction<RangePriorCost, 1, 7, 3>(
        new RangePriorCost(T_rig_cam, range_m, sigma_m));
  }
  Eigen::Matrix3d R_cam_rig;
  Eigen::Vector3d t_cam_rig;
  double range_m;
  double inv_sigma;
};

using PoseManifold = ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>;

/// T_world_rig <-> the pose block (T_rig_world, quaternion xyzw + t).
inline void pose_to_block(const Eigen::Isometry3d& T_world_rig, double* block) {
  const Eigen::Isometry3d T_rig_world = T_world_rig.inverse();
  const Eigen::Quaterniond q(T_rig_world.linear());
  block[0] = q.x();
  block[1] = q.y();
  block[2] = q.z();
  block[3] = q.w();
  for (int k = 0; k < 3; ++k) block[4 + k] = T_rig_world.translation()[k];
}
inline Eigen::Isometry3d block_to_pose(const double* block) {
  Eigen::Isometry3d T_rig_world = Eigen::Isometry3d::Identity();
  T_rig_world.linear() =
      Eigen::Quaterniond(block[3], block[0], block[1], block[2]).normalized().toRotationMatrix();
  T_rig_world.translation() = Eigen::Vector3d(block[4], block[5], block[6]);
  return T_rig_world.inverse();
}

/// The pose block's tangent (alpha, beta) as a linear function of the right
/// perturbation delta = (rho, phi) of T_world_rig: (alpha, beta) = B delta.
/// Ceres' quaternion tangent is half a rotation vector, q' = Exp(2 alpha) q
/// (manifold.h), and t' = t + beta. To first order
///   T_rig_world' = Exp(-delta) T_rig_world  =>  alpha = -phi / 2,
///   beta = -rho + [t_rig_world]x phi.
inline Matrix6d tangent_from_right_delta(const Eigen::Isometry3d& T_world_rig) {
  const Eigen::Vector3d t_rw = T_world_rig.inverse().translation();
  Matrix6d B = Matrix6d::Zero();
  B.block<3, 3>(0, 3) = -0.5 * Eigen::Matrix3d::Identity();
  B.block<3, 3>(3, 0) = -Eigen::Matrix3d::Identity();
  B.block<3, 3>(3, 3) = skew(t_rw);
  return B;
}

}  // namespace omnislam::estimation
