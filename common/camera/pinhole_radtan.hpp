// Pinhole + radial-tangential distortion (OpenCV / Kalibr "pinhole-radtan").
//
// params = [fx, fy, cx, cy, k1, k2, p1, p2, k3]
//   m   = (x / z, y / z)
//   m_d = m (1 + k1 r^2 + k2 r^4 + k3 r^6)
//         + (2 p1 mx my + p2 (r^2 + 2 mx^2), p1 (r^2 + 2 my^2) + 2 p2 mx my)
//   uv  = (fx m_dx + cx, fy m_dy + cy)
// Valid: z > 0 and the distortion is one-to-one at m (det dm_d/dm > 0).
// Unprojection inverts the distortion by Newton's method (iterative).
#pragma once

#include "common/camera/model_base.hpp"

namespace omnislam {

template <class Scalar_>
class PinholeRadtan : public ModelBase<PinholeRadtan<Scalar_>, Scalar_, 9> {
 public:
  OMNISLAM_CAMERA_MODEL_TYPES(PinholeRadtan, 9);
  static constexpr const char* kName = "pinhole-radtan";
  static constexpr bool kIterativeUnprojection = true;
  static constexpr std::array<const char*, 9> kParamNames = {"fx", "fy", "cx", "cy", "k1",
                                                             "k2", "p1", "p2", "k3"};

  static PinholeRadtan make_default() {
    VecN p;
    p << Scalar(460), Scalar(458), Scalar(367), Scalar(248), Scalar(-0.28), Scalar(0.074),
        Scalar(2e-4), Scalar(1.8e-5), Scalar(0);
    return PinholeRadtan(p);
  }

  static const char* check_params(const VecN& p) {
    if (!(p[0] > Scalar(0) && p[1] > Scalar(0))) return "focal lengths fx, fy must be > 0";
    return nullptr;
  }

  camera_math::RadTan<Scalar> distortion() const {
    return {params_[4], params_[5], params_[6], params_[7], params_[8]};
  }

  bool project(const Vec3& p_cam, Vec2* uv, Mat23* J_point = nullptr,
               Mat2N* J_param = nullptr) const {
    const Scalar z = p_cam[2];
    if (!(z > Scalar(0))) return false;
    Mat23 J_m_p;
    const Vec2 m = camera_math::divide_by_denominator<Scalar>(
        p_cam, z, Eigen::Matrix<Scalar, 1, 3>(Scalar(0), Scalar(0), Scalar(1)), &J_m_p);
    Eigen::Matrix<Scalar, 2, 2> J_uv_m;
    Eigen::Matrix<Scalar, 2, 5> J_uv_k;
    if (!camera_math::distort_and_apply_focal<Scalar>(m, J_m_p, distortion(), params_.data(), uv,
                                                      J_point, J_param, &J_uv_m, &J_uv_k)) {
      return false;
    }
    if (J_param) J_param->template rightCols<5>() = J_uv_k;
    return true;
  }

  bool unproject_bearing(const Vec2& uv, Vec3* bearing_cam) const {
    const Vec2 md = camera_math::remove_focal<Scalar>(uv, params_.data());
    Vec2 m;
    if (!camera_math::radtan_undistort<Scalar>(md, distortion(), &m)) return false;
    *bearing_cam = Vec3(m[0], m[1], Scalar(1)).normalized();
    return true;
  }
};

}  // namespace omnislam
