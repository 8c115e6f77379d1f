// Mei unified omnidirectional model with radial-tangential distortion (Mei &
// Rives 2007; Kalibr "omni-radtan", CamOdoCal "MEI", cv::omnidir).
//
// params = [fx, fy, cx, cy, xi, k1, k2, p1, p2]
//   m   = (x, y) / (z + xi |p|)          (projection from the unit sphere
//                                         through a centre xi behind it)
//   m_d = radtan(m; k1, k2, p1, p2)       (as pinhole-radtan, k3 = 0)
//   uv  = (fx m_dx + cx, fy m_dy + cy)    (cv::omnidir's skew s = 0)
// Valid (projection): z > -w |p| with w = xi for xi <= 1, 1 / xi otherwise,
//   and the distortion one-to-one at m.
// Unprojection: undistort by Newton's method (iterative), then lift with
//   r^2 = |m|^2 <= 1 / (xi^2 - 1) when xi > 1,
//   k = (xi + sqrt(1 + (1 - xi^2) r^2)) / (1 + r^2),  bearing = (k mx, k my, k - xi).
#pragma once

#include "common/camera/model_base.hpp"

namespace omnislam {

template <class Scalar_>
class Mei : public ModelBase<Mei<Scalar_>, Scalar_, 9> {
 public:
  OMNISLAM_CAMERA_MODEL_TYPES(Mei, 9);
  static constexpr const char* kName = "mei";
  static constexpr bool kIterativeUnprojection = true;
  static constexpr std::array<const char*, 9> kParamNames = {"fx", "fy", "cx", "cy", "xi",
                                                             "k1", "k2", "p1", "p2"};

  static Mei make_default() {
    VecN p;
    p << Scalar(438.6), Scalar(435.1), Scalar(321.7), Scalar(321.0), Scalar(1.305),
        Scalar(-0.2559), Scalar(0.0117), Scalar(-1.46e-3), Scalar(-5.8e-4);
    return Mei(p);
  }

  static const char* check_params(const VecN& p) {
    if (!(p[0] > Scalar(0) && p[1] > Scalar(0))) return "focal lengths fx, fy must be > 0";
    if (!(p[4] >= Scalar(0))) return "xi must be >= 0";
    return nullptr;
  }

  camera_math::RadTan<Scalar> distortion() const {
    return {params_[5], params_[6], params_[7], params_[8], Scalar(0)};
  }

  bool project(const Vec3& p_cam, Vec2* uv, Mat23* J_point = nullptr,
               Mat2N* J_param = nullptr) const {
    using std::sqrt;
    const Scalar xi = params_[4];
    const Scalar d = sqrt(p_cam.squaredNorm());
    const Scalar den = p_cam[2] + xi * d;
    if (!in_fov(p_cam) || !(den > Scalar(0))) return false;
    Eigen::Matrix<Scalar, 1, 3> dden_dp = xi / d * p_cam.transpose();
    dden_dp[2] += Scalar(1);
    Mat23 J_m_p;
    const Vec2 m = camera_math::divide_by_denominator<Scalar>(p_cam, den, dden_dp, &J_m_p);
    Eigen::Matrix<Scalar, 2, 2> J_uv_m;
    Eigen::Matrix<Scalar, 2, 5> J_uv_k;
    if (!camera_math::distort_and_apply_focal<Scalar>(m, J_m_p, distortion(), params_.data(), uv,
                                                      J_point, J_param, &J_uv_m, &J_uv_k)) {
      return false;
    }
    if (J_param) {
      J_param->col(4) = J_uv_m * (-m * d / den);  // d m / d xi = -m d / den
      J_param->template rightCols<4>() = J_uv_k.template leftCols<4>();
    }
    return true;
  }

  bool unproject_bearing(const Vec2& uv, Vec3* bearing_cam) const {
    using std::sqrt;
    const Scalar xi = params_[4];
    const Vec2 md = camera_math::remove_focal<Scalar>(uv, params_.data());
    Vec2 m;
    if (!camera_math::radtan_undistort<Scalar>(md, distortion(), &m)) return false;
    const Scalar r2 = m.squaredNorm();
    const Scalar disc = Scalar(1) + (Scalar(1) - xi * xi) * r2;
    if (!(disc >= Scalar(0))) return false;
    const Scalar k = (xi + sqrt(disc)) / (Scalar(1) + r2);
    *bearing_cam = Vec3(k * m[0], k * m[1], k - xi);
    return in_fov(*bearing_cam);  // the pixel's ray must project back here
  }

  /// The projection's validity rule z > -w |p|, w = min(xi, 1 / xi).
  bool in_fov(const Vec3& p) const {
    using std::sqrt;
    const Scalar xi = params_[4];
    const Scalar w = xi > Scalar(1) ? Scalar(1) / xi : xi;
    return p[2] > -w * sqrt(p.squaredNorm());
  }
};

}  // namespace omnislam
