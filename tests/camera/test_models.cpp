// One typed test over every camera model: round trips over the valid image,
// analytic vs numeric Jacobians, behaviour at and beyond the field of view.
#include <gtest/gtest.h>

#include "common/camera/camera.hpp"
#include "tests/camera/camera_test_util.hpp"

namespace omnislam {
namespace {

using test::angle_between;

template <class M>
class CameraModelTest : public ::testing::Test {
 protected:
  M model = M::make_default();
  Eigen::Vector2i size = test::default_size<M>();
};
TYPED_TEST_SUITE(CameraModelTest, test::AllModels);

// Dense pixel grid: pixel -> bearing -> pixel, and back to the same bearing.
TYPED_TEST(CameraModelTest, UnprojectProjectRoundTripOverImage) {
  const auto& m = this->model;
  int valid = 0, total = 0;
  double worst_px = 0, worst_rad = 0;
  for (double v = -0.5; v <= this->size[1] - 0.5; v += 2.0) {
    for (double u = -0.5; u <= this->size[0] - 0.5; u += 2.0) {
      ++total;
      const Eigen::Vector2d uv(u, v);
      Eigen::Vector3d b;
      if (!m.unproject(uv, &b)) continue;
      ++valid;
      ASSERT_NEAR(b.norm(), 1.0, 1e-12);
      Eigen::Vector2d uv2;
      ASSERT_TRUE(m.project(b, &uv2)) << "pixel " << uv.transpose();
      worst_px = std::max(worst_px, (uv2 - uv).norm());
      Eigen::Vector3d b2;
      ASSERT_TRUE(m.unproject(uv2, &b2));
      worst_rad = std::max(worst_rad, angle_between(b, b2));
    }
  }
  // Every model's default calibration covers most of its image (the
  // equisolid one has a valid circle of radius 2f = 330 px in 640x640).
  EXPECT_GT(valid, total * 0.75) << valid << " of " << total;
  EXPECT_LT(worst_px, 1e-7);
  EXPECT_LT(worst_rad, 1e-9);
}

// Dense bearings: bearing -> pixel -> bearing, within 1e-9 rad, for every
// direction that lands in the image.
TYPED_TEST(CameraModelTest, ProjectUnprojectRoundTripOverSphere) {
  const auto& m = this->model;
  const Camera cam(m, this->size[0], this->size[1]);
  int used = 0;
  double worst = 0;
  for (const Eigen::Vector3d& b : test::sphere_points(20000)) {
    Eigen::Vector2d uv;
    if (!m.project(b, &uv) || !cam.in_image(uv)) continue;
    ++used;
    Eigen::Vector3d b2;
    ASSERT_TRUE(m.unproject(uv, &b2)) << b.transpose();
    worst = std::max(worst, angle_between(b, b2));
    // A scaled point projects to the same pixel.
    Eigen::Vector2d uv3;
    ASSERT_TRUE(m.project(7.5 * b, &uv3));
    EXPECT_LT((uv3 - uv).norm(), 1e-9);
  }
  EXPECT_GT(used, 2000);
  EXPECT_LT(worst, 1e-9);
}

TYPED_TEST(CameraModelTest, AnalyticJacobiansMatchNumeric) {
  using M = TypeParam;
  const auto& m = this->model;
  const Camera cam(m, this->size[0], this->size[1]);
  int checked = 0;
  const auto pts = test::sphere_points(400);
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d p = pts[i] * (0.5 + 0.01 * i);
    Eigen::Vector2d uv;
    typename M::Mat23 Jp;
    typename M::Mat2N Jk;
    if (!m.project(p, &uv, &Jp, &Jk) || !cam.in_image(uv)) continue;
    ++checked;
    const double h = 1e-6 * p.norm();
    for (int c = 0; c < 3; ++c) {
      Eigen::Vector3d dp = Eigen::Vector3d::Zero();
      dp[c] = h;
      Eigen::Vector2d a, b;
      ASSERT_TRUE(m.project(p + dp, &a) && m.project(p - dp, &b));
      const Eigen::Vector2d num = (a - b) / (2 * h);
      EXPECT_LT((num - Jp.col(c)).norm(), 1e-5 * (1.0 + Jp.col(c).norm()))
          << "d/dp" << c << " at " << p.transpose();
    }
    for (int k = 0; k < M::kNumParams; ++k) {
      M mp = m, mm = m;
      const double hk = 1e-6 * std::max(1.0, std::abs(m.params()[k]));
      mp.params()[k] += hk;
      mm.params()[k] -= hk;
      Eigen::Vector2d a, b;
      ASSERT_TRUE(mp.project(p, &a) && mm.project(p, &b));
      const Eigen::Vector2d num = (a - b) / (2 * hk);
      EXPECT_LT((num - Jk.col(k)).norm(), 1e-4 * (1.0 + Jk.col(k).norm()))
          << "d/d" << M::kParamNames[k] << " at " << p.transpose();
    }
    // Unprojection Jacobian (3x2) against differences of unproject.
    Eigen::Vector3d bearing;
    typename M::Mat32 Ju;
    ASSERT_TRUE(m.unproject(uv, &bearing, &Ju));
    // At the rim of the field of view d bearing / d uv blows up (the
    // projection's Jacobian is singular there); differences are meaningless.
    if (Ju.norm() > 0.1) continue;
    for (int c = 0; c < 2; ++c) {
      Eigen::Vector2d du = Eigen::Vector2d::Zero();
      du[c] = 1e-6;
      Eigen::Vector3d a, b;
      // (a sample point may sit on the very edge of the valid area)
      if (!m.unproject(uv + du, &a) || !m.unproject(uv - du, &b)) continue;
      const Eigen::Vector3d num = (a - b) / 2e-6;
      EXPECT_LT((num - Ju.col(c)).norm(), 1e-6 + 1e-4 * Ju.col(c).norm()) << "d/du" << c << " at " << uv.transpose() << " J " << Ju.col(c).transpose();
    }
  }
  EXPECT_GT(checked, 50);
}

// Walk away from the optical axis: projection is valid up to one edge angle
// and invalid beyond; outputs are finite everywhere; the last valid pixel
// still round-trips; the camera's max angle cuts earlier.
TYPED_TEST(CameraModelTest, EdgeOfFieldOfView) {
  const auto& m = this->model;
  for (double phi : {0.0, 0.7, 2.0, 4.0}) {
    auto dir = [&](double t) {
      return Eigen::Vector3d(std::sin(t) * std::cos(phi), std::sin(t) * std::sin(phi), std::cos(t));
    };
    double lo = 0.0, hi = M_PI;  // bisection for the edge
    Eigen::Vector2d uv;
    ASSERT_TRUE(m.project(dir(lo), &uv));
    ASSERT_FALSE(m.project(dir(hi), &uv)) << "the back pole must be invalid";
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (m.project(dir(mid), &uv) ? lo : hi) = mid;
    }
    const double edge = lo;
    // Validity is one interval [0, edge): sample the whole range.
    for (double t = 0; t <= M_PI; t += 0.001) {
      Eigen::Vector2d q(0, 0);
      const bool ok = m.project(dir(t), &q);
      EXPECT_EQ(ok, t <= edge) << "theta " << t << " edge " << edge;
      if (ok) {
        EXPECT_TRUE(q.allFinite());
      }
    }
    // Just inside the edge the inverse still works (unless the pixel is
    // astronomically far, as for a pinhole at 90 degrees).
    const double inside = edge - 1e-3;
    ASSERT_TRUE(m.project(dir(inside), &uv));
    if (uv.norm() < 1e6) {
      Eigen::Vector3d b;
      ASSERT_TRUE(m.unproject(uv, &b)) << "theta " << inside << " uv " << uv.transpose();
      EXPECT_LT(angle_between(b, dir(inside)), 1e-8);
    }
    // Camera-level limit at 60 deg.
    ValidArea area;
    area.max_angle_rad = 60.0 * M_PI / 180.0;
    const Camera cam(m, 100000, 100000, area);  // huge image: only the angle cuts
    Eigen::Vector2d q;
    EXPECT_TRUE(cam.project(dir(0.5 * area.max_angle_rad) + Eigen::Vector3d(0, 0, 0), &q));
    EXPECT_FALSE(cam.project(dir(area.max_angle_rad + 0.01), &q));
  }
  // Degenerate inputs never produce NaN and are rejected.
  Eigen::Vector2d uv;
  EXPECT_FALSE(m.project(Eigen::Vector3d::Zero(), &uv));
  EXPECT_FALSE(m.project(Eigen::Vector3d(0, 0, -1), &uv));
  Eigen::Vector3d b(0, 0, 0);
  for (const Eigen::Vector2d& far : {Eigen::Vector2d(1e7, 3e6), Eigen::Vector2d(-1e9, 0.0)}) {
    if (m.unproject(far, &b)) {
      EXPECT_TRUE(b.allFinite());
    }
  }
}

// Pixels outside the image or the valid circle are rejected by Camera.
TYPED_TEST(CameraModelTest, CameraRejectsPixelsOutsideValidArea) {
  ValidArea area;
  area.circle_cx = this->size[0] / 2.0;
  area.circle_cy = this->size[1] / 2.0;
  area.circle_radius = this->size[1] / 4.0;
  const Camera cam(this->model, this->size[0], this->size[1], area);
  Eigen::Vector3d b;
  EXPECT_TRUE(cam.unproject({area.circle_cx, area.circle_cy}, &b));
  EXPECT_FALSE(cam.unproject({area.circle_cx + area.circle_radius + 1.0, area.circle_cy}, &b));
  EXPECT_FALSE(cam.unproject({-1.0, 5.0}, &b));
  EXPECT_FALSE(cam.unproject({5.0, this->size[1] + 0.0}, &b));
  // A point behind the camera maps through Camera::project to false.
  Eigen::Vector2d uv;
  EXPECT_FALSE(cam.project({0.0, 0.0, -2.0}, &uv));
}

// The run-time type reproduces the concrete model exactly, and the factory
// round-trips name + parameter list (what the DDS layer ships).
TYPED_TEST(CameraModelTest, VariantAndFactoryMatchConcreteModel) {
  using M = TypeParam;
  const CameraModel rt(this->model);
  EXPECT_EQ(rt.name(), M::kName);
  EXPECT_EQ(rt.num_params(), M::kNumParams);
  auto rebuilt = make_camera_model(std::string(rt.name()), rt.params_vector());
  ASSERT_TRUE(rebuilt) << rebuilt.message();
  const Eigen::Vector3d p(0.3, -0.2, 1.0);
  Eigen::Vector2d a, b;
  Eigen::MatrixXd J;
  ASSERT_TRUE(this->model.project(p, &a));
  ASSERT_TRUE(rebuilt->project(p, &b, nullptr, &J));
  EXPECT_EQ(a, b);
  EXPECT_EQ(J.cols(), M::kNumParams);
  std::vector<double> bad = rt.params_vector();
  bad.push_back(1.0);
  EXPECT_FALSE(make_camera_model(std::string(rt.name()), bad));
  bad.pop_back();
  bad[0] = std::nan("");
  EXPECT_FALSE(make_camera_model(std::string(rt.name()), bad));
  // Batch projection equals the single-point path.
  std::vector<Eigen::Vector3d> pts = {p, {0, 0, -1}, {0.1, 0.1, 1}};
  std::vector<Eigen::Vector2d> uvs;
  std::vector<std::uint8_t> valid;
  rt.project(pts, &uvs, &valid);
  EXPECT_EQ(valid[0], 1);
  EXPECT_EQ(valid[1], 0);
  EXPECT_EQ(uvs[0], a);
  EXPECT_TRUE(uvs[1].allFinite());
}

TEST(CameraModelFactory, UnknownNameIsAnError) {
  auto m = make_camera_model("fisheye624", {1, 2, 3});
  ASSERT_FALSE(m);
  EXPECT_NE(m.message().find("unknown camera model 'fisheye624'"), std::string::npos);
  EXPECT_TRUE(make_camera_model("pinhole-radtan", {400, 400, 320, 240, 0, 0, 0, 0}))
      << "k3 is optional";
  EXPECT_FALSE(make_camera_model("eucm", {190, 190, 320, 320, 1.5, 1.0})) << "alpha > 1";
}

}  // namespace
}  // namespace omnislam
