// Rigorous equisolid fisheye with photogrammetric (Brown-Conrady / Fraser)
// additional parameters. Valid over the whole sphere but the back pole, so it
// describes lenses with more than 180 degrees field of view.
//
// params = [f, cx, cy, k1, k2, k3, p1, p2, b1, b2]
//   theta = atan2(|(x, y)|, z)
//   m     = 2 sin(theta / 2) (x, y) / |(x, y)|     (ideal: r = 2 f sin(theta/2))
//   m_d   = m (1 + k1 r^2 + k2 r^4 + k3 r^6)
//           + (2 p1 mx my + p2 (r^2 + 2 mx^2), p1 (r^2 + 2 my^2) + 2 p2 mx my)
//   u     = cx + (f + b1) m_dx + b2 m_dy            (affinity b1, shear b2)
//   v     = cy + f m_dy
// r is the normalised radius |m| (dimensionless, r <= 2). This is the
// Agisoft/Fraser layout with an equisolid instead of an equidistant mapping,
// and with (cx, cy) in absolute pixels.
// Valid: theta < pi and the distortion one-to-one at m (det dm_d/dm > 0).
// Unprojection inverts the distortion by Newton's method (iterative), then
// theta = 2 asin(r / 2).
#pragma once

#include "common/camera/model_base.hpp"

namespace omnislam {

template <class Scalar_>
class Equisolid : public ModelBase<Equisolid<Scalar_>, Scalar_, 10> {
 public:
  OMNISLAM_CAMERA_MODEL_TYPES(Equisolid, 10);
  static constexpr const char* kName = "equisolid";
  static constexpr bool kIterativeUnprojection = true;
  static constexpr std::array<const char*, 10> kParamNames = {"f",  "cx", "cy", "k1", "k2",
                                                              "k3", "p1", "p2", "b1", "b2"};

  static Equisolid make_default() {
    VecN p;
    p << Scalar(165), Scalar(321), Scalar(319), Scalar(0.02), Scalar(-0.004), Scalar(0.0005),
        Scalar(3e-4), Scalar(-2e-4), Scalar(0.4), Scalar(-0.1);
    return Equisolid(p);
  }

  static const char* check_params(const VecN& p) {
    if (!(p[0] > Scalar(0) && p[0] + p[8] > Scalar(0))) return "focal length f and f + b1 must be > 0";
    return nullptr;
  }

  camera_math::RadTan<Scalar> distortion() const {
    return {params_[3], params_[4], params_[6], params_[7], params_[5]};
  }

  bool project(const Vec3& p_cam, Vec2* uv, Mat23* J_point = nullptr,
               Mat2N* J_param = nullptr) const {
    using std::cos;
    using std::sin;
    Vec2 m;
    Mat23 J_m_p;
    const Scalar theta = camera_math::radial_fisheye_normalize<Scalar>(
        p_cam, [](const Scalar& t) { return Scalar(2) * sin(t / Scalar(2)); },
        [](const Scalar& t) { return cos(t / Scalar(2)); }, &m, J_point ? &J_m_p : nullptr);
    if (!(theta < Scalar(M_PI))) return false;
    Eigen::Matrix<Scalar, 2, 2> J_md_m;
    Eigen::Matrix<Scalar, 2, 5> J_md_k;  // columns k1 k2 p1 p2 k3
    const Vec2 md = camera_math::radtan_distort<Scalar>(m, distortion(), &J_md_m,
                                                        J_param ? &J_md_k : nullptr);
    if (!(J_md_m.determinant() > Scalar(0))) return false;
    const Scalar f = params_[0], b1 = params_[8], b2 = params_[9];
    Eigen::Matrix<Scalar, 2, 2> A;
    A << f + b1, b2, Scalar(0), f;
    *uv = Vec2(params_[1] + A(0, 0) * md[0] + b2 * md[1], params_[2] + f * md[1]);
    if (J_point) *J_point = A * J_md_m * J_m_p;
    if (J_param) {
      J_param->setZero();
      (*J_param)(0, 0) = md[0];
      (*J_param)(1, 0) = md[1];
      (*J_param)(0, 1) = Scalar(1);
      (*J_param)(1, 2) = Scalar(1);
      const Eigen::Matrix<Scalar, 2, 5> J_uv_k = A * J_md_k;
      J_param->col(3) = J_uv_k.col(0);  // k1
      J_param->col(4) = J_uv_k.col(1);  // k2
      J_param->col(5) = J_uv_k.col(4);  // k3
      J_param->col(6) = J_uv_k.col(2);  // p1
      J_param->col(7) = J_uv_k.col(3);  // p2
      (*J_param)(0, 8) = md[0];
      (*J_param)(0, 9) = md[1];
    }
    return true;
  }

  bool unproject_bearing(const Vec2& uv, Vec3* bearing_cam) const {
    using std::asin;
    using std::sqrt;
    const Scalar f = params_[0], b1 = params_[8], b2 = params_[9];
    Vec2 md;
    md[1] = (uv[1] - params_[2]) / f;
    md[0] = (uv[0] - params_[1] - b2 * md[1]) / (f + b1);
    Vec2 m;
    if (!camera_math::radtan_undistort<Scalar>(md, distortion(), &m)) return false;
    const Scalar r = sqrt(m.squaredNorm());
    if (!(r < Scalar(2))) return false;
    *bearing_cam = camera_math::bearing_from_theta<Scalar>(m, Scalar(2) * asin(r / Scalar(2)));
    return true;
  }
};

}  // namespace omnislam
