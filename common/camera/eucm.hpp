// Extended Unified Camera Model (Khomutenko et al. 2016; as in Usenko et al.
// 2018, "The Double Sphere Camera Model", Kalibr "eucm").
//
// params = [fx, fy, cx, cy, alpha, beta]
//   d  = sqrt(beta (x^2 + y^2) + z^2)
//   m  = (x, y) / (alpha d + (1 - alpha) z)
//   uv = (fx mx + cx, fy my + cy)
// Valid (projection): z > -w d with w = alpha / (1 - alpha) for alpha <= 0.5,
//   (1 - alpha) / alpha otherwise.
// Valid (unprojection): r^2 = mx^2 + my^2 <= 1 / (beta (2 alpha - 1)) when
//   alpha > 0.5. Closed form:
//   mz = (1 - beta alpha^2 r^2) / (alpha sqrt(1 - (2 alpha - 1) beta r^2) + 1 - alpha)
//   bearing = (mx, my, mz) / |(mx, my, mz)|
#pragma once

#include "common/camera/model_base.hpp"

namespace omnislam {

template <class Scalar_>
class ExtendedUnified : public ModelBase<ExtendedUnified<Scalar_>, Scalar_, 6> {
 public:
  OMNISLAM_CAMERA_MODEL_TYPES(ExtendedUnified, 6);
  static constexpr const char* kName = "eucm";
  static constexpr bool kIterativeUnprojection = false;
  static constexpr std::array<const char*, 6> kParamNames = {"fx", "fy", "cx",
                                                             "cy", "alpha", "beta"};

  static ExtendedUnified make_default() {
    VecN p;
    p << Scalar(191.2), Scalar(189.6), Scalar(320.2), Scalar(318.2), Scalar(0.6586),
        Scalar(1.0232);
    return ExtendedUnified(p);
  }

  static const char* check_params(const VecN& p) {
    if (!(p[0] > Scalar(0) && p[1] > Scalar(0))) return "focal lengths fx, fy must be > 0";
    if (!(p[4] >= Scalar(0) && p[4] <= Scalar(1))) return "alpha must be in [0, 1]";
    if (!(p[5] > Scalar(0))) return "beta must be > 0";
    return nullptr;
  }

  bool project(const Vec3& p_cam, Vec2* uv, Mat23* J_point = nullptr,
               Mat2N* J_param = nullptr) const {
    using std::sqrt;
    const Scalar x = p_cam[0], y = p_cam[1], z = p_cam[2];
    const Scalar alpha = params_[4], beta = params_[5];
    const Scalar rho2 = x * x + y * y;
    const Scalar d = sqrt(beta * rho2 + z * z);
    const Scalar den = alpha * d + (Scalar(1) - alpha) * z;
    if (!in_fov(p_cam)) return false;
    const Eigen::Matrix<Scalar, 1, 3> dden_dp(alpha * beta * x / d, alpha * beta * y / d,
                                              alpha * z / d + Scalar(1) - alpha);
    Mat23 J_m_p;
    const Vec2 m = camera_math::divide_by_denominator<Scalar>(p_cam, den, dden_dp, &J_m_p);
    camera_math::apply_focal<Scalar>(m, J_m_p, params_.data(), uv, J_point, J_param);
    if (J_param) {
      const Scalar* k = params_.data();
      J_param->col(4) = camera_math::denominator_param_column<Scalar>(m, den, d - z, k);
      J_param->col(5) =
          camera_math::denominator_param_column<Scalar>(m, den, alpha * rho2 / (Scalar(2) * d), k);
    }
    return true;
  }

  bool unproject_bearing(const Vec2& uv, Vec3* bearing_cam) const {
    using std::sqrt;
    const Scalar alpha = params_[4], beta = params_[5];
    const Vec2 m = camera_math::remove_focal<Scalar>(uv, params_.data());
    const Scalar mx = m[0], my = m[1];
    const Scalar r2 = mx * mx + my * my;
    const Scalar disc = Scalar(1) - (Scalar(2) * alpha - Scalar(1)) * beta * r2;
    if (!(disc >= Scalar(0))) return false;
    const Scalar mz = (Scalar(1) - beta * alpha * alpha * r2) /
                      (alpha * sqrt(disc) + Scalar(1) - alpha);
    *bearing_cam = Vec3(mx, my, mz).normalized();
    return in_fov(*bearing_cam);  // the pixel's ray must project back here
  }

  /// The projection's validity rule, z > -w d and a positive denominator.
  bool in_fov(const Vec3& p) const {
    using std::sqrt;
    const Scalar alpha = params_[4];
    const Scalar d = sqrt(params_[5] * (p[0] * p[0] + p[1] * p[1]) + p[2] * p[2]);
    return p[2] > -camera_math::unified_fov_w(alpha) * d &&
           alpha * d + (Scalar(1) - alpha) * p[2] > Scalar(0);
  }
};

}  // namespace omnislam
