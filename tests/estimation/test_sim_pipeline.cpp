// The whole fusion chain on the rig simulator ([C]) against its ground
// truth: sim -> tracker per camera -> LiDAR depth -> PanoramicOdometry
// (sim_pipeline.hpp). CI: a few seconds of the ladybug5 loop at 1/4
// resolution; OMNISLAM_LONG: the whole 300 m loop (label `long`).
#include <gtest/gtest.h>

#include <cstdio>

#include "sim_pipeline.hpp"

#ifndef OMNISLAM_LONG
#define OMNISLAM_LONG 0
#endif

namespace omnislam::estimation {
namespace {

constexpr double kDuration = OMNISLAM_LONG ? 300.0 / 7.0 : 3.0;  // the loop at 7 m/s, or 21 m of it
// Bounds: the issue's, 0.3 m ATE after SE(3) with LiDAR, 0.5 % of the path
// after Sim(3) without, on the CI segment and on the whole loop. Measured
// over the loop (2026-12-13): 0.264 m with LiDAR, 0.478 % without, 0.274 m
// with the asynchronous BA, 0.240 m single-centre; narrow margins (before
// the descriptor re-finding it was 0.280 m, 0.69 %, 0.305 m: the
// re-found points keep the map older and the scale steadier).
constexpr double kNoLidarFraction = 0.005;
constexpr double kBaBoundM = 0.3;

test::SimPipelineResult run(const char* label, bool lidar, CentreModel model = CentreModel::multi_centre,
                            int local_ba_keyframes = 0) {
  test::SimPipelineOptions po;
  po.duration_s = kDuration;
  po.lidar = lidar;
  po.odometry.pose.centre_model = model;
  po.odometry.local_ba_keyframes = local_ba_keyframes;
  const auto r = test::run_sim_pipeline(po);
  EXPECT_TRUE(r.ok) << r.error;
  if (!r.ok) return r;
  double scale = 1.0;
  const double se3 = test::ate_rmse(r, false);
  const double sim3 = test::ate_rmse(r, true, &scale);
  std::printf("sim pipeline (%s): %zu frames, %.1f m, %.0f features/frame (%.0f with range), tracked %zu, lost %zu, "
              "keyframes %zu; ATE SE(3) %.3f m, Sim(3) %.3f m (%.3f %% of the path, scale %.4f); odometry %.1f ms/frame\n",
              label, r.frames, r.path_length_m, double(r.features) / r.frames, double(r.with_range) / r.frames,
              r.tracked, r.lost, r.keyframes, se3, sim3, 100.0 * sim3 / r.path_length_m, scale,
              r.odometry_ms / r.frames);
  return r;
}

TEST(SimPipeline, Ladybug5WithLidarIsMetric) {
  const auto r = run("ladybug5 + LiDAR, multi-centre", true);
  ASSERT_TRUE(r.ok);
  EXPECT_GE(r.tracked + 1, r.frames);  // frame 0 initialises
  EXPECT_EQ(r.lost, 0u);
  EXPECT_LE(test::ate_rmse(r, false), 0.3);  // the bound, SE(3) alignment, no scale
}

TEST(SimPipeline, Ladybug5WithoutLidarIsGoodUpToScale) {
  const auto r = run("ladybug5 without LiDAR", false);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.lost, 0u);
  EXPECT_GT(r.tracked, r.frames * 8 / 10);
  EXPECT_LE(test::ate_rmse(r, true), kNoLidarFraction * r.path_length_m);  // Sim(3); see kNoLidarFraction
}

// The comparison the issue asks for; both must meet the metric bound, the
// numbers are printed (docs/estimation.md, closing note).
TEST(SimPipeline, SingleVersusMultiCentre) {
  const auto single = run("ladybug5 + LiDAR, single-centre", true, CentreModel::single_centre);
  ASSERT_TRUE(single.ok);
  EXPECT_LE(test::ate_rmse(single, false), 0.3);
}

TEST(SimPipeline, WithLocalBundleAdjustment) {
  const auto r = run("ladybug5 + LiDAR, async local BA over 5 keyframes", true, CentreModel::multi_centre, 5);
  ASSERT_TRUE(r.ok);
  EXPECT_LE(test::ate_rmse(r, false), kBaBoundM);
}

}  // namespace
}  // namespace omnislam::estimation
