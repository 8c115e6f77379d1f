// Kannala-Brandt / equidistant fisheye (OpenCV `fisheye`, Kalibr
// "pinhole-equidistant").
//
// params = [fx, fy, cx, cy, k1, k2, k3, k4]
//   theta   = atan2(|(x, y)|, z)            (angle from the optical axis)
//   theta_d = theta (1 + k1 t^2 + k2 t^4 + k3 t^6 + k4 t^8),  t = theta
//   m       = theta_d (x, y) / |(x, y)|
//   uv      = (fx mx + cx, fy my + cy)
// OpenCV writes theta = atan(r) with r = |(x, y)| / z, which is the same for
// z > 0; atan2 extends the model beyond 90 degrees from the axis.
// Valid: theta < pi and d theta_d / d theta > 0 (the polynomial is monotonic).
// Unprojection solves theta_d(theta) by Newton's method (iterative).
#pragma once

#include "common/camera/model_base.hpp"

namespace omnislam {

template <class Scalar_>
class KannalaBrandt : public ModelBase<KannalaBrandt<Scalar_>, Scalar_, 8> {
 public:
  OMNISLAM_CAMERA_MODEL_TYPES(KannalaBrandt, 8);
  static constexpr const char* kName = "kannala-brandt";
  static constexpr bool kIterativeUnprojection = true;
  static constexpr std::array<const char*, 8> kParamNames = {"fx", "fy", "cx", "cy",
                                                             "k1", "k2", "k3", "k4"};

  static KannalaBrandt make_default() {
    VecN p;
    p << Scalar(380), Scalar(381), Scalar(510), Scalar(514), Scalar(0.010), Scalar(0.019),
        Scalar(-0.0085), Scalar(0.0012);
    return KannalaBrandt(p);
  }

  static const char* check_params(const VecN& p) {
    if (!(p[0] > Scalar(0) && p[1] > Scalar(0))) return "focal lengths fx, fy must be > 0";
    return nullptr;
  }

  /// theta_d(theta) and its derivative.
  Scalar theta_d(const Scalar& t, Scalar* dt = nullptr) const {
    const Scalar t2 = t * t;
    const Scalar k1 = params_[4], k2 = params_[5], k3 = params_[6], k4 = params_[7];
    if (dt)
      *dt = Scalar(1) + t2 * (Scalar(3) * k1 +
                              t2 * (Scalar(5) * k2 + t2 * (Scalar(7) * k3 + t2 * Scalar(9) * k4)));
    return t * (Scalar(1) + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))));
  }

  bool project(const Vec3& p_cam, Vec2* uv, Mat23* J_point = nullptr,
               Mat2N* J_param = nullptr) const {
    Vec2 m;
    Mat23 J_m_p;
    const Scalar theta = camera_math::radial_fisheye_normalize<Scalar>(
        p_cam, [this](const Scalar& t) { return theta_d(t); },
        [this](const Scalar& t) {
          Scalar d;
          theta_d(t, &d);
          return d;
        },
        &m, J_point ? &J_m_p : nullptr);
    Scalar dtd;
    theta_d(theta, &dtd);
    if (!(theta < Scalar(M_PI)) || !(dtd > Scalar(0))) return false;
    camera_math::apply_focal<Scalar>(m, J_m_p, params_.data(), uv, J_point, J_param);
    if (J_param) {
      const Scalar fx = params_[0], fy = params_[1];
      // d m / d k_i = theta^(2i+1) (x, y) / rho = m theta^(2i) / (1 + ...).
      const Scalar poly = theta > Scalar(0) ? theta_d(theta) / theta : Scalar(1);
      Scalar t_pow = theta * theta;
      for (int i = 0; i < 4; ++i) {
        (*J_param)(0, 4 + i) = fx * m[0] * t_pow / poly;
        (*J_param)(1, 4 + i) = fy * m[1] * t_pow / poly;
        t_pow *= theta * theta;
      }
    }
    return true;
  }

  bool unproject_bearing(const Vec2& uv, Vec3* bearing_cam) const {
    using std::sqrt;
    using Vec1 = Eigen::Matrix<Scalar, 1, 1>;
    const Vec2 m = camera_math::remove_focal<Scalar>(uv, params_.data());
    const Vec1 td(sqrt(m.squaredNorm()));
    Vec1 theta;
    const bool ok = camera_math::damped_newton<Scalar, 1>(
        [this](const Vec1& t, Eigen::Matrix<Scalar, 1, 1>* J) {
          return Vec1(theta_d(t[0], &(*J)(0, 0)));
        },
        td, td, &theta);
    const Scalar t = theta[0];
    if (!ok || !(t >= Scalar(0)) || !(t < Scalar(M_PI))) return false;
    *bearing_cam = camera_math::bearing_from_theta<Scalar>(m, t);
    return true;
  }
};

}  // namespace omnislam
