// Pose-only optimisation against ground truth on synthetic rigs.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "fusion/estimation/pose_optimizer.hpp"
#include "synthetic.hpp"

namespace omnislam::estimation {
namespace {

using test::make_frame;
using test::perturb;
using test::random_points;

constexpr double kDeg = M_PI / 180.0;

struct Scene {
  Rig rig;
  RigExtrinsics T_rig_cam;
  Eigen::Isometry3d T_world_rig;
  std::vector<Eigen::Vector3d> points;
};

Scene ladybug_scene(std::mt19937_64& rng, int num_points, double dmin = 2.0, double dmax = 30.0) {
  Scene s;
  s.rig = test::ladybug_rig();
  s.T_rig_cam = test::extrinsics(s.rig);
  s.T_world_rig = test::random_pose(rng, 5.0);
  s.points = random_points(rng, num_points, s.T_world_rig.translation(), dmin, dmax);
  return s;
}

TEST(PoseOptimizer, PerfectDataConvergesFromTenDegreesAndOneMetre) {
  std::mt19937_64 rng(1);
  const Scene s = ladybug_scene(rng, 700);
  const auto frame = make_frame(s.rig, s.T_world_rig, s.points, 0.0, 0.0, rng, 600);
  ASSERT_EQ(frame.observations.size(), 600u);
  PoseOptimizerOptions opt;
  opt.max_iterations = 50;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Isometry3d init = perturb(s.T_world_rig, 10.0 * kDeg, 1.0, rng);
    const auto est = optimize_pose(frame.observations, s.T_rig_cam, init, opt);
    ASSERT_TRUE(est.ok()) << est.message();
    EXPECT_LT(rotation_error_rad(est->T_world_rig, s.T_world_rig), 1e-7);
    EXPECT_LT(translation_error_m(est->T_world_rig, s.T_world_rig), 1e-7);
    EXPECT_EQ(est->num_inliers, 600u);
    EXPECT_LT(est->final_cost, 1e-10);
  }
}

TEST(PoseOptimizer, NoiseAndOutliersMeetTheAccuracyTarget) {
  // 600 features, 1 mrad bearing noise (about 0.17 px at the equisolid's
  // f = 165 px ... 0.4 px at the KB's 380 px), 25 % outliers.
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    std::mt19937_64 rng(seed);
    const Scene s = ladybug_scene(rng, 700);
    const auto frame = make_frame(s.rig, s.T_world_rig, s.points, 1e-3, 0.25, rng, 600);
    const Eigen::Isometry3d init = perturb(s.T_world_rig, 2.0 * kDeg, 0.2, rng);
    PoseOptimizerOptions opt;
    opt.bearing_sigma_rad = 1e-3;
    opt.max_iterations = 50;
    const auto est = optimize_pose(frame.observations, s.T_rig_cam, init, opt);
    ASSERT_TRUE(est.ok()) << est.message();
    EXPECT_LT(rotation_error_rad(est->T_world_rig, s.T_world_rig), 0.05 * kDeg) << "seed " << seed;
    EXPECT_LT(translation_error_m(est->T_world_rig, s.T_world_rig), 0.01) << "seed " << seed;
    // Inlier flags against the truth: every outlier (>= 3 deg off) rejected;
    // at most 1 % of the true inliers (noise tail beyond 5 sigma) lost.
    std::size_t wrong_outlier = 0, lost_inlier = 0, true_inliers = 0;
    for (std::size_t i = 0; i < frame.observations.size(); ++i) {
      if (frame.is_outlier[i]) wrong_outlier += est->inlier[i];
      else {
        ++true_inliers;
        lost_inlier += !est->inlier[i];
      }
    }
    EXPECT_EQ(wrong_outlier, 0u);
    EXPECT_LE(lost_inlier, true_inliers / 100);
  }
}

// NEES: e = Log(T_true^-1 T_est) in the right-perturbation convention, e^T
// Sigma^-1 e ~ chi^2(6); its mean over many seeds must be near 6.
TEST(PoseOptimizer, CovarianceIsConsistentWithTheEmpiricalSpread) {
  const int runs = 150;
  double nees_sum = 0.0;
  Matrix6d emp = Matrix6d::Zero();
  Matrix6d pred = Matrix6d::Zero();
  std::mt19937_64 rng(42);
  const Scene s = ladybug_scene(rng, 400);
  for (int k = 0; k < runs; ++k) {
    const auto frame = make_frame(s.rig, s.T_world_rig, s.points, 2e-3, 0.1, rng, 300);
    PoseOptimizerOptions opt;
    opt.bearing_sigma_rad = 2e-3;
    opt.loss_scale_rad = 5e-3;
    opt.inlier_threshold_rad = 1e-2;
    const auto est = optimize_pose(frame.observations, s.T_rig_cam, perturb(s.T_world_rig, 0.02, 0.05, rng), opt);
    ASSERT_TRUE(est.ok()) << est.message();
    const Vector6d e = minus_right(est->T_world_rig, s.T_world_rig);
    nees_sum += e.dot(est->covariance.inverse() * e);
    emp += e * e.transpose();
    pred += est->covariance;
  }
  const double nees = nees_sum / runs;
  std::printf("pose-only NEES over %d runs: mean %.2f (chi2(6) mean 6); sqrt diag empirical vs predicted:\n", runs, nees);
  for (int i = 0; i < 6; ++i)
    std::printf("  %d  %.3e  %.3e\n", i, std::sqrt(emp(i, i) / runs), std::sqrt(pred(i, i) / runs));
  // Mean of 150 chi2(6) draws: std sqrt(12/150) = 0.28. Band ±1.5 (> 5 sigma)
  // plus the mild bias of Huber weighting.
  EXPECT_GT(nees, 4.5);
  EXPECT_LT(nees, 7.5);
}

struct ModelErrors {
  double rot_deg = 0, trans_m = 0;
};

ModelErrors run_model(const Rig& rig, CentreModel model, double dmin, double dmax, int seeds) {
  ModelErrors sum;
  const RigExtrinsics T_rig_cam = test::extrinsics(rig);
  for (int seed = 1; seed <= seeds; ++seed) {
    std::mt19937_64 rng(100 + seed);
    const Eigen::Isometry3d T_world_rig = test::random_pose(rng, 5.0);
    const auto pts = random_points(rng, 800, T_world_rig.translation(), dmin, dmax);
    const auto frame = make_frame(rig, T_world_rig, pts, 1e-3, 0.2, rng, 600);
    PoseOptimizerOptions opt;
    opt.centre_model = model;
    opt.max_iterations = 50;
    // The single-centre model's own errors are large on a wide rig: give it
    // a wide inlier gate so that it is judged on its bias, not on gating.
    if (model == CentreModel::single_centre) opt.inlier_threshold_rad = 0.05;
    const auto est = optimize_pose(frame.observations, T_rig_cam, T_world_rig, opt);
    if (!est) {
      sum.rot_deg += 180.0;
      sum.trans_m += 100.0;
      continue;
    }
    sum.rot_deg += rotation_error_rad(est->T_world_rig, T_world_rig) / kDeg;
    sum.trans_m += translation_error_m(est->T_world_rig, T_world_rig);
  }
  sum.rot_deg /= seeds;
  sum.trans_m /= seeds;
  return sum;
}

TEST(PoseOptimizer, MultiCentreBeatsSingleCentreOnTheCarRig) {
  const int seeds = 5;
  struct Row {
    const char* rig;
    double dmin, dmax;
    ModelErrors multi, single;
  };
  std::vector<Row> rows;
  for (auto [name, rig, dmin, dmax] : {std::tuple{"ladybug (4 cm)", test::ladybug_rig(), 2.0, 30.0},
                                       std::tuple{"car (3 m)", test::car_rig(), 3.0, 40.0}}) {
    rows.push_back({name, dmin, dmax, run_model(rig, CentreModel::multi_centre, dmin, dmax, seeds),
                    run_model(rig, CentreModel::single_centre, dmin, dmax, seeds)});
  }
  std::printf("\nmean pose error over %d seeds, 600 obs, 1 mrad noise, 20 %% outliers, started at the truth\n",
              seeds);
  std::printf("| rig | points [m] | multi-centre rot [deg] | multi-centre trans [m] | single-centre rot [deg] | "
              "single-centre trans [m] |\n|---|---|---|---|---|---|\n");
  for (const Row& r : rows)
    std::printf("| %s | %.0f-%.0f | %.4f | %.4f | %.4f | %.4f |\n", r.rig, r.dmin, r.dmax, r.multi.rot_deg,
                r.multi.trans_m, r.single.rot_deg, r.single.trans_m);
  const Row& lady = rows[0];
  const Row& car = rows[1];
  EXPECT_LT(lady.multi.rot_deg, 0.05);
  EXPECT_LT(lady.multi.trans_m, 0.01);
  EXPECT_LT(car.multi.rot_deg, 0.05);
  EXPECT_LT(car.multi.trans_m, 0.01);
  // On the car the single centre is wrong by metres of lever arm.
  EXPECT_GT(car.single.trans_m, 10.0 * car.multi.trans_m);
  // On the ladybug the lever arm is 4 cm: the single centre is off by about
  // that much, far less than on the car.
  EXPECT_LT(lady.single.trans_m, 0.1);
  EXPECT_LT(lady.single.trans_m, car.single.trans_m);
}

TEST(PoseOptimizer, ChordResidualAndCauchyAlsoConverge) {
  std::mt19937_64 rng(5);
  const Scene s = ladybug_scene(rng, 500);
  const auto frame = make_frame(s.rig, s.T_world_rig, s.points, 1e-3, 0.2, rng, 400);
  for (bool tangent : {true, false})
    for (LossType loss : {LossType::huber, LossType::cauchy}) {
      PoseOptimizerOptions opt;
      opt.tangent_residual = tangent;
      opt.analytic_jacobian = false;  // the autodiff path (the default is analytic)
      opt.loss = loss;
      const auto est = optimize_pose(frame.observations, s.T_rig_cam, perturb(s.T_world_rig, 3 * kDeg, 0.3, rng), opt);
      ASSERT_TRUE(est.ok()) << est.message();
      EXPECT_LT(rotation_error_rad(est->T_world_rig, s.T_world_rig), 0.05 * kDeg) << tangent << to_string(loss);
      EXPECT_LT(translation_error_m(est->T_world_rig, s.T_world_rig), 0.01) << tangent << to_string(loss);
    }
}

TEST(PoseOptimizer, OptionsNameTheBadKey) {
  PoseOptimizerOptions o;
  EXPECT_TRUE(o.validate().ok());
  o.bearing_sigma_rad = 0.0;
  EXPECT_NE(o.validate().message().find("pose_optimizer.bearing_sigma_rad"), std::string::npos);
  o = {};
  o.loss_scale_rad = std::nan("");
  EXPECT_NE(o.validate().message().find("loss_scale_rad"), std::string::npos);
  o = {};
  o.inlier_threshold_rad = 4.0;
  EXPECT_NE(o.validate().message().find("inlier_threshold_rad"), std::string::npos);
  o = {};
  o.min_inliers = 2;
  EXPECT_NE(o.validate().message().find("min_inliers"), std::string::npos);
  o = {};
  o.max_iterations = 0;
  EXPECT_NE(o.validate().message().find("max_iterations"), std::string::npos);
  EXPECT_TRUE(parse_centre_model("single_centre").ok());
  EXPECT_NE(parse_loss_type("tukey").message().find("tukey"), std::string::npos);
}

TEST(PoseOptimizer, BadObservationsAreRejectedByName) {
  std::mt19937_64 rng(2);
  const Scene s = ladybug_scene(rng, 100);
  auto frame = make_frame(s.rig, s.T_world_rig, s.points, 0.0, 0.0, rng, 50);
  auto obs = frame.observations;
  obs[7].camera_index = 9;
  auto r = optimize_pose(obs, s.T_rig_cam, s.T_world_rig);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("observations[7].camera_index"), std::string::npos) << r.message();
  obs = frame.observations;
  obs[3].bearing_cam.x() = std::nan("");
  r = optimize_pose(obs, s.T_rig_cam, s.T_world_rig);
  EXPECT_NE(r.message().find("observations[3].bearing_cam"), std::string::npos) << r.message();
  obs = frame.observations;
  obs[4].weight = 0.0;
  r = optimize_pose(obs, s.T_rig_cam, s.T_world_rig);
  EXPECT_NE(r.message().find("observations[4].weight"), std::string::npos) << r.message();
  obs.resize(4);
  r = optimize_pose(obs, s.T_rig_cam, s.T_world_rig);
  EXPECT_FALSE(r.ok());
}

}  // namespace
}  // namespace omnislam::estimation
