// Building blocks shared by the camera model templates (header-only, Eigen).
//
// Every model is a chain  p_cam -> m (normalised 2-D point) -> m_d (distorted)
// -> uv (pixel). The pieces below compute one link each, with its Jacobian,
// so the models only compose them. All functions are templates over the
// scalar so ceres::Jet works; math calls are unqualified (ADL picks Jet's).
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/LU>

namespace omnislam::camera_math {

template <class S>
using Vec2 = Eigen::Matrix<S, 2, 1>;
template <class S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using Mat22 = Eigen::Matrix<S, 2, 2>;
template <class S>
using Mat23 = Eigen::Matrix<S, 2, 3>;

/// Radial-tangential (Brown-Conrady, OpenCV order) coefficients.
template <class S>
struct RadTan {
  S k1, k2, p1, p2, k3;
};

/// m_d = m (1 + k1 r^2 + k2 r^4 + k3 r^6) + tangential(p1, p2).
/// J_m: 2x2 w.r.t. m. J_k: 2x5 w.r.t. (k1, k2, p1, p2, k3).
template <class S>
Vec2<S> radtan_distort(const Vec2<S>& m, const RadTan<S>& c, Mat22<S>* J_m = nullptr,
                       Eigen::Matrix<S, 2, 5>* J_k = nullptr) {
  const S x = m[0], y = m[1];
  const S xx = x * x, yy = y * y, xy = x * y;
  const S r2 = xx + yy;
  const S radial = S(1) + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  Vec2<S> md;
  md[0] = x * radial + S(2) * c.p1 * xy + c.p2 * (r2 + S(2) * xx);
  md[1] = y * radial + c.p1 * (r2 + S(2) * yy) + S(2) * c.p2 * xy;
  if (J_m) {
    const S dradial_dr2 = c.k1 + r2 * (S(2) * c.k2 + S(3) * c.k3 * r2);
    const S off = S(2) * xy * dradial_dr2 + S(2) * c.p1 * x + S(2) * c.p2 * y;
    (*J_m)(0, 0) = radial + S(2) * xx * dradial_dr2 + S(2) * c.p1 * y + S(6) * c.p2 * x;
    (*J_m)(0, 1) = off;
    (*J_m)(1, 0) = off;
    (*J_m)(1, 1) = radial + S(2) * yy * dradial_dr2 + S(6) * c.p1 * y + S(2) * c.p2 * x;
  }
  if (J_k) {
    const S r4 = r2 * r2;
    (*J_k) << x * r2, x * r4, S(2) * xy, r2 + S(2) * xx, x * r4 * r2,  //
        y * r2, y * r4, r2 + S(2) * yy, S(2) * xy, y * r4 * r2;
  }
  return md;
}

/// Solves f(x) = target by damped Newton's method. `f(x, &J)` returns the
/// value and its Jacobian; a step is accepted only where det J > 0 (the map is
/// one-to-one there) and the residual shrinks, halving it otherwise. Starts
/// at x0, pulled towards 0 until det J > 0. Returns false when it does not
/// converge (|residual| <= tol (1 + |target|)) or leaves the one-to-one part.
template <class S, int D, class F>
bool damped_newton(F f, const Eigen::Matrix<S, D, 1>& target, Eigen::Matrix<S, D, 1> x,
                   Eigen::Matrix<S, D, 1>* solution, S tol = S(1e-14)) {
  using Vec = Eigen::Matrix<S, D, 1>;
  using Mat = Eigen::Matrix<S, D, D>;
  using std::sqrt;
  const S limit = tol * (S(1) + sqrt(target.squaredNorm()));
  Mat J;
  Vec r = f(x, &J) - target;
  for (int shrink = 0; !(J.determinant() > S(0)); ++shrink) {
    if (shrink == 60) return false;
    x *= S(0.5);
    r = f(x, &J) - target;
  }
  S r2 = r.squaredNorm();
  for (int it = 0; it < 100; ++it) {
    if (r2 <= limit * limit) {
      *solution = x;
      return true;
    }
    const Vec step = J.inverse() * r;
    S t(1);
    bool accepted = false;
    for (int bt = 0; bt < 40 && !accepted; ++bt, t *= S(0.5)) {
      const Vec xn = x - t * step;
      Mat Jn;
      const Vec rn = f(xn, &Jn) - target;
      const S rn2 = rn.squaredNorm();
      if (Jn.determinant() > S(0) && rn2 < r2) {
        x = xn;
        r = rn;
        J = Jn;
        r2 = rn2;
        accepted = true;
      }
    }
    if (!accepted) break;
  }
  if (r2 <= limit * limit) {
    *solution = x;
    return true;
  }
  return false;
}

/// Inverts radtan_distort (iterative); false outside the one-to-one part.
template <class S>
bool radtan_undistort(const Vec2<S>& md, const RadTan<S>& c, Vec2<S>* m) {
  return damped_newton<S, 2>(
      [&c](const Vec2<S>& x, Mat22<S>* J) { return radtan_distort<S>(x, c, J); }, md, md, m);
}

/// m = (x, y) / den, given d den / d p. Used by pinhole, unified (Mei),
/// EUCM and double sphere projections.
template <class S>
Vec2<S> divide_by_denominator(const Vec3<S>& p, const S& den, const Eigen::Matrix<S, 1, 3>& dden_dp,
                              Mat23<S>* J_m_p) {
  const S inv = S(1) / den;
  Vec2<S> m(p[0] * inv, p[1] * inv);
  if (J_m_p) {
    J_m_p->setZero();
    (*J_m_p)(0, 0) = inv;
    (*J_m_p)(1, 1) = inv;
    J_m_p->row(0) -= m[0] * inv * dden_dp;
    J_m_p->row(1) -= m[1] * inv * dden_dp;
  }
  return m;
}

/// Radially symmetric fisheye mapping: m = g(theta) * (x, y) / rho with
/// theta = atan2(rho, z), rho = |(x, y)|. `g` and `dg` evaluate g(theta) and
/// g'(theta); both models using it have g(0) = 0, g'(0) = 1. Returns theta.
template <class S, class G, class DG>
S radial_fisheye_normalize(const Vec3<S>& p, G g, DG dg, Vec2<S>* m, Mat23<S>* J_m_p) {
  using std::atan2;
  using std::sqrt;
  const S x = p[0], y = p[1], z = p[2];
  const S rho2 = x * x + y * y;
  if (rho2 <= S(1e-24) * (z * z)) {
    // On the optical axis: theta ~ rho / z, g(theta) / rho ~ 1 / z (z > 0).
    const S inv = S(1) / z;
    *m = Vec2<S>(x * inv, y * inv);
    if (J_m_p) *J_m_p << inv, S(0), -x * inv * inv, S(0), inv, -y * inv * inv;
    return z > S(0) ? S(0) : S(M_PI);  // callers reject theta = pi
  }
  const S rho = sqrt(rho2);
  const S theta = atan2(rho, z);
  const S gt = g(theta);
  const S s = gt / rho;
  *m = Vec2<S>(s * x, s * y);
  if (J_m_p) {
    const S n2 = rho2 + z * z;
    const S dgt = dg(theta);
    // d theta / d p = (z x / (rho n2), z y / (rho n2), -rho / n2)
    const S a = dgt * z / (rho2 * n2) - gt / (rho2 * rho);  // ds/dx = a x, ds/dy = a y
    const S ds_dz = -dgt / n2;
    *J_m_p << s + a * x * x, a * x * y, x * ds_dz,  //
        a * x * y, s + a * y * y, y * ds_dz;
  }
  return theta;
}

/// Bearing on the unit sphere at angle theta from +z, in the direction of m.
template <class S>
Vec3<S> bearing_from_theta(const Vec2<S>& m, const S& theta) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const S r = sqrt(m.squaredNorm());
  if (!(r > S(0))) return Vec3<S>(S(0), S(0), S(1));
  const S s = sin(theta) / r;
  return Vec3<S>(s * m[0], s * m[1], cos(theta));
}

/// Last link of the models with params [fx, fy, cx, cy, ...]:
/// uv = (fx mx + cx, fy my + cy), J_point = diag(fx, fy) J_m_p, and J_param
/// zeroed but for its first four (focal, principal point) columns.
template <class S, class JParam>
void apply_focal(const Vec2<S>& m, const Mat23<S>& J_m_p, const S* params, Vec2<S>* uv,
                 Mat23<S>* J_point, JParam* J_param) {
  const S fx = params[0], fy = params[1];
  *uv = Vec2<S>(fx * m[0] + params[2], fy * m[1] + params[3]);
  if (J_point) *J_point = Eigen::DiagonalMatrix<S, 2>(fx, fy) * J_m_p;
  if (J_param) {
    J_param->setZero();
    (*J_param)(0, 0) = m[0];
    (*J_param)(1, 1) = m[1];
    (*J_param)(0, 2) = S(1);
    (*J_param)(1, 3) = S(1);
  }
}

/// Inverse of the focal step: m = ((u - cx) / fx, (v - cy) / fy).
template <class S>
Vec2<S> remove_focal(const Vec2<S>& uv, const S* params) {
  return Vec2<S>((uv[0] - params[2]) / params[0], (uv[1] - params[3]) / params[1]);
}

/// d uv / d k for a model whose m = (x, y) / den: diag(fx, fy) (-m / den) dden_dk.
template <class S>
Vec2<S> denominator_param_column(const Vec2<S>& m, const S& den, const S& dden_dk,
                                 const S* params) {
  return Vec2<S>(-params[0] * m[0] / den * dden_dk, -params[1] * m[1] / den * dden_dk);
}

/// m -> radtan -> pixel for the models with params [fx, fy, cx, cy, ...]
/// (pinhole-radtan, Mei). Fills uv, J_point and the focal columns of
/// J_param; returns J_uv_m and (when J_param is asked) J_uv_k (2x5, k1 k2 p1
/// p2 k3) for the model's own columns. False where the distortion folds.
template <class S, class JParam>
bool distort_and_apply_focal(const Vec2<S>& m, const Mat23<S>& J_m_p, const RadTan<S>& c,
                             const S* params, Vec2<S>* uv, Mat23<S>* J_point, JParam* J_param,
                             Mat22<S>* J_uv_m, Eigen::Matrix<S, 2, 5>* J_uv_k) {
  Mat22<S> J_md_m;
  Eigen::Matrix<S, 2, 5> J_md_k;
  const Vec2<S> md = radtan_distort<S>(m, c, &J_md_m, J_param ? &J_md_k : nullptr);
  if (!(J_md_m.determinant() > S(0))) return false;
  const Mat23<S> J_md_p = J_md_m * J_m_p;
  apply_focal<S>(md, J_md_p, params, uv, J_point, J_param);
  const Eigen::DiagonalMatrix<S, 2> F(params[0], params[1]);
  *J_uv_m = F * J_md_m;
  if (J_param) *J_uv_k = F * J_md_k;
  return true;
}

/// Jacobian of a unit bearing b(uv) from the projection's point Jacobian at b:
/// J_uv_p * J = I and b^T J = 0 (the bearing stays on the sphere).
template <class S>
Eigen::Matrix<S, 3, 2> unprojection_jacobian(const Vec3<S>& bearing, const Mat23<S>& J_uv_p) {
  Eigen::Matrix<S, 3, 3> A;
  A.template topRows<2>() = J_uv_p;
  A.row(2) = bearing.transpose();
  Eigen::Matrix<S, 3, 2> rhs = Eigen::Matrix<S, 3, 2>::Zero();
  rhs(0, 0) = S(1);
  rhs(1, 1) = S(1);
  return A.inverse() * rhs;
}

/// For the unified-family validity rules: w = a / (1 - a) for a <= 0.5,
/// (1 - a) / a otherwise.
template <class S>
S unified_fov_w(const S& a) {
  return a > S(0.5) ? (S(1) - a) / a : a / (S(1) - a);
}

}  // namespace omnislam::camera_math
