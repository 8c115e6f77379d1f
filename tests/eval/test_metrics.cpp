// Statistics, APE/RPE definitions, RPE pair selection and association on
// small hand-made cases whose answers are worked out by hand.
#include <cmath>

#include <gtest/gtest.h>

#include "common/eval/associate.hpp"
#include "common/eval/evaluate.hpp"
#include "common/eval/metrics.hpp"
#include "test_helpers.hpp"

namespace omnislam::eval {
namespace {

Trajectory line_trajectory(std::size_t n, double step_m, TimeNs t0 = 0, TimeNs dt = 100'000'000) {
  Trajectory t{"line", true, {}};
  for (std::size_t k = 0; k < n; ++k) {
    StampedPose p;
    p.stamp = t0 + static_cast<TimeNs>(k) * dt;
    p.T_world_body.translation() = Eigen::Vector3d(step_m * static_cast<double>(k), 0, 0);
    t.poses.push_back(p);
  }
  return t;
}

std::vector<Eigen::Isometry3d> poses_of(const Trajectory& t) {
  std::vector<Eigen::Isometry3d> out;
  for (const auto& p : t.poses) out.push_back(p.T_world_body);
  return out;
}

TEST(Statistics, EvenAndOddCounts) {
  auto s = compute_statistics({4, 1, 3, 2});
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->count, 4u);
  EXPECT_DOUBLE_EQ(s->sse, 30.0);
  EXPECT_DOUBLE_EQ(s->rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s->mean, 2.5);
  EXPECT_DOUBLE_EQ(s->median, 2.5);
  EXPECT_DOUBLE_EQ(s->std, std::sqrt(1.25));  // population std, like numpy
  EXPECT_DOUBLE_EQ(s->min, 1.0);
  EXPECT_DOUBLE_EQ(s->max, 4.0);
  auto odd = compute_statistics({3, 10, 1});
  ASSERT_TRUE(odd.ok());
  EXPECT_DOUBLE_EQ(odd->median, 3.0);
  EXPECT_FALSE(compute_statistics({}).ok());
}

TEST(Ape, TranslationAndRotation) {
  std::vector<Eigen::Isometry3d> ref(2, Eigen::Isometry3d::Identity()), est = ref;
  est[0].translation() = Eigen::Vector3d(3, 4, 0);
  est[1].linear() = Eigen::AngleAxisd(M_PI / 18, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const auto trans = ape_errors(ref, est, PoseRelation::translation);
  EXPECT_DOUBLE_EQ(trans[0], 5.0);
  EXPECT_DOUBLE_EQ(trans[1], 0.0);
  const auto rot = ape_errors(ref, est, PoseRelation::rotation_deg);
  EXPECT_NEAR(rot[0], 0.0, 1e-12);
  EXPECT_NEAR(rot[1], 10.0, 1e-10);
  EXPECT_NEAR(rotation_angle_rad(Eigen::AngleAxisd(3.1, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix()),
              3.1, 1e-12);
}

TEST(Rpe, PairsByIndex) {
  const auto poses = poses_of(line_trajectory(11, 1.0));
  RpeOptions o;
  o.delta = 2;
  auto consecutive = rpe_pairs(poses, o);
  ASSERT_TRUE(consecutive.ok());
  EXPECT_EQ(*consecutive, (IndexPairs{{0, 2}, {2, 4}, {4, 6}, {6, 8}, {8, 10}}));
  o.all_pairs = true;
  auto all = rpe_pairs(poses, o);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), 9u);
  EXPECT_EQ(all->back(), (std::pair<std::size_t, std::size_t>{8, 10}));
  o.delta = 11;
  EXPECT_FALSE(rpe_pairs(poses, o).ok());
  o.delta = 1.5;
  EXPECT_FALSE(o.validate().ok());
}

TEST(Rpe, PairsByPathLength) {
  const auto poses = poses_of(line_trajectory(11, 1.0));
  RpeOptions o;
  o.delta = 3;
  o.delta_unit = DeltaUnit::meters;
  // Consecutive: marks where the path since the last mark reaches 3 m: 3, 6, 9.
  auto consecutive = rpe_pairs(poses, o);
  ASSERT_TRUE(consecutive.ok());
  EXPECT_EQ(*consecutive, (IndexPairs{{3, 6}, {6, 9}}));
  // All pairs: (i, i+3) for i = 0..7; from 8 on, 3 m is not reached within 10 %.
  o.all_pairs = true;
  auto all = rpe_pairs(poses, o);
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) EXPECT_EQ((*all)[i], (std::pair<std::size_t, std::size_t>{i, i + 3}));
  // 0.75 m steps, delta 2 m: nearest are 1.5 / 2.25 m; 2.25 is within 10 %? |0.25| > 0.2 → none.
  const auto coarse = poses_of(line_trajectory(11, 0.75));
  o.delta = 2.0;
  EXPECT_FALSE(rpe_pairs(coarse, o).ok());
  o.rel_delta_tol = 0.2;  // 0.25 <= 0.4
  auto tolerant = rpe_pairs(coarse, o);
  ASSERT_TRUE(tolerant.ok());
  EXPECT_EQ(tolerant->front(), (std::pair<std::size_t, std::size_t>{0, 3}));
}

TEST(Rpe, ErrorOfAPerturbedStep) {
  const auto ref = poses_of(line_trajectory(5, 1.0));
  auto est = ref;
  // Step 2→3 of the estimate is 1.5 m long and turned by 5°; later poses follow.
  for (std::size_t k = 3; k < est.size(); ++k) {
    est[k].translation().x() += 0.5;
  }
  est[3].linear() = Eigen::AngleAxisd(M_PI / 36, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const IndexPairs pairs{{0, 1}, {2, 3}, {3, 4}};
  const auto trans = rpe_errors(ref, est, pairs, PoseRelation::translation);
  EXPECT_NEAR(trans[0], 0.0, 1e-12);
  EXPECT_NEAR(trans[1], 0.5, 1e-12);
  // (3,4): est relative motion = R3ᵀ·(1,0,0), rotation −5°; ref = (1,0,0).
  const double c = std::cos(M_PI / 36), s = std::sin(M_PI / 36);
  EXPECT_NEAR(trans[2], std::hypot(c - 1.0, s), 1e-12);
  const auto rot = rpe_errors(ref, est, pairs, PoseRelation::rotation_deg);
  EXPECT_NEAR(rot[1], 5.0, 1e-9);
  EXPECT_NEAR(rot[2], 5.0, 1e-9);
}

TEST(Associate, NearestWithinMaxDiffAndOffset) {
  Trajectory ref = line_trajectory(10, 1.0, 0, 100'000'000);        // 0.0 .. 0.9 s
  Trajectory est = line_trajectory(4, 1.0, 205'000'000, 200'000'000);  // 0.205, 0.405, 0.605, 0.805 s
  AssociationOptions o;
  auto a = associate(ref, est, o);
  ASSERT_TRUE(a.ok()) << a.message();
  EXPECT_EQ(a->size(), 4u);
  EXPECT_EQ(a->ref_index, (std::vector<std::size_t>{2, 4, 6, 8}));
  EXPECT_EQ(a->est_index, (std::vector<std::size_t>{0, 1, 2, 3}));
  EXPECT_EQ(a->max_possible, 4u);
  o.t_max_diff_s = 0.004;  // 5 ms off: nothing matches
  auto none = associate(ref, est, o);
  ASSERT_FALSE(none.ok());
  EXPECT_TRUE(test::contains(none.message(), "no matching time stamps"));
  o.t_offset_s = -0.005;  // shift the estimate onto the reference
  auto shifted = associate(ref, est, o);
  ASSERT_TRUE(shifted.ok()) << shifted.message();
  EXPECT_EQ(shifted->size(), 4u);
  // Estimate longer than the reference: the reference is the one iterated.
  o = {};
  auto swapped = associate(est, ref, o);
  ASSERT_TRUE(swapped.ok());
  EXPECT_EQ(swapped->ref_index, (std::vector<std::size_t>{0, 1, 2, 3}));
  EXPECT_EQ(swapped->est_index, (std::vector<std::size_t>{2, 4, 6, 8}));
  // Exactly half way (0.05 s between 0.0 and 0.1): the earlier one wins.
  Trajectory mid = line_trajectory(1, 1.0, 50'000'000);
  o.t_max_diff_s = 0.06;
  auto tie = associate(ref, mid, o);
  ASSERT_TRUE(tie.ok());
  EXPECT_EQ(tie->ref_index.front(), 0u);
  o.t_max_diff_s = -1;
  EXPECT_FALSE(associate(ref, est, o).ok());
}

TEST(Associate, ByIndexWithoutStamps) {
  Trajectory ref = line_trajectory(5, 1.0), est = line_trajectory(5, 1.0);
  ref.has_stamps = false;
  auto a = associate(ref, est, {});
  ASSERT_TRUE(a.ok());
  EXPECT_FALSE(a->by_time);
  EXPECT_EQ(a->size(), 5u);
  est.poses.pop_back();
  auto b = associate(ref, est, {});
  ASSERT_FALSE(b.ok());
  EXPECT_TRUE(test::contains(b.message(), "same number of poses"));
}

TEST(Evaluate, RejectsBadConfig) {
  const Trajectory t = test::synthetic_trajectory(20);
  EvaluationConfig config;
  config.metric = Metric::rpe;
  config.rpe.delta = -1;
  auto r = evaluate(t, t, config);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(test::contains(r.message(), "delta must be > 0"));
}

}  // namespace
}  // namespace omnislam::eval
