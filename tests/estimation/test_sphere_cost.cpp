// The sphere reprojection functors: residual values against independent
// formulas, autodiff Jacobians against numeric differentiation on the
// manifold, and the tangent conversion used for the covariance.
#include <gtest/gtest.h>

#include <random>

#include "fusion/estimation/sphere_cost.hpp"
#include "synthetic.hpp"

namespace omnislam::estimation {
namespace {

using test::random_pose;
using test::random_unit;

// Independent residual (plain Eigen, from T_world_rig directly).
Eigen::VectorXd reference_residual(bool multi, int kind, const Eigen::Isometry3d& T_world_rig,
                                   const Eigen::Isometry3d& T_rig_cam, const Eigen::Vector3d& b_cam,
                                   const Eigen::Vector3d& X, double sigma, double radius) {
  Eigen::Vector3d b, p;
  if (multi) {
    b = b_cam;
    p = (T_world_rig * T_rig_cam).inverse() * X;
  } else {
    b = T_rig_cam.linear() * b_cam;
    p = T_world_rig.inverse() * X;
  }
  const Eigen::Vector3d u = p.normalized();
  if (kind == 3) return radius * (b - u) / sigma;
  // 2 sin(theta/2) (the chord length) along the tangent direction of u at b.
  const double theta = angle_between(b, u);
  const Eigen::Matrix<double, 3, 2> E = tangent_basis(b);
  Eigen::Vector2d dir = E.transpose() * u;
  if (dir.norm() > 0) dir.normalize();
  return 2.0 * std::sin(theta / 2.0) * dir / sigma;
}

ceres::CostFunction* make(bool multi, int kind, bool analytic, const Eigen::Vector3d& b, const Eigen::Isometry3d& T_rig_cam,
                          const Eigen::Vector3d& X, double sigma, double radius) {
  if (multi) {
    if (kind == 2 && analytic) return MultiCentreTangentCost::Create(b, T_rig_cam, X, sigma);
    if (kind == 2) return MultiCentreSphereCost<2>::Create(b, T_rig_cam, X, sigma);
    return MultiCentreSphereCost<3>::Create(b, T_rig_cam, X, sigma);
  }
  if (kind == 2) return SingleCentreSphereCost<2>::Create(b, T_rig_cam, X, sigma, radius);
  return SingleCentreSphereCost<3>::Create(b, T_rig_cam, X, sigma, radius);
}

struct Case {
  bool multi;
  int kind;
  bool analytic = false;
};

class SphereCost : public ::testing::TestWithParam<Case> {};

TEST_P(SphereCost, ResidualMatchesIndependentFormula) {
  const Case k = GetParam();
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Isometry3d T_world_rig = random_pose(rng, 5.0);
    const Eigen::Isometry3d T_rig_cam = random_pose(rng, 0.5);
    const Eigen::Vector3d X = T_world_rig * Eigen::Vector3d(random_unit(rng) * 8.0);
    // Observed bearing: anywhere on the sphere (fisheye: beyond 90 degrees too),
    // within 60 degrees of the truth so the tangent form is far from its pole.
    const Eigen::Vector3d truth = ((T_world_rig * T_rig_cam).inverse() * X).normalized();
    const Eigen::Vector3d b_cam = test::add_bearing_noise(truth, 0.3, rng);
    const double sigma = 2e-3, radius = 1.7;
    std::unique_ptr<ceres::CostFunction> cost(make(k.multi, k.kind, k.analytic, b_cam, T_rig_cam, X, sigma, radius));
    double block[7];
    pose_to_block(T_world_rig, block);
    const double* params[1] = {block};
    Eigen::VectorXd r(k.kind);
    ASSERT_TRUE(cost->Evaluate(params, r.data(), nullptr));
    const Eigen::VectorXd ref = reference_residual(k.multi, k.kind, T_world_rig, T_rig_cam, b_cam, X, sigma,
                                                   k.multi ? 1.0 : radius);
    EXPECT_LT((r - ref).norm(), 1e-9 * std::max(1.0, ref.norm())) << r.transpose() << " vs " << ref.transpose();
  }
}

TEST_P(SphereCost, JacobianMatchesNumericOnTheManifold) {
  const Case k = GetParam();
  std::mt19937_64 rng(11);
  PoseManifold manifold;
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Isometry3d T_world_rig = random_pose(rng, 5.0);
    const Eigen::Isometry3d T_rig_cam = random_pose(rng, 2.0);
    const Eigen::Vector3d X = T_world_rig * Eigen::Vector3d(random_unit(rng) * 6.0);
    const Eigen::Vector3d truth = ((T_world_rig * T_rig_cam).inverse() * X).normalized();
    const Eigen::Vector3d b_cam = test::add_bearing_noise(truth, 0.05, rng);
    std::unique_ptr<ceres::CostFunction> cost(make(k.multi, k.kind, k.analytic, b_cam, T_rig_cam, X, 1.0, 1.0));
    double block[7];
    pose_to_block(T_world_rig, block);
    const double* params[1] = {block};
    Eigen::VectorXd r(k.kind);
    Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor> J(k.kind, 7);
    double* jac[1] = {J.data()};
    ASSERT_TRUE(cost->Evaluate(params, r.data(), jac));
    Eigen::Matrix<double, 7, 6, Eigen::RowMajor> J_plus;
    manifold.PlusJacobian(block, J_plus.data());
    const Eigen::MatrixXd J_tangent = J * J_plus;

    // Numeric: central differences of the independent residual along the
    // manifold's Plus (the same tangent Ceres uses).
    const double h = 1e-6;
    Eigen::MatrixXd J_num(k.kind, 6);
    for (int j = 0; j < 6; ++j) {
      double d[6] = {0, 0, 0, 0, 0, 0};
      double xp[7], xm[7];
      d[j] = h;
      manifold.Plus(block, d, xp);
      d[j] = -h;
      manifold.Plus(block, d, xm);
      const Eigen::VectorXd rp = reference_residual(k.multi, k.kind, block_to_pose(xp), T_rig_cam, b_cam, X, 1.0, 1.0);
      const Eigen::VectorXd rm = reference_residual(k.multi, k.kind, block_to_pose(xm), T_rig_cam, b_cam, X, 1.0, 1.0);
      J_num.col(j) = (rp - rm) / (2.0 * h);
    }
    EXPECT_LT((J_tangent - J_num).norm(), 1e-6 * std::max(1.0, J_num.norm()))
        << "autodiff\n" << J_tangent << "\nnumeric\n" << J_num;
  }
}

INSTANTIATE_TEST_SUITE_P(Models, SphereCost,
                         ::testing::Values(Case{true, 2}, Case{true, 3}, Case{false, 2}, Case{false, 3},
                                           Case{true, 2, true}),
                         [](const auto& info) {
                           return std::string(info.param.multi ? "MultiCentre" : "SingleCentre") +
                                  (info.param.kind == 2 ? "Tangent" : "Chord") +
                                  (info.param.analytic ? "Analytic" : "");
                         });

TEST(SphereCost, PointJacobianMatchesNumeric) {
  std::mt19937_64 rng(3);
  const Eigen::Isometry3d T_world_rig = random_pose(rng, 3.0);
  const Eigen::Isometry3d T_rig_cam = random_pose(rng, 1.0);
  Eigen::Vector3d X = T_world_rig * Eigen::Vector3d(4.0, 1.0, -2.0);
  const Eigen::Vector3d b_cam =
      test::add_bearing_noise(((T_world_rig * T_rig_cam).inverse() * X).normalized(), 0.02, rng);
  std::unique_ptr<ceres::CostFunction> cost(MultiCentreSphereCost<2>::CreateWithPoint(b_cam, T_rig_cam, 1.0));
  double block[7];
  pose_to_block(T_world_rig, block);
  const double* params[2] = {block, X.data()};
  Eigen::Vector2d r;
  Eigen::Matrix<double, 2, 7, Eigen::RowMajor> Jp;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> Jx;
  double* jac[2] = {Jp.data(), Jx.data()};
  ASSERT_TRUE(cost->Evaluate(params, r.data(), jac));
  Eigen::Matrix<double, 2, 3> num;
  for (int j = 0; j < 3; ++j) {
    Eigen::Vector3d Xp = X, Xm = X;
    Xp[j] += 1e-6;
    Xm[j] -= 1e-6;
    num.col(j) = (reference_residual(true, 2, T_world_rig, T_rig_cam, b_cam, Xp, 1.0, 1.0) -
                  reference_residual(true, 2, T_world_rig, T_rig_cam, b_cam, Xm, 1.0, 1.0)) / 2e-6;
  }
  EXPECT_LT((Jx - num).norm(), 1e-6 * std::max(1.0, num.norm()));
}

// The analytic pose + point cost of the bundle adjustment against Ceres'
// autodiff of the same residual (an independent evaluation): residuals and
// both Jacobians (ambient) agree, at random poses, rigs and points.
TEST(SphereCost, AnalyticPointCostMatchesAutodiff) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Isometry3d T_world_rig = random_pose(rng, 5.0);
    const Eigen::Isometry3d T_rig_cam = random_pose(rng, 1.0);
    std::uniform_real_distribution<double> u(-8.0, 8.0);
    Eigen::Vector3d X = T_world_rig * T_rig_cam * Eigen::Vector3d(u(rng), u(rng), 10.0 + u(rng));
    const Eigen::Vector3d b_cam =
        test::add_bearing_noise(((T_world_rig * T_rig_cam).inverse() * X).normalized(), 0.05, rng);
    std::unique_ptr<ceres::CostFunction> autodiff(MultiCentreSphereCost<2>::CreateWithPoint(b_cam, T_rig_cam, 0.002));
    std::unique_ptr<ceres::CostFunction> analytic(MultiCentreTangentPointCost::Create(b_cam, T_rig_cam, 0.002));
    double block[7];
    pose_to_block(T_world_rig, block);
    const double* params[2] = {block, X.data()};
    Eigen::Vector2d ra, rb;
    Eigen::Matrix<double, 2, 7, Eigen::RowMajor> Jpa, Jpb;
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> Jxa, Jxb;
    double* ja[2] = {Jpa.data(), Jxa.data()};
    double* jb[2] = {Jpb.data(), Jxb.data()};
    ASSERT_TRUE(autodiff->Evaluate(params, ra.data(), ja));
    ASSERT_TRUE(analytic->Evaluate(params, rb.data(), jb));
    EXPECT_LT((ra - rb).norm(), 1e-9 * std::max(1.0, ra.norm())) << trial;
    // Ceres uses the ambient Jacobian only through the manifold's PlusJacobian.
    PoseManifold manifold;
    Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
    ASSERT_TRUE(manifold.PlusJacobian(block, P.data()));
    EXPECT_LT((Jpa * P - Jpb * P).norm(), 1e-7 * std::max(1.0, (Jpa * P).norm())) << trial;
    EXPECT_LT((Jxa - Jxb).norm(), 1e-7 * std::max(1.0, Jxa.norm())) << trial;
    double* only_point[2] = {nullptr, Jxb.data()};
    ASSERT_TRUE(analytic->Evaluate(params, rb.data(), only_point));
    EXPECT_LT((Jxa - Jxb).norm(), 1e-7 * std::max(1.0, Jxa.norm())) << trial;
  }
}

TEST(SphereCost, RangePriorIsDistanceFromTheCameraCentre) {
  std::mt19937_64 rng(5);
  const Eigen::Isometry3d T_world_rig = random_pose(rng, 3.0);
  const Eigen::Isometry3d T_rig_cam = random_pose(rng, 1.0);
  Eigen::Vector3d X(3.0, -2.0, 7.0);
  const double truth = (X - (T_world_rig * T_rig_cam).translation()).norm();
  std::unique_ptr<ceres::CostFunction> cost(RangePriorCost::Create(T_rig_cam, truth + 0.1, 0.05));
  double block[7];
  pose_to_block(T_world_rig, block);
  const double* params[2] = {block, X.data()};
  double r = 0.0;
  ASSERT_TRUE(cost->Evaluate(params, &r, nullptr));
  EXPECT_NEAR(r, -0.1 / 0.05, 1e-9);
}

TEST(SphereCost, TangentNormIsTheChordLength) {
  const Eigen::Vector3d b = Eigen::Vector3d(0.3, -0.2, -0.9).normalized();  // > 90 deg off the axis
  const Eigen::Matrix<double, 3, 2> E = tangent_basis(b);
  EXPECT_NEAR(E.col(0).cross(E.col(1)).dot(b), 1.0, 1e-12);
  for (double theta : {1e-4, 0.01, 0.5, 1.5, 3.0}) {
    const Eigen::Vector3d u = (std::cos(theta) * b + std::sin(theta) * E.col(0)).normalized();
    double r[2];
    SphereResidual<2>::eval<double>(b, E, 1.0, 1.0, u, r);
    EXPECT_NEAR(std::hypot(r[0], r[1]), 2.0 * std::sin(theta / 2.0), 1e-12);
  }
}

// The covariance conversion: Plus(block(T), B delta) equals block(T Exp(delta))
// to first order in delta.
TEST(SphereCost, TangentFromRightDeltaMatchesComposition) {
  std::mt19937_64 rng(9);
  PoseManifold manifold;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Isometry3d T = random_pose(rng, 10.0);
    double block[7];
    pose_to_block(T, block);
    const Matrix6d B = tangent_from_right_delta(T);
    for (double eps : {1e-4, 1e-5}) {
      Vector6d delta;
      delta << random_unit(rng), random_unit(rng);
      delta *= eps;
      const Vector6d tangent = B * delta;
      double moved[7];
      manifold.Plus(block, tangent.data(), moved);
      const Eigen::Isometry3d T_expected = plus_right(T, delta);
      const Vector6d err = minus_right(block_to_pose(moved), T_expected);
      EXPECT_LT(err.norm(), 50.0 * eps * eps * std::max(1.0, T.translation().norm())) << eps;
    }
  }
}

TEST(Se3, ExpLogRoundTrip) {
  std::mt19937_64 rng(13);
  for (int i = 0; i < 50; ++i) {
    Vector6d d;
    d << 3.0 * random_unit(rng), 2.5 * random_unit(rng);
    const Vector6d back = se3_log(se3_exp(d));
    EXPECT_LT((back - d).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace omnislam::estimation
