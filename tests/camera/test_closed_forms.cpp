// Models against closed forms computed independently of our code.
#include <gtest/gtest.h>

#include "common/camera/camera_model.hpp"

namespace omnislam {
namespace {

struct Reference {
  Eigen::Vector3d p_cam;
  Eigen::Vector2d uv;
};

/// project(p) must hit the hand-computed pixel; unproject must return p's direction.
template <class M, size_t N>
void check_references(const M& m, const Reference (&refs)[N]) {
  for (const Reference& r : refs) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(m.project(r.p_cam, &uv)) << r.p_cam.transpose();
    EXPECT_NEAR((uv - r.uv).norm(), 0.0, 1e-8) << r.p_cam.transpose();
    Eigen::Vector3d b;
    ASSERT_TRUE(m.unproject(r.uv, &b));
    EXPECT_NEAR((b - r.p_cam.normalized()).norm(), 0.0, 1e-10);
  }
}

// Equisolid without distortion: r = 2 f sin(theta / 2), also beyond 90 deg.
TEST(ClosedForm, EquisolidIsTwoFSinHalfTheta) {
  Equisolid<double>::VecN p = Equisolid<double>::VecN::Zero();
  const double f = 165.0, cx = 321.0, cy = 319.0;
  p[0] = f;
  p[1] = cx;
  p[2] = cy;
  const Equisolid<double> m(p);
  for (double deg : {0.5, 10.0, 45.0, 89.0, 90.0, 95.0, 120.0, 170.0, 179.0}) {
    for (double phi : {0.0, 1.0, 2.5, -2.0}) {
      const double t = deg * M_PI / 180.0;
      const Eigen::Vector3d dir(std::sin(t) * std::cos(phi), std::sin(t) * std::sin(phi),
                                std::cos(t));
      Eigen::Vector2d uv;
      ASSERT_TRUE(m.project(3.0 * dir, &uv)) << deg;
      const double r = 2.0 * f * std::sin(t / 2.0);
      EXPECT_NEAR(uv[0], cx + r * std::cos(phi), 1e-9) << deg;
      EXPECT_NEAR(uv[1], cy + r * std::sin(phi), 1e-9) << deg;
      Eigen::Vector3d b;
      ASSERT_TRUE(m.unproject(uv, &b));
      EXPECT_NEAR(std::acos(std::clamp(b[2], -1.0, 1.0)), t, 1e-9) << deg;
    }
  }
  // The 190-degree Ricoh lens: a ray at 95 deg is 2 f sin(47.5 deg) from the centre.
  Eigen::Vector2d uv;
  ASSERT_TRUE(m.project({std::sin(95 * M_PI / 180), 0, std::cos(95 * M_PI / 180)}, &uv));
  EXPECT_NEAR(uv[0] - cx, 2 * f * std::sin(47.5 * M_PI / 180), 1e-9);
}

// Affinity b1 scales x, shear b2 adds y: u = cx + (f + b1) x + b2 y, v = cy + f y.
TEST(ClosedForm, EquisolidAffinityAndShear) {
  Equisolid<double>::VecN p = Equisolid<double>::VecN::Zero();
  p << 200, 300, 310, 0, 0, 0, 0, 0, 5, -3;
  const Equisolid<double> m(p);
  const double t = 1.2, phi = 0.4;
  Eigen::Vector2d uv;
  ASSERT_TRUE(m.project({std::sin(t) * std::cos(phi), std::sin(t) * std::sin(phi), std::cos(t)}, &uv));
  const double x = 2 * std::sin(t / 2) * std::cos(phi), y = 2 * std::sin(t / 2) * std::sin(phi);
  EXPECT_NEAR(uv[0], 300 + 205 * x - 3 * y, 1e-9);
  EXPECT_NEAR(uv[1], 310 + 200 * y, 1e-9);
}

// Double Sphere (Usenko et al. 2018) with the Theta S front calibration
// from Kalibr. References computed by hand (Python, math module) with the
// paper's geometric construction: normalise onto sphere 1, shift by xi,
// normalise onto sphere 2, pinhole shifted by alpha / (1 - alpha) with focal
// f / (1 - alpha). This is a different route from the closed formula.
TEST(ClosedForm, DoubleSphereMatchesPaper) {
  DoubleSphere<double>::VecN p;
  p << 155.87017636931415, 154.43961091210565, 320.3041386770128, 318.16556297388814,
      -0.1886089686705862, 0.6051337642526069;
  const DoubleSphere<double> m(p);
  const Reference refs[] = {
      {{0.3, -0.2, 1.0}, {375.549298695048, 281.673480410055}},
      {{1.0, 0.5, 0.2}, {552.599352974962, 433.247175597194}},
      {{-0.8, 0.6, -0.3}, {60.256417371154, 511.411329254565}},
      {{0.0, 0.0, 2.0}, {320.304138677013, 318.165562973888}},
      {{2.0, -1.0, -0.5}, {604.243839575966, 177.498701773213}},
  };
  check_references(m, refs);
}

// EUCM (Khomutenko 2016, as written in Usenko et al. 2018 eq. 26-28) with
// the Theta S front calibration, by hand (Python):
//   d = sqrt(beta (x^2 + y^2) + z^2), u = fx x / (alpha d + (1 - alpha) z) + cx.
TEST(ClosedForm, EucmMatchesPaper) {
  ExtendedUnified<double>::VecN p;
  p << 191.19560936430332, 189.59487897941656, 320.24541663401783, 318.1739599695534,
      0.6585621505535395, 1.023235543871154;
  const ExtendedUnified<double> m(p);
  const Reference refs[] = {
      {{0.3, -0.2, 1.0}, {375.269215916146, 281.798541096814}},
      {{1.0, 0.5, 0.2}, {552.097730078630, 433.129558204217}},
      {{-0.8, 0.6, -0.3}, {62.055024010521, 510.195535697115}},
      {{0.0, 0.0, 2.0}, {320.245416634018, 318.173959969553}},
      {{2.0, -1.0, -0.5}, {602.486061630118, 178.235126883832}},
  };
  check_references(m, refs);
}

// The unified family's field-of-view limits in closed form: Mei with xi > 1
// sees up to cos(theta) = -1 / xi; EUCM / DS with alpha = 0.5 and beta = 1 /
// xi = 0 reduce to the same limit (w = 1).
TEST(ClosedForm, FieldOfViewLimits) {
  Mei<double>::VecN p = Mei<double>::VecN::Zero();
  p << 400, 400, 320, 320, 1.5, 0, 0, 0, 0;
  const Mei<double> mei(p);
  const double limit = std::acos(-1.0 / 1.5);
  auto dir = [](double t) { return Eigen::Vector3d(std::sin(t), 0, std::cos(t)); };
  Eigen::Vector2d uv;
  EXPECT_TRUE(mei.project(dir(limit - 1e-6), &uv));
  EXPECT_FALSE(mei.project(dir(limit + 1e-6), &uv));
  // ... and its unprojection limit r^2 = 1 / (xi^2 - 1).
  Eigen::Vector3d b;
  const double r_max = 1.0 / std::sqrt(1.5 * 1.5 - 1.0);
  EXPECT_TRUE(mei.unproject({320 + 400 * r_max * 0.999, 320}, &b));
  EXPECT_FALSE(mei.unproject({320 + 400 * r_max * 1.001, 320}, &b));
  // EUCM with alpha = 0.5, beta = 1 is a unified model with xi = 1: up to 180 deg.
  ExtendedUnified<double>::VecN q;
  q << 300, 300, 320, 320, 0.5, 1.0;
  const ExtendedUnified<double> eucm(q);
  EXPECT_TRUE(eucm.project(dir(M_PI - 1e-3), &uv));
  EXPECT_FALSE(eucm.project(dir(M_PI), &uv));
}

}  // namespace
}  // namespace omnislam
