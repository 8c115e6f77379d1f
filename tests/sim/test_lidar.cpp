// LiDAR sweeps against the world and the ground-truth trajectory: every
// point, moved into the world with the pose at its own time, lies on a
// surface and matches a brute-force ray cast within the range noise; no
// point from the sky; times inside the sweep; missing returns are dropouts
// or nothing-within-range; the instantaneous option removes the skew.
#include <cmath>

#include <gtest/gtest.h>

#include "fusion/sim/lidar.hpp"
#include "fusion/sim/presets.hpp"
#include "fusion/sim/sequence.hpp"
#include "reference_geometry.hpp"

namespace omnislam::sim {
namespace {

struct Scene {
  Trajectory traj;
  World world;
};

Scene make_scene(std::uint64_t seed) {
  auto traj = Trajectory::make_loop(300.0, 8.0);
  EXPECT_TRUE(traj);
  WorldOptions wo;
  wo.seed = seed;
  wo.road_xy = traj->path_xy(1.0);
  auto world = World::generate(wo);
  EXPECT_TRUE(world);
  return {*traj, *world};
}

TEST(Lidar, PointsLieOnSurfacesAtTheirOwnTime) {
  const Scene s = make_scene(4);
  LidarModel m;
  m.beams = 16;
  m.azimuth_steps = 512;
  m.range_noise_m = 0.01;
  m.dropout_prob = 0.05;
  ASSERT_TRUE(m.validate()) << m.validate().message();
  Eigen::Isometry3d T_rig_lidar = Eigen::Isometry3d::Identity();
  T_rig_lidar.translation() = Eigen::Vector3d(0.3, -0.1, 0.4);
  T_rig_lidar.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // A stamp inside a turn (fast yaw): skew matters there.
  const TimeNs t0 = s.traj.start_ns() + s_to_ns(9.3);
  const LidarScan scan = simulate_scan(s.world, m, s.traj, T_rig_lidar, t0, 77);
  ASSERT_GT(scan.size(), 3000u);
  ASSERT_EQ(scan.intensity.size(), scan.size());
  ASSERT_EQ(scan.time_s.size(), scan.size());
  ASSERT_EQ(scan.ring.size(), scan.size());
  EXPECT_EQ(scan.stamp_ns, t0);
  const double period = 1.0 / m.rate_hz;
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    ASSERT_GE(scan.time_s[i], 0.0f);
    ASSERT_LT(scan.time_s[i], period);
    ASSERT_LT(scan.ring[i], m.beams);
    EXPECT_GE(scan.intensity[i], 0.0f);
    EXPECT_LE(scan.intensity[i], 255.0f);
    const TimeNs t = t0 + s_to_ns(scan.time_s[i]);
    const Eigen::Isometry3d T_world_lidar = s.traj.T_world_rig(t) * T_rig_lidar;
    const Eigen::Vector3d p_lidar = scan.p_lidar[i].cast<double>();
    const Eigen::Vector3d p_world = T_world_lidar * p_lidar;
    const Eigen::Vector3d dir_world = T_world_lidar.linear() * p_lidar.normalized();
    const double ref = testing::brute_force_range(s.world, T_world_lidar.translation(), dir_world);
    ASSERT_TRUE(std::isfinite(ref)) << "point " << i << " from the sky";
    const double err = p_lidar.norm() - ref;
    ASSERT_LT(std::fabs(err), 6 * m.range_noise_m + 1e-4) << "point " << i;
    sum_sq += err * err;
    // On a surface (up to the noise along the ray).
    EXPECT_LT(testing::distance_to_surfaces(s.world, p_world), 6 * m.range_noise_m + 1e-4);
  }
  // The noise has the configured sigma.
  EXPECT_NEAR(std::sqrt(sum_sq / scan.size()), m.range_noise_m, 0.1 * m.range_noise_m);
  // Times span the sweep (first column at 0, last just under the period).
  const auto [tmin, tmax] = std::minmax_element(scan.time_s.begin(), scan.time_s.end());
  EXPECT_LT(*tmin, 0.002);
  EXPECT_GT(*tmax, 0.098);
}

TEST(Lidar, MissingReturnsAreSkyOrDropouts) {
  const Scene s = make_scene(6);
  LidarModel m;
  m.beams = 8;
  m.min_elevation_deg = -20;
  m.max_elevation_deg = 30;
  m.azimuth_steps = 360;
  m.dropout_prob = 0.1;
  m.range_noise_m = 0.0;
  m.instantaneous = true;  // every ray from one pose: easy to recompute
  const TimeNs t0 = s.traj.start_ns() + s_to_ns(3.0);
  const LidarScan scan = simulate_scan(s.world, m, s.traj, Eigen::Isometry3d::Identity(), t0, 1);
  for (float t : scan.time_s) ASSERT_EQ(t, 0.0f);
  const Eigen::Isometry3d T = s.traj.T_world_rig(t0);
  const std::vector<double> el = m.elevations();
  int expected_hits = 0, sky = 0;
  for (int col = 0; col < m.azimuth_steps; ++col) {
    for (int ring = 0; ring < m.beams; ++ring) {
      const Eigen::Vector3d d = T.linear() * lidar_direction(m, el, ring, col);
      const double ref = testing::brute_force_range(s.world, T.translation(), d);
      if (ref <= m.max_range_m && ref >= m.min_range_m) ++expected_hits;
      else ++sky;
    }
  }
  ASSERT_GT(sky, 200) << "the upper beams should see the sky";
  // Points = hits minus ~10 % dropouts (binomial; 5 sigma band).
  const double mean = expected_hits * (1 - m.dropout_prob);
  const double sigma = std::sqrt(expected_hits * m.dropout_prob * (1 - m.dropout_prob));
  EXPECT_NEAR(static_cast<double>(scan.size()), mean, 5 * sigma);
  // Exact (noise-free) points are where the brute force says.
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3d p = scan.p_lidar[i].cast<double>();
    const double ref = testing::brute_force_range(s.world, T.translation(), T.linear() * p.normalized());
    ASSERT_NEAR(p.norm(), ref, 1e-4 + 1e-6 * ref);
  }
}

TEST(Lidar, MotionSkewIsPresentAndInstantaneousRemovesIt) {
  const Scene s = make_scene(8);
  LidarModel m;
  m.beams = 4;
  m.azimuth_steps = 256;
  m.range_noise_m = 0.0;
  m.dropout_prob = 0.0;
  const TimeNs t0 = s.traj.start_ns() + s_to_ns(2.0);
  const LidarScan skewed = simulate_scan(s.world, m, s.traj, Eigen::Isometry3d::Identity(), t0, 1);
  m.instantaneous = true;
  const LidarScan frozen = simulate_scan(s.world, m, s.traj, Eigen::Isometry3d::Identity(), t0, 1);
  // Projecting the skewed scan into the world with the *sweep start* pose
  // leaves points off the surfaces (the rig moved ~0.8 m during the sweep);
  // with per-point poses they are on them.
  const Eigen::Isometry3d T0 = s.traj.T_world_rig(t0);
  double off_naive = 0.0, off_deskewed = 0.0;
  for (std::size_t i = 0; i < skewed.size(); ++i) {
    const Eigen::Vector3d p = skewed.p_lidar[i].cast<double>();
    const Eigen::Isometry3d Ti = s.traj.T_world_rig(t0 + s_to_ns(skewed.time_s[i]));
    off_naive = std::max(off_naive, testing::distance_to_surfaces(s.world, T0 * p));
    off_deskewed = std::max(off_deskewed, testing::distance_to_surfaces(s.world, Ti * p));
  }
  EXPECT_GT(off_naive, 0.2);
  EXPECT_LT(off_deskewed, 1e-4);
  for (std::size_t i = 0; i < frozen.size(); ++i) {
    EXPECT_LT(testing::distance_to_surfaces(s.world, T0 * frozen.p_lidar[i].cast<double>()), 1e-4);
  }
}

TEST(Lidar, InvalidModelNamesTheKey) {
  LidarModel m;
  m.beams = 0;
  EXPECT_NE(m.validate().message().find("lidar.beams"), std::string::npos);
  m = {};
  m.rate_hz = -1;
  EXPECT_NE(m.validate().message().find("lidar.rate_hz"), std::string::npos);
  m = {};
  m.elevations_rad = {0.1, 0.0};
  m.beams = 2;
  EXPECT_NE(m.validate().message().find("ascending"), std::string::npos);
  m = {};
  m.dropout_prob = 1.0;
  EXPECT_NE(m.validate().message().find("lidar.dropout_prob"), std::string::npos);
}

}  // namespace
}  // namespace omnislam::sim
