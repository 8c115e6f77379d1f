// P3P on bearings against the closed-form truth, RANSAC on rigs.
#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include "fusion/estimation/p3p.hpp"
#include "fusion/estimation/pose_optimizer.hpp"
#include "fusion/estimation/ransac_pose.hpp"
#include "synthetic.hpp"

namespace omnislam::estimation {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(Polynomial, RootsOfAKnownQuartic) {
  // (x - 1)(x - 2)(x + 3)(x - 4) = x^4 - 4x^3 - 7x^2 + 34x - 24
  auto r = real_polynomial_roots({-24.0, 34.0, -7.0, -4.0, 1.0});
  std::sort(r.begin(), r.end());
  ASSERT_EQ(r.size(), 4u);
  EXPECT_NEAR(r[0], -3.0, 1e-12);
  EXPECT_NEAR(r[1], 1.0, 1e-12);
  EXPECT_NEAR(r[2], 2.0, 1e-12);
  EXPECT_NEAR(r[3], 4.0, 1e-12);
  // x^4 + 1 has no real root; (x^2 + 1)(x - 0.5) degree 3.
  EXPECT_TRUE(real_polynomial_roots({1.0, 0.0, 0.0, 0.0, 1.0}).empty());
  r = real_polynomial_roots({-0.5, 1.0, -0.5, 1.0, 0.0});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_NEAR(r[0], 0.5, 1e-12);
}

// Noise-free: the true pose is among the candidates, for bearings in a
// pinhole-like cone and for fisheye bearings beyond 90 degrees off the axis
// (z < 0: never a division by z).
void check_p3p(double max_off_axis_rad, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  int found = 0, trials = 200;
  for (int t = 0; t < trials; ++t) {
    const Eigen::Isometry3d T_cam_world = test::random_pose(rng, 10.0);
    std::array<Eigen::Vector3d, 3> f, X;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d d;
      do d = test::random_unit(rng);
      while (angle_between(d, Eigen::Vector3d::UnitZ()) > max_off_axis_rad);
      f[k] = d;
      const double s = std::uniform_real_distribution<double>(1.0, 20.0)(rng);
      X[k] = T_cam_world.inverse() * Eigen::Vector3d(s * d);
    }
    const auto sols = solve_p3p(f, X);
    EXPECT_LE(sols.size(), 4u);
    double best = 1e9;
    for (const auto& T : sols)
      best = std::min(best, rotation_error_rad(T, T_cam_world) + translation_error_m(T, T_cam_world));
    // Every candidate reproduces the three bearings.
    for (const auto& T : sols)
      for (int k = 0; k < 3; ++k) EXPECT_LT(angle_between(T * X[k], f[k]), 1e-6);
    if (best < 1e-6) ++found;
  }
  // Near-degenerate random triples can lose precision; the truth must be
  // recovered in (almost) every trial.
  EXPECT_GE(found, trials - 2) << "max off-axis " << max_off_axis_rad / kDeg << " deg";
}

TEST(P3P, RecoversTheTruthInANarrowCone) { check_p3p(40.0 * kDeg, 1); }
TEST(P3P, RecoversTheTruthForFisheyeBearingsBeyondNinetyDegrees) { check_p3p(120.0 * kDeg, 2); }
TEST(P3P, RecoversTheTruthOnTheWholeSphere) { check_p3p(M_PI, 3); }

TEST(P3P, DegenerateInputGivesNoCandidate) {
  const std::array<Eigen::Vector3d, 3> f = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                            Eigen::Vector3d::UnitY()};
  const std::array<Eigen::Vector3d, 3> same = {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 2, 3),
                                               Eigen::Vector3d(0, 0, 1)};
  EXPECT_TRUE(solve_p3p(f, same).empty());
}

struct RansacCase {
  const char* name;
  Rig rig;
  double dmin, dmax;
};

TEST(RansacPose, FindsThePoseFromAPoorPredictionWithThirtyPercentOutliers) {
  for (const RansacCase& c : {RansacCase{"ladybug", test::ladybug_rig(), 2.0, 30.0},
                              RansacCase{"car", test::car_rig(), 3.0, 40.0}}) {
    const RigExtrinsics T_rig_cam = test::extrinsics(c.rig);
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      std::mt19937_64 rng(seed);
      const Eigen::Isometry3d T_world_rig = test::random_pose(rng, 5.0);
      const auto pts = test::random_points(rng, 600, T_world_rig.translation(), c.dmin, c.dmax);
      const auto frame = test::make_frame(c.rig, T_world_rig, pts, 1e-3, 0.3, rng, 400);
      // The prior is far off (40 deg, 3 m): it must lose.
      const Eigen::Isometry3d prior = test::perturb(T_world_rig, 40.0 * kDeg, 3.0, rng);
      RansacPoseOptions ro;
      ro.seed = seed;
      const auto rs = ransac_rig_pose(frame.observations, T_rig_cam, ro, prior);
      ASSERT_TRUE(rs.ok()) << c.name << ": " << rs.message();
      EXPECT_FALSE(rs->prior_won);
      EXPECT_LT(rotation_error_rad(rs->T_world_rig, T_world_rig), 1.0 * kDeg) << c.name << " seed " << seed;
      EXPECT_LT(translation_error_m(rs->T_world_rig, T_world_rig), 0.3) << c.name << " seed " << seed;
      std::size_t true_inliers = 0;
      for (auto o : frame.is_outlier) true_inliers += !o;
      EXPECT_GT(rs->num_inliers, true_inliers * 8 / 10) << c.name;
      // Then the pose-only refinement meets the accuracy target.
      const auto est = optimize_pose(frame.observations, T_rig_cam, rs->T_world_rig);
      ASSERT_TRUE(est.ok()) << est.message();
      EXPECT_LT(rotation_error_rad(est->T_world_rig, T_world_rig), 0.05 * kDeg) << c.name << " seed " << seed;
      EXPECT_LT(translation_error_m(est->T_world_rig, T_world_rig), 0.01) << c.name << " seed " << seed;
    }
  }
}

TEST(RansacPose, AGoodPriorWinsAndBadInputIsNamed) {
  const Rig rig = test::ladybug_rig();
  const RigExtrinsics T_rig_cam = test::extrinsics(rig);
  std::mt19937_64 rng(3);
  const Eigen::Isometry3d T = test::random_pose(rng, 2.0);
  const auto frame = test::make_frame(rig, T, test::random_points(rng, 300, T.translation(), 2, 20), 0.0, 0.2, rng);
  RansacPoseOptions ro;
  ro.min_iterations = 0;
  const auto rs = ransac_rig_pose(frame.observations, T_rig_cam, ro, T);
  ASSERT_TRUE(rs.ok());
  EXPECT_TRUE(rs->prior_won);
  // An exact prior with ~80 % support: the adaptive bound
  // log(1 - confidence) / log(1 - w^3) ends the search after ~10 samples.
  const double w = static_cast<double>(rs->num_inliers) / frame.observations.size();
  EXPECT_LE(rs->iterations, static_cast<int>(std::ceil(std::log(1 - ro.confidence) / std::log(1 - w * w * w))));
  ro.confidence = 1.0;
  EXPECT_NE(ransac_rig_pose(frame.observations, T_rig_cam, ro).message().find("ransac_pose.confidence"),
            std::string::npos);
  std::vector<BearingObservation> few(frame.observations.begin(), frame.observations.begin() + 3);
  EXPECT_FALSE(ransac_rig_pose(few, T_rig_cam).ok());
}

}  // namespace
}  // namespace omnislam::estimation
