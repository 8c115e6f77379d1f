// Alignment: our Umeyama against Eigen::umeyama, recovery of a known Sim(3),
// degenerate input.
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "common/eval/align.hpp"
#include "common/eval/evaluate.hpp"
#include "test_helpers.hpp"

namespace omnislam::eval {
namespace {

Eigen::Matrix3Xd to_matrix(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Matrix3Xd m(3, static_cast<long>(points.size()));
  for (std::size_t k = 0; k < points.size(); ++k) m.col(static_cast<long>(k)) = points[k];
  return m;
}

TEST(Align, MatchesEigenUmeyamaOnNoisyPoints) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::Vector3d> src, dst;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  for (int k = 0; k < 200; ++k) {
    src.emplace_back(5 * g(rng), 3 * g(rng), g(rng));
    dst.push_back(1.7 * R * src.back() + Eigen::Vector3d(1, -2, 4) + 0.2 * Eigen::Vector3d(g(rng), g(rng), g(rng)));
  }
  for (bool with_scale : {false, true}) {
    auto ours = umeyama(src, dst, with_scale);
    ASSERT_TRUE(ours.ok()) << ours.message();
    const Eigen::Matrix4d eigen = Eigen::umeyama(to_matrix(src), to_matrix(dst), with_scale);
    EXPECT_TRUE(ours->matrix().isApprox(eigen, 1e-10)) << "with_scale " << with_scale << "\n"
                                                       << ours->matrix() << "\nvs\n" << eigen;
  }
}

TEST(Align, RecoversKnownSim3ToZeroError) {
  const Trajectory ref = test::synthetic_trajectory(300);
  // est = S⁻¹ · ref: the estimate lives in a scaled, rotated, shifted world.
  const double scale = 0.37;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(2.1, Eigen::Vector3d(-1, 0.5, 2).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(10, -4, 2.5);
  Trajectory est = ref;
  est.source = "transformed";
  for (auto& pose : est.poses) {
    pose.T_world_body.translation() = R * pose.T_world_body.translation() * scale + t;
    pose.T_world_body.linear() = R * pose.T_world_body.linear();
  }
  EvaluationConfig config;
  config.align = AlignMode::sim3;
  auto ape = evaluate(ref, est, config);
  ASSERT_TRUE(ape.ok()) << ape.message();
  EXPECT_EQ(ape->association.size(), 300u);
  EXPECT_NEAR(ape->alignment.scale, 1.0 / scale, 1e-9);
  EXPECT_TRUE(ape->alignment.R_ref_est.isApprox(R.transpose(), 1e-9));
  EXPECT_LT(ape->stats.max, 1e-9);
  config.relation = PoseRelation::rotation_deg;
  auto ape_rot = evaluate(ref, est, config);
  ASSERT_TRUE(ape_rot.ok());
  EXPECT_LT(ape_rot->stats.max, 1e-6);
  // SE(3) cannot undo the scale: clearly non-zero error, scale stays 1.
  config.relation = PoseRelation::translation;
  config.align = AlignMode::se3;
  auto se3 = evaluate(ref, est, config);
  ASSERT_TRUE(se3.ok());
  EXPECT_EQ(se3->alignment.scale, 1.0);
  EXPECT_GT(se3->stats.rmse, 0.1);
  // Aligning on the first 50 poses only gives the same exact transform.
  config.align = AlignMode::sim3;
  config.n_to_align = 50;
  auto first = evaluate(ref, est, config);
  ASSERT_TRUE(first.ok());
  EXPECT_NEAR(first->alignment.scale, 1.0 / scale, 1e-9);
  EXPECT_LT(first->stats.max, 1e-9);
}

TEST(Align, RejectsDegenerateAndShortInput) {
  std::vector<Eigen::Vector3d> line, points2;
  for (int k = 0; k < 10; ++k) line.emplace_back(k, 2.0 * k, -k);
  auto degenerate = umeyama(line, line, true);
  ASSERT_FALSE(degenerate.ok());
  EXPECT_TRUE(test::contains(degenerate.message(), "degenerate"));
  points2 = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)};
  EXPECT_FALSE(umeyama(points2, points2, false).ok());
  std::vector<Eigen::Vector3d> three = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0)};
  EXPECT_FALSE(align_positions(three, three, AlignMode::se3, 5).ok());  // more than matched
  EXPECT_FALSE(align_positions(three, three, AlignMode::se3, 0).ok());
}

TEST(Align, MirroredPointsStillGiveARotation) {
  std::vector<Eigen::Vector3d> src, dst;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 50; ++k) {
    src.emplace_back(u(rng), u(rng), u(rng));
    dst.emplace_back(src.back().x(), src.back().y(), -src.back().z());  // reflection
  }
  auto result = umeyama(src, dst, false);
  ASSERT_TRUE(result.ok());
  EXPECT_NEAR(result->R_ref_est.determinant(), 1.0, 1e-12);
}

// Origin alignment puts the first estimated pose on the first reference
// pose: an estimate in a rigidly moved world (the rig's first pose as its
// origin) comes back exactly, also on a straight line where Umeyama cannot
// fix the rotation about the line; a drift after the start shows in full.
TEST(Align, OriginAlignmentMapsTheFirstPoseAndWorksOnAStraightLine) {
  Trajectory ref;
  ref.source = "line";
  ref.has_stamps = true;
  for (int k = 0; k < 20; ++k) {
    StampedPose p;
    p.stamp = 1'000'000'000LL * (k + 1);
    p.T_world_body = Eigen::Translation3d(2.0 * k, 1, 0) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
    ref.poses.push_back(p);
  }
  const Eigen::Isometry3d T_est_ref = ref.poses[0].T_world_body.inverse();  // world = first pose
  Trajectory est = ref;
  est.source = "est";
  for (auto& p : est.poses) p.T_world_body = T_est_ref * p.T_world_body;
  EvaluationConfig config;
  config.align = AlignMode::se3;
  EXPECT_FALSE(evaluate(ref, est, config).ok());  // positions on a line
  config.align = AlignMode::origin;
  auto ape = evaluate(ref, est, config);
  ASSERT_TRUE(ape.ok()) << ape.message();
  EXPECT_LT(ape->stats.max, 1e-9);
  EXPECT_EQ(ape->alignment.scale, 1.0);
  // 1 cm of drift per pose along the estimate's y: the error at pose k is 0.01 k.
  for (std::size_t k = 0; k < est.poses.size(); ++k) est.poses[k].T_world_body.translation().y() += 0.01 * k;
  auto drift = evaluate(ref, est, config);
  ASSERT_TRUE(drift.ok());
  EXPECT_NEAR(drift->stats.max, 0.19, 1e-9);
  EXPECT_NEAR(drift->errors[0], 0.0, 1e-12);
  EXPECT_FALSE(align_positions({}, {}, AlignMode::origin).ok());
}

TEST(Align, ParsesModes) {
  EXPECT_EQ(*parse_align_mode("sim3"), AlignMode::sim3);
  EXPECT_EQ(*parse_align_mode("origin"), AlignMode::origin);
  EXPECT_FALSE(parse_align_mode("affine").ok());
}

}  // namespace
}  // namespace omnislam::eval
