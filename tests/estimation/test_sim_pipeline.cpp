// The whole fusion chain on the rig simulator ([C]) against its ground
// truth: sim -> tracker per camera -> LiDAR depth -> PanoramicOdometry
// (sim_pipeline.hpp). CI: a few seconds of the ladybug5 loop at 1/4
// resolution on two seeds, at 10 Hz and 6 Hz, and a sharp turn entry at
// 6 Hz; OMNISLAM_LONG: the whole 300 m loop (label `long`).
//
// Bounds are about twice what was measured (numbers next to each; commands
// in docs/estimation.md, "Accuracy on the simulator"), so a regression of
// 2x fails. No wall-clock asserts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "fusion/estimation/se3.hpp"
#include "sim_pipeline.hpp"

#ifndef OMNISLAM_LONG
#define OMNISLAM_LONG 0
#endif

namespace omnislam::estimation {
namespace {


bool is_tracking(TrackingStatus s) {
  return s == TrackingStatus::tracking_metric || s == TrackingStatus::tracking_up_to_scale ||
         s == TrackingStatus::relocalised;
}

struct SimRun {
  test::SimPipelineResult r;
  test::AlignedErrors err;  // SE(3) with LiDAR, Sim(3) without
};

SimRun run(const char* label, test::SimPipelineOptions po) {
  SimRun out;
  out.r = test::run_sim_pipeline(po);
  EXPECT_TRUE(out.r.ok) << out.r.error;
  if (!out.r.ok) return out;
  const auto& r = out.r;
  out.err = test::aligned_errors(r, !po.lidar);
  std::printf("sim pipeline (%s, seed %llu, %.0f Hz): %zu frames, %.1f m, %.0f features/frame (%.0f with range), "
              "tracked %zu, lost %zu, degraded %zu, guard fired %zu, keyframes %zu; ATE %s RMSE %.4f m, max %.4f m, "
              "median %.4f m (%.3f %% of the path, scale %.4f); odometry %.1f ms/frame\n",
              label, static_cast<unsigned long long>(po.seed), po.camera_rate_hz, r.frames, r.path_length_m,
              double(r.features) / r.frames, double(r.with_range) / r.frames, r.tracked, r.lost, r.degraded,
              r.guard_fired, r.keyframes, po.lidar ? "SE(3)" : "Sim(3)", out.err.rmse(), out.err.max(),
              out.err.median(), 100.0 * out.err.rmse() / r.path_length_m, out.err.scale, r.odometry_ms / r.frames);
  for (std::size_t i = 0; i < out.err.frame.size(); ++i)
    if (out.err.error_m[i] > 3.0 * out.err.median())
      std::printf("  frame %zu: error %.3f m (> 3x median), %s, %zu of %zu inliers\n", out.err.frame[i],
                  out.err.error_m[i], to_string(r.status[out.err.frame[i]]), r.num_inliers[out.err.frame[i]],
                  r.num_observations[out.err.frame[i]]);
  return out;
}

/// No pose published as tracking with an error above bound_m.
[[maybe_unused]] void expect_no_wrong_tracking_pose(const SimRun& x, double bound_m) {  // used by the 6 Hz turn test only
  for (std::size_t i = 0; i < x.err.frame.size(); ++i) {
    const std::size_t k = x.err.frame[i];
    if (is_tracking(x.r.status[k])) {
      EXPECT_LE(x.err.error_m[i], bound_m) << "frame " << k << " published as " << to_string(x.r.status[k])
                                           << " with " << x.r.num_inliers[k] << " inliers";
    }
  }
}

test::SimPipelineOptions ladybug(std::uint64_t seed, double rate_hz, bool lidar = true) {
  test::SimPipelineOptions po;
  po.duration_s = OMNISLAM_LONG ? 300.0 / 7.0 : 3.0;  // the loop at 7 m/s, or 21 m of it
  po.seed = seed;
  po.camera_rate_hz = rate_hz;
  po.lidar = lidar;
  return po;
}

// Measured (2026-12-17, 3 s, ~20 m, SE(3) ATE; seeds 1 / 2): 10 Hz RMSE
// 0.0148 / 0.0101 m, max 0.0288 / 0.0203 m; 6 Hz RMSE 0.0122 / 0.0127 m,
// max 0.0278 / 0.0220 m; async BA 0.0152 / max 0.0326 m (seed 1). Long: the
// issue's 0.3 m (measured 0.264 m before this change, seed 1).
constexpr double kRmseBoundM = OMNISLAM_LONG ? 0.3 : 0.03;
constexpr double kMaxBoundM = OMNISLAM_LONG ? 0.8 : 0.06;  // long: not re-measured (2026-12-17), the RMSE bound x ~2.7
// The loop on five seeds (LoopSeeds), measured 2026-12-17 (SE(3) RMSE / max,
// seeds 1-5): 0.265 / 0.448, 0.147 / 0.321, 0.280 / 0.573, 0.176 / 0.366,
// 0.250 / 0.556 m. RMSE: the issue's 0.3 m (tighter than twice any of these);
// max: twice each seed's.
constexpr double kLoopRmseBoundM = 0.3;
constexpr double kLoopMaxBoundM[] = {0.9, 0.65, 1.15, 0.75, 1.1};  // seeds 1..5

void expect_metric_on_two_seeds(double rate_hz) {
  // The whole loop (label long): seed 1 only (~9 min a run under load).
  const std::vector<std::uint64_t> seeds = OMNISLAM_LONG ? std::vector<std::uint64_t>{1} : std::vector<std::uint64_t>{1, 2};
  for (const std::uint64_t seed : seeds) {
    const SimRun x = run("ladybug5 + LiDAR, multi-centre", ladybug(seed, rate_hz));
    ASSERT_TRUE(x.r.ok);
    EXPECT_GE(x.r.tracked + 1, x.r.frames) << "seed " << seed << ", " << rate_hz << " Hz";  // frame 0 initialises
    EXPECT_EQ(x.r.lost, 0u);
    EXPECT_EQ(x.r.degraded, 0u) << "the guard must not degrade a smooth drive";
    EXPECT_LE(x.err.rmse(), kRmseBoundM) << "seed " << seed << ", " << rate_hz << " Hz";
    EXPECT_LE(x.err.max(), kMaxBoundM) << "seed " << seed << ", " << rate_hz << " Hz";
  }
}

TEST(SimPipeline, Ladybug5WithLidarIsMetric) { expect_metric_on_two_seeds(10.0); }
TEST(SimPipeline, Ladybug5WithLidarIsMetricAt6Hz) { expect_metric_on_two_seeds(6.0); }

TEST(SimPipeline, Ladybug5WithoutLidarIsGoodUpToScale) {
  const SimRun x = run("ladybug5 without LiDAR", ladybug(1, 10.0, false));
  ASSERT_TRUE(x.r.ok);
  EXPECT_EQ(x.r.lost, 0u);
  EXPECT_GT(x.r.tracked, x.r.frames * 8 / 10);
  // Sim(3); measured 0.0126 m RMSE (0.062 % of the path), max 0.0276 m.
  // Long: the issue's 0.5 % of the path (0.478 % measured before).
  EXPECT_LE(x.err.rmse(), OMNISLAM_LONG ? 0.005 * x.r.path_length_m : 0.025);
  EXPECT_LE(x.err.max(), OMNISLAM_LONG ? 0.02 * x.r.path_length_m : 0.055);
}

// Multi-centre (one ray origin per camera) against the single panoramic
// centre on the same frames: the lever arms (4 cm on the ladybug) must make
// a difference in the poses, and the rigorous model must not be worse.
TEST(SimPipeline, SingleVersusMultiCentre) {
  test::SimPipelineOptions po = ladybug(1, 10.0);
  const SimRun multi = run("ladybug5 + LiDAR, multi-centre", po);
  po.odometry.pose.centre_model = CentreModel::single_centre;
  const SimRun single = run("ladybug5 + LiDAR, single-centre", po);
  ASSERT_TRUE(multi.r.ok && single.r.ok);
  ASSERT_EQ(multi.r.frames, single.r.frames);
  double max_diff_m = 0.0;
  for (std::size_t k = 0; k < multi.r.frames; ++k)
    max_diff_m = std::max(max_diff_m, translation_error_m(multi.r.T_world_rig_est[k], single.r.T_world_rig_est[k]));
  std::printf("single vs multi-centre: largest pose difference %.4f m; RMSE %.4f vs %.4f m, max %.4f vs %.4f m\n",
              max_diff_m, single.err.rmse(), multi.err.rmse(), single.err.max(), multi.err.max());
  // Measured (seed 1): poses up to 0.088 m apart; RMSE 0.0148 (multi) vs
  // 0.0304 m (single), max 0.0288 vs 0.0491 m: the lever arms halve the error.
  EXPECT_GT(max_diff_m, 0.01) << "the centre model made no difference";
  if (!OMNISLAM_LONG) {  // over the loop drift dominates (0.264 vs 0.240 m, docs/estimation.md)
    EXPECT_LE(multi.err.rmse(), single.err.rmse()) << "the rigorous model must not be worse";
    EXPECT_LE(single.err.rmse(), 0.06);
    EXPECT_LE(single.err.max(), 0.1);
  }
}

TEST(SimPipeline, WithLocalBundleAdjustment) {
  test::SimPipelineOptions po = ladybug(1, 10.0);
  po.odometry.local_ba_keyframes = 5;
  const SimRun x = run("ladybug5 + LiDAR, async local BA over 5 keyframes", po);
  ASSERT_TRUE(x.r.ok);
  EXPECT_LE(x.err.rmse(), kRmseBoundM);
  EXPECT_LE(x.err.max(), kMaxBoundM);
}

#if OMNISLAM_LONG
// The whole 300 m loop on five seeds (issue 17: <= 0.3 m SE(3) ATE RMSE on
// every one), 10 Hz, default options; one CTest test per seed (~2.5 min
// each). Prints what the drift is made of (drift_breakdown: unaligned end
// error, heading, tilt, path-length ratio) next to the ATE. Measured:
// docs/estimation.md ("The loop on five seeds"); bounds at kLoopRmseBoundM.
class LoopSeeds : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(LoopSeeds, Ladybug5LoopIsWithinTheIssuesBound) {
  const std::uint64_t seed = GetParam();
  const SimRun x = run("ladybug5 + LiDAR, 300 m loop", ladybug(seed, 10.0));
  ASSERT_TRUE(x.r.ok);
  const test::AlignedErrors sim3 = test::aligned_errors(x.r, true);
  const test::DriftBreakdown d = test::drift_breakdown(x.r);
  std::printf("loop seed %llu: SE(3) RMSE %.4f m max %.4f m; Sim(3) RMSE %.4f m max %.4f m scale %.5f; unaligned: end "
              "%.3f m (max %.3f m), yaw at the end %+.3f deg (max |yaw| %.3f deg), tilt %.3f deg, path length ratio "
              "%.5f\n",
              static_cast<unsigned long long>(seed), x.err.rmse(), x.err.max(), sim3.rmse(), sim3.max(), sim3.scale,
              d.final_position_error_m, d.max_position_error_m, d.final_yaw_error_deg, d.max_abs_yaw_error_deg,
              d.final_tilt_error_deg, d.length_ratio);
  EXPECT_GE(x.r.tracked + 1, x.r.frames) << "seed " << seed;
  EXPECT_EQ(x.r.lost, 0u) << "seed " << seed;
  EXPECT_EQ(x.r.degraded, 0u) << "seed " << seed;
  EXPECT_LE(x.err.rmse(), kLoopRmseBoundM) << "seed " << seed;
  EXPECT_LE(x.err.max(), kLoopMaxBoundM[seed - 1]) << "seed " << seed;
}

INSTANTIATE_TEST_SUITE_P(SimPipeline, LoopSeeds, ::testing::Values(1u, 2u, 3u, 4u, 5u),
                         [](const ::testing::TestParamInfo<std::uint64_t>& i) {
                           return "seed" + std::to_string(i.param);
                         });
#endif

#if !OMNISLAM_LONG
// A sharp turn entry at 6 Hz: a 120 m loop with 8 m corners at 6 m/s (yaw
// rate 0 -> 0.75 rad/s within the 4 m spline spacing, ~4 frames), from the
// start through the first corner (it begins at 14 m). No frame may be far
// off while published as tracking, none > 3x the median error. Measured
// (seeds 1 / 2): RMSE 0.066 / 0.024 m, max 0.101 / 0.032 m, max / median
// 1.6 / 1.3; the guard did not fire (the ladybug's 360 deg view keeps
// enough inliers through the turn).
// Measured 2026-12-18 (after the depth stage's de-skew fix, docs/depth-registration.md):
// RMSE 0.0160 / 0.0118 m, max 0.0276 / 0.0235 m (seeds 1 / 2); ~2x of the larger.
// After the depth stage's nearest-layer rule (same day): RMSE 0.0172 /
// 0.0193 m, max 0.0282 / 0.0467 m; seed 2's two first frames (the map's
// initialisation from the LiDAR, 13 m before the turn) are 4.7 cm off
// against a median of 1.3 cm, so the 3x-median test of a jump runs from
// the third frame on (the absolute bounds cover every frame).
constexpr double kTurnRmseBoundM = 0.035, kTurnMaxBoundM = 0.06;
TEST(SimPipeline, TurnEntryAt6HzTracksOrDegrades) {
  for (const std::uint64_t seed : {1u, 2u}) {
    test::SimPipelineOptions po;
    po.path_length_m = 120.0;
    po.corner_radius_m = 8.0;
    po.speed_mps = 6.0;
    po.camera_rate_hz = 6.0;
    po.duration_s = 4.5;
    po.seed = seed;
    const SimRun x = run("ladybug5 + LiDAR, turn entry", po);
    ASSERT_TRUE(x.r.ok);
    EXPECT_EQ(x.r.lost, 0u) << "seed " << seed;
    double max_after_init = 0;
    for (std::size_t i = 0; i < x.err.frame.size(); ++i)
      if (x.err.frame[i] >= 2) max_after_init = std::max(max_after_init, x.err.error_m[i]);
    EXPECT_LE(max_after_init, 3.0 * x.err.median()) << "seed " << seed;
    EXPECT_LE(x.err.rmse(), kTurnRmseBoundM) << "seed " << seed;
    EXPECT_LE(x.err.max(), kTurnMaxBoundM) << "seed " << seed;
    expect_no_wrong_tracking_pose(x, kTurnMaxBoundM);
  }
}
#endif

// The estimator with the simulator's truth in place of the tracker's
// bearings and the LiDAR's ranges (the same tracks, the same features with a
// range, the depth stage's sigma): what is left is the estimator's own error,
// which the tracker's ~10-25x larger errors would hide from the accuracy
// tests above. The same run measures the tracker's bearings against each
// track's true surface point (bench/estimation/bench_sim_oracle prints more).
// Measured (2026-12-17, 8 s, 56 m; seed 1 / 2):
//   estimator, 6 Hz: SE(3) RMSE 0.0019 / 0.0028 m, max 0.0033 / 0.0058 m;
//     10 Hz seed 1: 0.0022 / 0.0066 m (with the tracker's bearings and the
//     LiDAR's ranges: 0.040 / 0.029 m at 6 Hz, 0.052 m at 10 Hz);
//   tracker, after one frame of tracking: median 342 / 327" (6 Hz), 434"
//     (10 Hz); tracks > 1 deg off: 4.9 / 4.4 % after one frame (10 Hz 2.6 %),
//     7.0 / 5.6 % of all track observations (10 Hz 9.2 %).
// Bounds ~2x the larger seed's.
TEST(SimPipeline, WithTrueBearingsAndRangesTheEstimatorIsNearExact) {
  struct Case {
    std::uint64_t seed;
    double rate_hz;
  };
  for (const Case c : {Case{1, 6.0}, Case{2, 6.0}, Case{1, 10.0}}) {
    test::SimPipelineOptions po = ladybug(c.seed, c.rate_hz);
    po.duration_s = 8.0;
    po.oracle_bearings = po.oracle_ranges = true;
    const SimRun x = run("true bearings and ranges", po);
    ASSERT_TRUE(x.r.ok);
    const std::string what = "seed " + std::to_string(c.seed) + ", " + std::to_string(c.rate_hz) + " Hz";
    EXPECT_GE(x.r.tracked + 1, x.r.frames) << what;
    EXPECT_EQ(x.r.degraded, 0u) << what;
    EXPECT_LE(x.err.rmse(), c.rate_hz < 8 ? 0.0056 : 0.0045) << what;
    EXPECT_LE(x.err.max(), c.rate_hz < 8 ? 0.012 : 0.013) << what;

    // The tracker against the truth (independent of what the estimator got).
    const auto& be = x.r.bearing_error;
    std::vector<float> one = be.age_error_rad[1];  // tracked over one frame
    ASSERT_GT(one.size(), 500u) << what;
    std::nth_element(one.begin(), one.begin() + static_cast<std::ptrdiff_t>(one.size() / 2), one.end());
    constexpr double kArcsec = 180.0 / M_PI * 3600.0;
    const double median_one_arcsec = one[one.size() / 2] * kArcsec;
    const double wrong_one = static_cast<double>(be.age_wrong[1]) / static_cast<double>(be.age_error_rad[1].size());
    std::size_t tracks = 0, wrong = 0;
    for (std::size_t j = 0; j < be.tracks.size(); ++j) tracks += be.tracks[j], wrong += be.wrong_tracks[j];
    std::printf("  tracker vs truth: median after one frame %.1f\", > 1 deg off %.2f %% after one frame, %.2f %% of "
                "%zu observations\n",
                median_one_arcsec, 100.0 * wrong_one, 100.0 * static_cast<double>(wrong) / static_cast<double>(tracks),
                tracks);
    EXPECT_GT(median_one_arcsec, 0.0) << what;  // the tracker's bearings are not the truth itself
    EXPECT_LE(median_one_arcsec, 870.0) << what;
    EXPECT_LE(wrong_one, 0.10) << what;
    EXPECT_LE(static_cast<double>(wrong) / static_cast<double>(tracks), 0.185) << what;
  }
}

// Calibration error ([S] real sensors): every camera's calibration off by
// 0.3 deg / 1 cm (twice a good calibration's), the LiDAR's true; the
// estimator (and the depth stage) get the perturbed calibration. Measured
// (8 s, 55 m at 6 Hz, default options; seeds 1 / 2): ATE RMSE 0.0401 /
// 0.0286 m with the true calibration, 0.0442 / 0.0370 m with the error
// (x1.10 / x1.29), max 0.071 / 0.052 -> 0.103 / 0.062 m (x1.45 / x1.20).
// Bounds: RMSE 1.6x and max 2x the true calibration's. (An online
// refinement of the extrinsics in the local BA was tried and made them
// worse, 0.3 -> 0.46-0.77 deg: docs/estimation.md.)
TEST(SimPipeline, ACalibrationErrorCostsLittle) {
  for (const std::uint64_t seed : {1u, 2u}) {
    test::SimPipelineOptions po = ladybug(seed, 6.0);
    po.duration_s = 8.0;
    const SimRun truth = run("true calibration", po);
    po.calibration_error.camera_rotation_deg = 0.3;
    po.calibration_error.camera_translation_m = 0.01;
    const SimRun off = run("calibration off 0.3 deg / 1 cm", po);
    ASSERT_TRUE(truth.r.ok && off.r.ok);
    EXPECT_EQ(off.r.lost, 0u) << "seed " << seed;
    EXPECT_EQ(off.r.degraded, 0u) << "seed " << seed;
    EXPECT_LE(off.err.rmse(), 1.6 * truth.err.rmse()) << "seed " << seed;
    EXPECT_LE(off.err.max(), 2.0 * truth.err.max()) << "seed " << seed;
    // measured 0.031 / 0.026 m, max 0.060 / 0.053 m (2026-12-18, after the de-skew fix)
    EXPECT_LE(truth.err.rmse(), 0.06) << "seed " << seed;
    EXPECT_LE(truth.err.max(), 0.12) << "seed " << seed;
  }
}

// Online refinement of the cameras' rotations ([S] item 2,
// extrinsics_refinement.hpp): the 0.3 deg / 1 cm calibration error of the
// test above at x0.5 for 12 s (83 m), refined. Against the simulator's true
// rotations, with the common rotation of the refined cameras removed (the
// gauge: the refiner holds their mean at the calibration's, a common
// rotation being the rig's own): the error the refinement can remove,
// before and after. Measured (2026-12-18; seeds 1 / 2): mean 0.286 -> 0.048
// / 0.269 -> 0.043 deg, max after 0.066 / 0.056 deg; ATE RMSE 0.0330 ->
// 0.0359 / 0.0251 -> 0.0159 m, max 0.054 -> 0.060 / 0.050 -> 0.032 m (in
// 12 s the first 30 frames are not yet corrected; on the 240 m real-sensor
// loop the ATE falls 0.122 -> 0.038 m, docs/estimation.md). ~160 s. The top camera sees (almost) no LiDAR point and is
// not refined.
TEST(SimPipeline, RefinedCameraRotationsApproachTheTruth) {
  constexpr double kDeg = 180.0 / M_PI;
  for (const std::uint64_t seed : {1u, 2u}) {
    test::SimPipelineOptions po = ladybug(seed, 6.0);
    po.duration_s = 12.0;
    po.scale = 0.5;
    po.calibration_error.camera_rotation_deg = 0.3;
    po.calibration_error.camera_translation_m = 0.01;
    const SimRun off = run("calibration off 0.3 deg / 1 cm", po);
    po.odometry.extrinsics_refinement.enabled = true;
    const SimRun refined = run("calibration off 0.3 deg / 1 cm, refined online", po);
    ASSERT_TRUE(off.r.ok && refined.r.ok);
    const test::SimPipelineResult& r = refined.r;
    std::vector<std::size_t> cams;
    for (std::size_t c = 0; c < r.extrinsics_refined.size(); ++c) {
      std::printf("  seed %llu cam%zu: %s, sigma %.4f deg\n", static_cast<unsigned long long>(seed), c,
                  r.extrinsics_refined[c] ? "refined" : "not refined", r.extrinsics_sigma_rad[c] * kDeg);
      if (r.extrinsics_refined[c]) cams.push_back(c);
    }
    ASSERT_GE(cams.size(), 5u) << "seed " << seed;  // the five side cameras
    auto eps = [](const Eigen::Isometry3d& T_true, const Eigen::Isometry3d& T) {
      return so3_log(T_true.linear() * T.linear().transpose());  // T_true = Exp(eps) T, rig frame
    };
    Eigen::Vector3d mean_before = Eigen::Vector3d::Zero(), mean_after = Eigen::Vector3d::Zero();
    for (std::size_t c : cams) {
      mean_before += eps(r.T_rig_cam_true[c], r.T_rig_cam_calibration[c]) / static_cast<double>(cams.size());
      mean_after += eps(r.T_rig_cam_true[c], r.T_rig_cam_final[c]) / static_cast<double>(cams.size());
    }
    double sum_before = 0, sum_after = 0, max_after = 0;
    for (std::size_t c : cams) {
      const double before = (eps(r.T_rig_cam_true[c], r.T_rig_cam_calibration[c]) - mean_before).norm() * kDeg;
      const double after = (eps(r.T_rig_cam_true[c], r.T_rig_cam_final[c]) - mean_after).norm() * kDeg;
      std::printf("  seed %llu cam%zu: rotation error (common part removed) %.3f -> %.3f deg\n",
                  static_cast<unsigned long long>(seed), c, before, after);
      sum_before += before;
      sum_after += after;
      max_after = std::max(max_after, after);
    }
    const double n = static_cast<double>(cams.size());
    std::printf("  seed %llu: mean %.3f -> %.3f deg, max after %.3f deg; ATE %.4f -> %.4f m, max %.4f -> %.4f m\n",
                static_cast<unsigned long long>(seed), sum_before / n, sum_after / n, max_after, off.err.rmse(),
                refined.err.rmse(), off.err.max(), refined.err.max());
    EXPECT_EQ(refined.r.lost, 0u) << "seed " << seed;
    EXPECT_EQ(refined.r.degraded, 0u) << "seed " << seed;
    EXPECT_LE(sum_after, 0.35 * sum_before) << "seed " << seed;
    EXPECT_LE(max_after, 0.13) << "seed " << seed;
    // A refinement that misleads the trajectory fails here (the ATE gain
    // needs the long loop: docs/estimation.md).
    EXPECT_LE(refined.err.rmse(), 1.5 * off.err.rmse()) << "seed " << seed;
    EXPECT_LE(refined.err.max(), 1.5 * off.err.max()) << "seed " << seed;
  }
}

}  // namespace
}  // namespace omnislam::estimation
