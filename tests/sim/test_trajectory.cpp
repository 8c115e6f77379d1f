// Trajectories against closed forms and finite differences: lengths and
// speeds, closure of loops, velocity = d position / dt, smooth rotation,
// frames (rig x forward along the velocity, z up).
#include <cmath>

#include <gtest/gtest.h>

#include "fusion/sim/trajectory.hpp"

namespace omnislam::sim {
namespace {

class Kinds : public ::testing::TestWithParam<std::string> {};

TEST_P(Kinds, VelocityMatchesFiniteDifferencesAndHeadingFollowsIt) {
  auto t = Trajectory::make(GetParam(), 300.0, 7.0);
  ASSERT_TRUE(t) << t.message();
  EXPECT_EQ(t->start_ns(), kDefaultStartNs);
  double path = 0.0;
  Eigen::Vector3d prev = t->T_world_rig(t->start_ns()).translation();
  const TimeNs dt = 10'000'000;  // 10 ms
  for (TimeNs tt = t->start_ns() + dt; tt <= t->end_ns(); tt += dt) {
    const Eigen::Isometry3d T = t->T_world_rig(tt);
    path += (T.translation() - prev).norm();
    prev = T.translation();
    const TimeNs h = 1'000'000;
    if (tt + h > t->end_ns()) break;
    const Eigen::Vector3d fd = (t->T_world_rig(tt + h).translation() - t->T_world_rig(tt - h).translation()) / 2e-3;
    const Eigen::Vector3d v = t->velocity_world(tt);
    ASSERT_LT((fd - v).norm(), 1e-3) << "at " << (tt - t->start_ns()) * 1e-9 << " s";
    // Rig x axis along the horizontal velocity (up to the pitch wobble).
    const Eigen::Vector3d x = T.linear().col(0);
    EXPECT_GT(x.dot(v.normalized()), std::cos(1.0 * M_PI / 180.0));
    EXPECT_GT(T.linear().col(2).z(), std::cos(1.0 * M_PI / 180.0));  // z up
    EXPECT_NEAR(T.translation().z(), 1.8, 1e-12);
    EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
    // Bounded angular rate (smooth): no faster than a car turning.
    EXPECT_LT(t->angular_velocity_rig(tt).norm(), 1.5);
  }
  // The mean speed is what was asked for; the length is the path's.
  EXPECT_NEAR(path / t->duration_s(), 7.0, 0.01);
  EXPECT_NEAR(path, t->length_m(), 0.01 * t->length_m());
  if (GetParam() != "straight") EXPECT_NEAR(t->length_m(), 300.0, 15.0);
}

INSTANTIATE_TEST_SUITE_P(All, Kinds, ::testing::Values("loop", "straight", "figure-eight"));

TEST(Trajectory, ClosedPathsArePeriodic) {
  for (const std::string kind : {"loop", "figure-eight"}) {
    auto t = Trajectory::make(kind, 250.0, 6.0);
    ASSERT_TRUE(t);
    EXPECT_TRUE(t->periodic());
    const double lap = t->duration_s();
    for (double s : {0.0, 3.3, 17.0}) {
      const Eigen::Vector3d a = t->T_world_rig(t->start_ns() + s_to_ns(s)).translation();
      const Eigen::Vector3d b = t->T_world_rig(t->start_ns() + s_to_ns(s + lap)).translation();
      EXPECT_LT((a - b).norm(), 1e-6) << kind << " at " << s;
    }
  }
}

TEST(Trajectory, StraightRunsAlongX) {
  auto t = Trajectory::make_straight(100.0, 5.0);
  ASSERT_TRUE(t);
  EXPECT_NEAR(t->duration_s(), 20.0, 1e-9);
  for (double s = 0; s <= 20.0; s += 0.7) {
    const Eigen::Vector3d p = t->T_world_rig(t->start_ns() + s_to_ns(s)).translation();
    EXPECT_NEAR(p.x(), 5.0 * s, 1e-6);
    EXPECT_NEAR(p.y(), 0.0, 1e-9);
  }
}

TEST(Trajectory, NanosecondStampsAtTheEpochResolveSubMicrometre) {
  auto t = Trajectory::make_loop(300.0, 10.0);
  ASSERT_TRUE(t);
  const TimeNs a = t->start_ns() + 12'345'678'901LL;
  const Eigen::Vector3d p0 = t->T_world_rig(a).translation(), p1 = t->T_world_rig(a + 1000).translation();
  EXPECT_NEAR((p1 - p0).norm(), 10.0 * 1e-6, 2e-7);  // 1 us at 10 m/s = 10 um
}

TEST(Trajectory, InvalidArgumentsAreErrors) {
  EXPECT_NE(Trajectory::make_loop(-5, 7).message().find("length"), std::string::npos);
  EXPECT_NE(Trajectory::make_loop(300, 0).message().find("speed"), std::string::npos);
  EXPECT_NE(Trajectory::make("spiral", 300, 7).message().find("spiral"), std::string::npos);
  TrajectoryOptions o;
  o.height_m = -1;
  EXPECT_NE(Trajectory::make_straight(300, 7, o).message().find("height_m"), std::string::npos);
}

}  // namespace
}  // namespace omnislam::sim
