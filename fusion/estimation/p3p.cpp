#include "fusion/estimation/p3p.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "common/eval/align.hpp"

namespace omnislam::estimation {

namespace {

// Polynomials in v as coefficient arrays, lowest degree first.
using Poly = std::vector<double>;

Poly mul(const Poly& a, const Poly& b) {
  Poly r(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) r[i + j] += a[i] * b[j];
  return r;
}
Poly add(const Poly& a, const Poly& b, double sb = 1.0) {
  Poly r(std::max(a.size(), b.size()), 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) r[i] += a[i];
  for (std::size_t i = 0; i < b.size(); ++i) r[i] += sb * b[i];
  return r;
}
Poly scale(const Poly& a, double s) {
  Poly r = a;
  for (double& x : r) x *= s;
  return r;
}
double eval(const Poly& p, double x) {
  double y = 0.0;
  for (std::size_t i = p.size(); i-- > 0;) y = y * x + p[i];
  return y;
}

}  // namespace

std::vector<double> real_polynomial_roots(const std::array<double, 5>& c) {
  int deg = 4;
  const double cmax = std::max({std::abs(c[0]), std::abs(c[1]), std::abs(c[2]), std::abs(c[3]),
                                std::abs(c[4])});
  if (!(cmax > 0.0) || !std::isfinite(cmax)) return {};
  while (deg > 0 && std::abs(c[deg]) <= 1e-14 * cmax) --deg;
  if (deg == 0) return {};
  // Companion matrix of the monic polynomial.
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(deg, deg);
  for (int i = 1; i < deg; ++i) M(i, i - 1) = 1.0;
  for (int i = 0; i < deg; ++i) M(i, deg - 1) = -c[i] / c[deg];
  const Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  const Poly p(c.begin(), c.begin() + deg + 1);
  Poly dp(deg, 0.0);
  for (int i = 1; i <= deg; ++i) dp[i - 1] = i * p[i];
  std::vector<double> roots;
  for (int i = 0; i < deg; ++i) {
    const std::complex<double> z = es.eigenvalues()(i);
    if (std::abs(z.imag()) > 1e-4 * std::max(1.0, std::abs(z))) continue;
    double x = z.real();
    for (int it = 0; it < 5; ++it) {  // Newton polish
      const double d = eval(dp, x);
      if (d == 0.0) break;
      const double step = eval(p, x) / d;
      x -= step;
      if (std::abs(step) <= 1e-15 * std::max(1.0, std::abs(x))) break;
    }
    roots.push_back(x);
  }
  return roots;
}

std::vector<Eigen::Isometry3d> solve_p3p(const std::array<Eigen::Vector3d, 3>& f,
                                         const std::array<Eigen::Vector3d, 3>& X) {
  // Squared distances opposite each bearing pair and the bearing cosines.
  const double a = (X[1] - X[2]).squaredNorm();  // |X2 - X3|^2
  const double b = (X[0] - X[2]).squaredNorm();  // |X1 - X3|^2
  const double c = (X[0] - X[1]).squaredNorm();  // |X1 - X2|^2
  if (!(a > 0.0 && b > 0.0 && c > 0.0)) return {};
  const double ca = f[1].dot(f[2]), cb = f[0].dot(f[2]), cg = f[0].dot(f[1]);

  // With s2 = u s1, s3 = v s1 and Q(v) = 1 + v^2 - 2 v cb:
  //   (E1) b (1 + u^2 - 2 u cg) = c Q(v)
  //   (E2) b (u^2 + v^2 - 2 u v ca) = a Q(v)
  // E1 - E2 is linear in u: u D(v) = N(v) with
  //   D = 2 b (cg - ca v),  N = b - c Q - b v^2 + a Q.
  const Poly Q = {1.0, -2.0 * cb, 1.0};
  const Poly D = {2.0 * b * cg, -2.0 * b * ca};
  const Poly N = add(add(add(Poly{b}, scale(Q, -c)), Poly{0.0, 0.0, -b}), scale(Q, a));
  // Substituting u = N / D into E1 times D^2:
  //   b N^2 - 2 b cg N D + (b - c Q) D^2 = 0   (quartic in v)
  const Poly quartic = add(add(scale(mul(N, N), b), scale(mul(N, D), -2.0 * b * cg)),
                           mul(add(Poly{b}, scale(Q, -c)), mul(D, D)));
  std::array<double, 5> coeffs{};
  for (std::size_t i = 0; i < 5 && i < quartic.size(); ++i) coeffs[i] = quartic[i];

  std::vector<Eigen::Isometry3d> out;
  for (const double v : real_polynomial_roots(coeffs)) {
    if (!(v > 0.0)) continue;
    const double d = eval(D, v);
    if (std::abs(d) < 1e-12 * std::max(1.0, std::abs(b))) continue;
    const double u = eval(N, v) / d;
    if (!(u > 0.0)) continue;
    const double q = eval(Q, v);
    if (!(q > 0.0)) continue;
    const double s1 = std::sqrt(b / q);
    const std::array<Eigen::Vector3d, 3> p_cam = {s1 * f[0], u * s1 * f[1], v * s1 * f[2]};
    // Rigid alignment world -> camera (common/eval's Umeyama, no scale).
    const Result<eval::Sim3> fit = eval::umeyama({X[0], X[1], X[2]}, {p_cam[0], p_cam[1], p_cam[2]},
                                                 /*with_scale=*/false);
    if (!fit) continue;
    Eigen::Isometry3d T_cam_world = Eigen::Isometry3d::Identity();
    T_cam_world.linear() = fit->R_ref_est;
    T_cam_world.translation() = fit->t_ref_est;
    out.push_back(T_cam_world);
  }
  return out;
}

}  // namespace omnislam::estimation
