// Triangulation on bearings against the true points.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Eigenvalues>

#include "fusion/estimation/triangulation.hpp"
#include "synthetic.hpp"

namespace omnislam::estimation {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Views of X from cameras spread along a baseline, bearings with noise.
std::vector<TriangulationView> views_of(const Eigen::Vector3d& X, int n, double baseline, double sigma,
                                        std::mt19937_64& rng) {
  std::vector<TriangulationView> v;
  for (int i = 0; i < n; ++i) {
    TriangulationView view;
    view.T_world_cam = test::random_pose(rng, 0.0);
    view.T_world_cam.translation() = Eigen::Vector3d(baseline * i / std::max(1, n - 1), 0.1 * i, 0.0);
    view.bearing_cam =
        test::add_bearing_noise((view.T_world_cam.inverse() * X).normalized(), sigma, rng);
    v.push_back(view);
  }
  return v;
}

TEST(Triangulation, NoiseFreeRecoversThePoint) {
  std::mt19937_64 rng(1);
  for (int t = 0; t < 100; ++t) {
    const Eigen::Vector3d X = Eigen::Vector3d(0.5, 0.0, 0.0) + test::random_unit(rng) * 8.0;
    const auto views = views_of(X, 2 + t % 4, 1.0, 0.0, rng);
    EXPECT_LT((triangulate_midpoint(views) - X).norm(), 1e-9);
    TriangulationOptions opt;
    opt.min_parallax_rad = 1e-3;  // some random points lie almost on the baseline
    const TriangulatedPoint p = triangulate(views, opt);
    ASSERT_TRUE(p.ok()) << p.reason;
    EXPECT_LT((p.p_world - X).norm(), 1e-9);
    EXPECT_LT(p.max_error_rad, 1e-9);
  }
}

TEST(Triangulation, NoisyErrorIsConsistentWithItsCovariance) {
  std::mt19937_64 rng(2);
  double nees = 0.0;
  const int runs = 300;
  TriangulationOptions opt;
  opt.bearing_sigma_rad = 1e-3;
  for (int t = 0; t < runs; ++t) {
    const Eigen::Vector3d X(2.0, 1.0, 6.0);
    const auto views = views_of(X, 4, 2.0, 1e-3, rng);
    const TriangulatedPoint p = triangulate(views, opt);
    ASSERT_TRUE(p.ok()) << p.reason;
    const Eigen::Vector3d e = p.p_world - X;
    nees += e.dot(p.covariance.inverse() * e);
  }
  nees /= runs;
  // chi2(3): mean 3, std of the mean sqrt(6/300) = 0.14.
  EXPECT_GT(nees, 2.3);
  EXPECT_LT(nees, 3.8);
}

TEST(Triangulation, FailuresCarryAReason) {
  std::mt19937_64 rng(3);
  const Eigen::Vector3d X(0.0, 0.0, 50.0);
  // 1 cm baseline at 50 m: 0.01 deg parallax.
  auto v = views_of(X, 2, 0.01, 0.0, rng);
  TriangulatedPoint p = triangulate(v);
  EXPECT_EQ(p.failure, TriangulationFailure::low_parallax);
  EXPECT_NE(p.reason.find("parallax"), std::string::npos);
  // One view, no range.
  v.resize(1);
  EXPECT_EQ(triangulate(v).failure, TriangulationFailure::too_few_views);
  // Behind: the second ray points away from the point the first implies.
  v = views_of(Eigen::Vector3d(1.0, 2.0, 5.0), 2, 1.0, 0.0, rng);
  v[1].bearing_cam = -v[1].bearing_cam;
  p = triangulate(v);
  EXPECT_FALSE(p.ok());
  // A wrong ray: large error.
  v = views_of(Eigen::Vector3d(1.0, 2.0, 5.0), 3, 1.0, 0.0, rng);
  v[2].bearing_cam = test::add_bearing_noise(v[2].bearing_cam, 0.05, rng);
  p = triangulate(v);
  EXPECT_EQ(p.failure, TriangulationFailure::large_error) << to_string(p.failure) << " " << p.reason;
  // Invalid input.
  v[0].bearing_cam.x() = std::nan("");
  EXPECT_EQ(triangulate(v).failure, TriangulationFailure::invalid_input);
  v = views_of(Eigen::Vector3d(1.0, 2.0, 5.0), 2, 1.0, 0.0, rng);
  v[0].range_m = 3.0;
  v[0].range_sigma_m = 0.0;
  EXPECT_EQ(triangulate(v).failure, TriangulationFailure::invalid_input);
  TriangulationOptions bad;
  bad.min_parallax_rad = -1.0;
  EXPECT_NE(bad.validate().message().find("triangulation.min_parallax_rad"), std::string::npos);
}

TEST(Triangulation, RangePriorFixesDepthWithoutParallax) {
  std::mt19937_64 rng(4);
  const Eigen::Vector3d X(3.0, -1.0, 20.0);
  auto v = views_of(X, 2, 0.01, 1e-3, rng);  // no parallax
  const double truth = (X - v[0].T_world_cam.translation()).norm();
  v[0].range_m = truth;
  v[0].range_sigma_m = 0.05;
  TriangulatedPoint p = triangulate(v);
  ASSERT_TRUE(p.ok()) << p.reason;
  // Depth from the range (5 cm), lateral from the bearing (1 mrad * 20 m).
  EXPECT_LT((p.p_world - X).norm(), 0.2);
  EXPECT_NEAR(std::sqrt(p.covariance.eigenvalues().real().maxCoeff()), 0.05, 0.02);
  // One view with a range: c + r d.
  v.resize(1);
  v[0].bearing_cam = (v[0].T_world_cam.inverse() * X).normalized();
  p = triangulate(v);
  ASSERT_TRUE(p.ok()) << p.reason;
  EXPECT_LT((p.p_world - X).norm(), 1e-6);
}

}  // namespace
}  // namespace omnislam::estimation
