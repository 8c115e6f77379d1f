// Double Sphere camera model (Usenko, Demmel, Cremers 2018, "The Double
// Sphere Camera Model"; Kalibr "ds").
//
// params = [fx, fy, cx, cy, xi, alpha]
//   d1 = |p|,  zs = xi d1 + z,  d2 = sqrt(x^2 + y^2 + zs^2)
//   m  = (x, y) / (alpha d2 + (1 - alpha) zs)
//   uv = (fx mx + cx, fy my + cy)
// Valid (projection): z > -w2 d1 with w1 = alpha / (1 - alpha) for
//   alpha <= 0.5, (1 - alpha) / alpha otherwise, and
//   w2 = (w1 + xi) / sqrt(2 w1 xi + xi^2 + 1).
// Valid (unprojection): r^2 <= 1 / (2 alpha - 1) when alpha > 0.5. Closed form:
//   mz = (1 - alpha^2 r^2) / (alpha sqrt(1 - (2 alpha - 1) r^2) + 1 - alpha)
//   k  = (mz xi + sqrt(mz^2 + (1 - xi^2) r^2)) / (mz^2 + r^2)
//   bearing = (k mx, k my, k mz - xi)     (unit length by construction)
#pragma once

#include "common/camera/model_base.hpp"

namespace omnislam {

template <class Scalar_>
class DoubleSphere : public ModelBase<DoubleSphere<Scalar_>, Scalar_, 6> {
 public:
  OMNISLAM_CAMERA_MODEL_TYPES(DoubleSphere, 6);
  static constexpr const char* kName = "double-sphere";
  static constexpr bool kIterativeUnprojection = false;
  static constexpr std::array<const char*, 6> kParamNames = {"fx", "fy", "cx",
                                                             "cy", "xi", "alpha"};

  static DoubleSphere make_default() {
    VecN p;
    p << Scalar(155.9), Scalar(154.4), Scalar(320.3), Scalar(318.2), Scalar(-0.1886),
        Scalar(0.6051);
    return DoubleSphere(p);
  }

  static const char* check_params(const VecN& p) {
    if (!(p[0] > Scalar(0) && p[1] > Scalar(0))) return "focal lengths fx, fy must be > 0";
    if (!(p[5] >= Scalar(0) && p[5] <= Scalar(1))) return "alpha must be in [0, 1]";
    if (!(p[4] > Scalar(-1) && p[4] < Scalar(1))) return "xi must be in (-1, 1)";
    return nullptr;
  }

  bool project(const Vec3& p_cam, Vec2* uv, Mat23* J_point = nullptr,
               Mat2N* J_param = nullptr) const {
    using std::sqrt;
    const Scalar x = p_cam[0], y = p_cam[1], z = p_cam[2];
    const Scalar xi = params_[4], alpha = params_[5];
    const Scalar d1 = sqrt(p_cam.squaredNorm());
    const Scalar zs = xi * d1 + z;
    const Scalar d2 = sqrt(x * x + y * y + zs * zs);
    const Scalar den = alpha * d2 + (Scalar(1) - alpha) * zs;
    if (!in_fov(p_cam) || !(den > Scalar(0))) return false;
    Eigen::Matrix<Scalar, 1, 3> dzs_dp = xi / d1 * p_cam.transpose();
    dzs_dp[2] += Scalar(1);
    const Eigen::Matrix<Scalar, 1, 3> dd2_dp =
        (Eigen::Matrix<Scalar, 1, 3>(x, y, Scalar(0)) + zs * dzs_dp) / d2;
    const Eigen::Matrix<Scalar, 1, 3> dden_dp = alpha * dd2_dp + (Scalar(1) - alpha) * dzs_dp;
    Mat23 J_m_p;
    const Vec2 m = camera_math::divide_by_denominator<Scalar>(p_cam, den, dden_dp, &J_m_p);
    camera_math::apply_focal<Scalar>(m, J_m_p, params_.data(), uv, J_point, J_param);
    if (J_param) {
      const Scalar* k = params_.data();
      const Scalar dden_dxi = alpha * zs * d1 / d2 + (Scalar(1) - alpha) * d1;
      J_param->col(4) = camera_math::denominator_param_column<Scalar>(m, den, dden_dxi, k);
      J_param->col(5) = camera_math::denominator_param_column<Scalar>(m, den, d2 - zs, k);
    }
    return true;
  }

  bool unproject_bearing(const Vec2& uv, Vec3* bearing_cam) const {
    using std::sqrt;
    const Scalar xi = params_[4], alpha = params_[5];
    const Vec2 m = camera_math::remove_focal<Scalar>(uv, params_.data());
    const Scalar mx = m[0], my = m[1];
    const Scalar r2 = mx * mx + my * my;
    const Scalar disc1 = Scalar(1) - (Scalar(2) * alpha - Scalar(1)) * r2;
    if (!(disc1 >= Scalar(0))) return false;
    const Scalar mz = (Scalar(1) - alpha * alpha * r2) / (alpha * sqrt(disc1) + Scalar(1) - alpha);
    const Scalar disc2 = mz * mz + (Scalar(1) - xi * xi) * r2;
    if (!(disc2 >= Scalar(0))) return false;
    const Scalar k = (mz * xi + sqrt(disc2)) / (mz * mz + r2);
    *bearing_cam = Vec3(k * mx, k * my, k * mz - xi);
    return in_fov(*bearing_cam);  // the pixel's ray must project back here
  }

  /// The projection's validity rule z > -w2 |p|.
  bool in_fov(const Vec3& p) const {
    using std::sqrt;
    const Scalar xi = params_[4];
    const Scalar w1 = camera_math::unified_fov_w(params_[5]);
    const Scalar w2 = (w1 + xi) / sqrt(Scalar(2) * w1 * xi + xi * xi + Scalar(1));
    return p[2] > -w2 * sqrt(p.squaredNorm());
  }
};

}  // namespace omnislam
