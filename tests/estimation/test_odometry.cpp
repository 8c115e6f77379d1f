// PanoramicOdometry on a synthetic smooth trajectory of a ladybug-like rig
// with LiDAR ranges on a fraction of the features: metric ATE against the
// ground truth (common/eval), no Sim(3) alignment needed.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <random>

#include <Eigen/Eigenvalues>

#include "common/eval/align.hpp"
#include "common/eval/metrics.hpp"
#include "fusion/estimation/panoramic_odometry.hpp"
#include "synthetic.hpp"

namespace omnislam::estimation {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Sequence {
  Rig rig;
  std::vector<Eigen::Isometry3d> T_world_rig;  // ground truth, frame 0 = identity
  std::vector<Eigen::Vector3d> points;         // ground truth, same world
  std::vector<OdometryFrame> frames;
  std::vector<std::vector<std::uint8_t>> is_outlier;  // per frame, per feature
  double path_length_m = 0.0;
};

struct SequenceConfig {
  int frames = 120;
  double step_m = 0.25;          // per frame (10 Hz: 2.5 m/s)
  double radius_m = 8.0;         // circular path
  int num_points = 900;
  double bearing_sigma_rad = 1e-3;
  double outlier_fraction = 0.1;
  double lidar_fraction = 0.3;   // of the points, deterministic by id
  double range_sigma_m = 0.03;
  double max_feature_distance_m = 15.0;
  std::uint64_t seed = 1;
  int jump_frame = -1;           // from this frame on, the rig is displaced by a sudden jump
  bool car_rig = false;          // the 2-camera car rig (3 m baseline) instead of the ladybug
  bool descriptors = false;      // each point a random ORB-like descriptor, 10 bits flipped per observation
};

Sequence make_sequence(const SequenceConfig& cfg) {
  Sequence s;
  s.rig = cfg.car_rig ? test::car_rig() : test::ladybug_rig();
  std::mt19937_64 rng(cfg.seed);
  // Ground truth in a scene frame, then re-expressed with frame 0 as world.
  std::vector<Eigen::Isometry3d> T_scene_rig;
  for (int k = 0; k < cfg.frames; ++k) {
    const double a = k * cfg.step_m / cfg.radius_m;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(cfg.radius_m * std::cos(a), cfg.radius_m * std::sin(a), 0.1 * std::sin(0.3 * k));
    const double yaw = a + M_PI / 2 + 0.1 * std::sin(0.17 * k);
    T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(2.0 * kDeg * std::sin(0.21 * k), Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(2.0 * kDeg * std::cos(0.13 * k), Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    if (cfg.jump_frame >= 0 && k >= cfg.jump_frame) {
      Eigen::Isometry3d J = Eigen::Isometry3d::Identity();  // 15 deg turn, 0.6 m sideways
      J.linear() = Eigen::AngleAxisd(15.0 * kDeg, Eigen::Vector3d(0.2, 0.1, 1.0).normalized()).toRotationMatrix();
      J.translation() = Eigen::Vector3d(0.1, 0.6, 0.0);
      T = T * J;
    }
    T_scene_rig.push_back(T);
  }
  const Eigen::Isometry3d T_world_scene = T_scene_rig[0].inverse();
  for (const auto& T : T_scene_rig) s.T_world_rig.push_back(T_world_scene * T);
  for (std::size_t k = 1; k < s.T_world_rig.size(); ++k)
    s.path_length_m += (s.T_world_rig[k].translation() - s.T_world_rig[k - 1].translation()).norm();

  std::uniform_real_distribution<double> ur(2.0, 2.0 * cfg.radius_m - 2.0), ua(0.0, 2.0 * M_PI), uz(-1.5, 4.0);
  for (int i = 0; i < cfg.num_points; ++i) {
    const double r = ur(rng), a = ua(rng);
    s.points.push_back(T_world_scene * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), uz(rng)));
  }

  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> nr(0.0, cfg.range_sigma_m);
  std::vector<std::array<std::uint8_t, 32>> point_descriptor(s.points.size());
  std::mt19937_64 drng(cfg.seed + 99);
  for (auto& d : point_descriptor)
    for (auto& byte : d) byte = static_cast<std::uint8_t>(drng());
  for (int k = 0; k < cfg.frames; ++k) {
    OdometryFrame f;
    f.stamp = 1'000'000'000LL + k * 100'000'000LL;
    std::vector<std::uint8_t> outl;
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      if ((s.points[i] - s.T_world_rig[k].translation()).norm() > cfg.max_feature_distance_m) continue;
      for (std::size_t c = 0; c < s.rig.cameras.size(); ++c) {
        Eigen::Vector3d b;
        if (!test::visible(s.rig, c, s.T_world_rig[k], s.points[i], &b)) continue;
        FrameFeature ff;
        ff.feature_id = (static_cast<std::uint64_t>(c) << 56) | i;
        ff.camera_index = static_cast<std::uint32_t>(c);
        if (cfg.descriptors) {
          ff.has_descriptor = true;
          ff.descriptor = point_descriptor[i];
          for (int b = 0; b < 10; ++b) {
            const auto bit = drng() % 256;
            ff.descriptor[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
          }
        }
        const bool outlier = u01(rng) < cfg.outlier_fraction;
        if (outlier) {
          ff.bearing_cam = test::add_bearing_noise(b, 5.0 * kDeg, rng);
        } else {
          ff.bearing_cam = test::add_bearing_noise(b, cfg.bearing_sigma_rad, rng);
        }
        if (static_cast<double>(i % 100) < 100.0 * cfg.lidar_fraction) {
          const Eigen::Vector3d centre = (s.T_world_rig[k] * s.rig.cameras[c].T_rig_cam).translation();
          ff.range_m = (s.points[i] - centre).norm() + nr(rng);
          ff.range_sigma_m = cfg.range_sigma_m;
        }
        f.features.push_back(ff);
        outl.push_back(outlier);
      }
    }
    s.frames.push_back(std::move(f));
    s.is_outlier.push_back(std::move(outl));
  }
  return s;
}

// Returns the estimated poses (for determinism checks). max_wrong_flag_fraction:
// of the outlier flags, the fraction allowed on good bearings.
std::vector<Eigen::Isometry3d> run_metric_sequence(const OdometryOptions& options, const char* label,
                                                   const SequenceConfig& cfg = {},
                                                   double max_wrong_flag_fraction = 0.1) {
  const Sequence s = make_sequence(cfg);
  auto odo = PanoramicOdometry::create(s.rig, options);
  EXPECT_TRUE(odo.ok()) << odo.message();
  if (!odo) return {};
  std::vector<Eigen::Isometry3d> est;
  std::size_t keyframes = 0, triangulated = 0, ransac = 0, obs_total = 0, wrong_outlier_flags = 0, outlier_flags = 0;
  std::size_t ba_started = 0, ba_applied = 0;
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    auto r = odo->process(s.frames[k]);
    EXPECT_TRUE(r.ok()) << r.message();
    if (!r) return {};
    EXPECT_TRUE(r->status == TrackingStatus::tracking_metric) << "frame " << k << ": " << to_string(r->status)
                                                              << " " << r->message;
    EXPECT_FALSE(r->guard_fired) << "frame " << k << ": the guard must not fire on a smooth drive: " << r->message;
    if (r->status != TrackingStatus::tracking_metric) return {};
    ba_started += r->ba_started;
    ba_applied += r->ba_applied;
    EXPECT_TRUE(!r->ba_applied || r->is_keyframe);
    EXPECT_TRUE(r->metric);
    EXPECT_TRUE(r->covariance.allFinite());
    if (k > 0) {
      EXPECT_GT(r->covariance.eigenvalues().real().minCoeff(), 0.0);
      // The feedback: per-camera counts add up.
      std::size_t in = 0, outc = 0;
      for (const auto& c : r->cameras) {
        in += c.inliers;
        outc += c.outliers;
        if (c.inliers > 0) {
          EXPECT_LT(c.rms_residual_rad, 3.0 * cfg.bearing_sigma_rad);
        }
      }
      EXPECT_EQ(in, r->inlier_ids.size());
      EXPECT_EQ(outc, r->outlier_ids.size());
      EXPECT_EQ(in + outc, r->num_observations);
    }
    // Outlier ids are true outliers (bad bearings) or bad map points.
    std::unordered_map<std::uint64_t, bool> truth;
    for (std::size_t j = 0; j < s.frames[k].features.size(); ++j)
      truth[s.frames[k].features[j].feature_id] = s.is_outlier[k][j];
    for (auto id : r->outlier_ids) {
      ++outlier_flags;
      wrong_outlier_flags += !truth[id];
    }
    keyframes += r->is_keyframe;
    triangulated += r->new_points_triangulated;
    ransac += r->used_ransac;
    obs_total += r->num_observations;
    est.push_back(r->T_world_rig);
  }

  const auto ate = eval::compute_statistics(eval::ape_errors(s.T_world_rig, est, eval::PoseRelation::translation));
  const auto are = eval::compute_statistics(eval::ape_errors(s.T_world_rig, est, eval::PoseRelation::rotation_deg));
  EXPECT_TRUE(ate.ok() && are.ok());
  if (!ate || !are) return {};
  std::vector<Eigen::Vector3d> p_ref, p_est;
  for (std::size_t k = 0; k < est.size(); ++k) {
    p_ref.push_back(s.T_world_rig[k].translation());
    p_est.push_back(est[k].translation());
  }
  const auto sim3 = eval::umeyama(p_est, p_ref, true);
  EXPECT_TRUE(sim3.ok());
  if (!sim3) return {};
  // Triangulated map points against the truth.
  std::vector<double> tri_err;
  for (const auto& [id, mp] : odo->map())
    if (!mp.from_lidar) tri_err.push_back((mp.p_world - s.points[id & ((1ULL << 56) - 1)]).norm());
  std::sort(tri_err.begin(), tri_err.end());
  const double tri_median = tri_err.empty() ? 1e9 : tri_err[tri_err.size() / 2];

  std::printf("odometry (%s): %zu frames, %.1f m path, %.0f obs/frame, %zu keyframes, %zu RANSAC frames, %zu triangulated\n",
              label, est.size(), s.path_length_m, double(obs_total) / est.size(), keyframes, ransac, triangulated);
  std::printf("  ATE (no alignment): RMSE %.4f m, max %.4f m; rotation RMSE %.4f deg; Sim(3) scale %.5f\n",
              ate->rmse, ate->max, are->rmse, sim3->scale);
  std::printf("  triangulated map points in the map: %zu, median error %.3f m; outlier flags %zu (%zu on good bearings)\n",
              tri_err.size(), tri_median, outlier_flags, wrong_outlier_flags);

  EXPECT_LT(ate->rmse, 0.05);   // 5 cm over a 30 m path, metric without alignment
  EXPECT_LT(are->rmse, 0.2);    // degrees
  EXPECT_NEAR(sim3->scale, 1.0, 0.005);
  EXPECT_GT(keyframes, 2u);
  EXPECT_LT(keyframes, est.size() / 2);
  EXPECT_GT(triangulated, 50u);
  EXPECT_LT(tri_median, 0.1);
  // Outlier ids go to the budget manager: most must be bad bearings (the
  // rest: points still converging or culled).
  EXPECT_LT(double(wrong_outlier_flags), max_wrong_flag_fraction * double(outlier_flags) + 1.0);
  if (options.local_ba_keyframes >= 2) {
    std::printf("  local BA: started %zu, applied %zu\n", ba_started, ba_applied);
    EXPECT_GT(ba_started, keyframes / 2);
    // Asynchronous: each started BA is applied at the next keyframe.
    EXPECT_GE(ba_applied + (options.local_ba_async ? 1 : 0), ba_started);
  } else {
    EXPECT_EQ(ba_started + ba_applied, 0u);
  }
  return est;
}

TEST(PanoramicOdometry, MetricTrajectoryWithLidarOnAFractionOfTheFeatures) {
  run_metric_sequence(OdometryOptions{}, "tracking only");
}

// About 600 observations per frame (the budget manager's default budget)
// instead of ~2400: fewer points in the scene.
TEST(PanoramicOdometry, MetricTrajectoryWithABudgetOfAbout600Observations) {
  SequenceConfig cfg;
  cfg.num_points = 230;
  run_metric_sequence(OdometryOptions{}, "ladybug, ~600 obs/frame", cfg);
}

// Two fisheyes 3 m apart: the multi-centre model end to end.
TEST(PanoramicOdometry, MetricTrajectoryOnTheCarRig) {
  SequenceConfig cfg;
  cfg.car_rig = true;
  cfg.max_feature_distance_m = 25.0;
  run_metric_sequence(OdometryOptions{}, "car rig", cfg);
}

// Asynchronous BA (the worker's result applied at the next keyframe). Its
// points jump at each apply while the poses between were tracked on the
// previous map: ~12 % of the outlier flags land on good bearings (vs ~8 %
// synchronous, ~4 % without BA), so the flag bound is 15 % here.
TEST(PanoramicOdometry, MetricTrajectoryWithLocalBundleAdjustment) {
  SequenceConfig cfg;
  cfg.num_points = 230;
  OdometryOptions o;
  o.local_ba_keyframes = 5;
  ASSERT_TRUE(o.local_ba_async);
  const auto a = run_metric_sequence(o, "ladybug, ~600 obs/frame, async local BA over 5 keyframes", cfg, 0.15);
  // Deterministic: a second run gives bit-identical poses whatever the
  // worker's timing.
  const auto b = run_metric_sequence(o, "same, second run", cfg, 0.15);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (std::size_t k = 0; k < a.size(); ++k) ASSERT_TRUE(a[k].matrix() == b[k].matrix()) << "frame " << k;
}

TEST(PanoramicOdometry, MetricTrajectoryWithSynchronousLocalBundleAdjustment) {
  SequenceConfig cfg;
  cfg.num_points = 230;
  OdometryOptions o;
  o.local_ba_keyframes = 5;
  o.local_ba_async = false;
  run_metric_sequence(o, "ladybug, ~600 obs/frame, synchronous local BA over 5 keyframes", cfg);
}

// Without LiDAR: the two-view initialisation, then tracking up to scale.
// Judged by the ATE after Sim(3) alignment (the scale is unobservable).
TEST(PanoramicOdometry, WithoutLidarItInitialisesFromTwoViewsAndTracksUpToScale) {
  SequenceConfig cfg;
  cfg.lidar_fraction = 0.0;
  const Sequence s = make_sequence(cfg);
  auto odo = PanoramicOdometry::create(s.rig);
  ASSERT_TRUE(odo.ok());
  std::vector<Eigen::Vector3d> p_ref, p_est;
  int init_frame = -1;
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    auto r = odo->process(s.frames[k]);
    ASSERT_TRUE(r.ok());
    if (init_frame < 0 && r->status == TrackingStatus::initialising) {
      EXPECT_FALSE(r->metric);
      EXPECT_NE(r->message.find("cannot initialise metrically"), std::string::npos) << r->message;
      if (k == 0) {
        // The reference view of the two-view initialisation.
        p_ref.push_back(s.T_world_rig[k].translation());
        p_est.push_back(Eigen::Vector3d::Zero());
      }
      continue;
    }
    if (init_frame < 0) init_frame = static_cast<int>(k);
    ASSERT_EQ(r->status, TrackingStatus::tracking_up_to_scale) << "frame " << k << ": " << r->message;
    EXPECT_FALSE(r->metric);
    p_ref.push_back(s.T_world_rig[k].translation());
    p_est.push_back(r->T_world_rig.translation());
  }
  ASSERT_GT(init_frame, 0);
  EXPECT_LT(init_frame, 15);
  EXPECT_TRUE(odo->initialised());
  const auto sim3 = eval::umeyama(p_est, p_ref, true);
  ASSERT_TRUE(sim3.ok());
  double sq = 0.0;
  for (std::size_t k = 0; k < p_est.size(); ++k) sq += (sim3->apply(p_est[k]) - p_ref[k]).squaredNorm();
  const double rmse = std::sqrt(sq / p_est.size());
  const double path = s.path_length_m;
  std::printf("odometry without LiDAR: initialised at frame %d, %zu frames, path %.1f m, ATE after Sim(3) %.4f m "
              "(%.3f %% of the path), scale %.3f\n",
              init_frame, p_est.size(), path, rmse, 100.0 * rmse / path, sim3->scale);
  EXPECT_LT(rmse, 0.005 * path);  // the bound: 0.5 % of the path length
}

TEST(PanoramicOdometry, APoorPredictionTriggersRansacAndABlackoutRecovers) {
  SequenceConfig cfg;
  cfg.frames = 40;
  cfg.jump_frame = 30;
  Sequence s = make_sequence(cfg);
  // Frames 20..24: a black-out (no features at all); frame 30 onwards the
  // rig jumps (a 15 deg turn, 0.6 m), which the constant-velocity
  // prediction cannot follow.
  for (int k = 20; k < 25; ++k) s.frames[k].features.clear();
  auto odo = PanoramicOdometry::create(s.rig);
  ASSERT_TRUE(odo.ok());
  bool saw_lost = false, saw_relocalised = false;
  for (int k = 0; k < cfg.frames; ++k) {
    auto r = odo->process(s.frames[k]);
    ASSERT_TRUE(r.ok());
    if (k >= 20 && k < 25) {
      EXPECT_EQ(r->status, TrackingStatus::lost);
      saw_lost = true;
      continue;
    }
    if (k == 25) {
      EXPECT_EQ(r->status, TrackingStatus::relocalised) << r->message;
      EXPECT_TRUE(r->used_ransac);
      saw_relocalised = true;
    }
    if (k == 30) {
      EXPECT_TRUE(r->used_ransac) << "the jump must trigger RANSAC";
      // A real jump seen by most associations: the guard checks and accepts it.
      EXPECT_TRUE(r->guard_fired);
      EXPECT_EQ(r->status, TrackingStatus::tracking_metric) << r->message;
    }
    ASSERT_NE(r->status, TrackingStatus::lost) << "frame " << k << ": " << r->message;
    EXPECT_LT(translation_error_m(r->T_world_rig, s.T_world_rig[k]), 0.05) << "frame " << k;
    EXPECT_LT(rotation_error_rad(r->T_world_rig, s.T_world_rig[k]), 0.2 * kDeg) << "frame " << k;
  }
  EXPECT_TRUE(saw_lost && saw_relocalised);
}

// A 2 s black-out of every camera (20 frames at 10 Hz): the odometry keeps
// publishing (lost, pose extrapolated with the last velocity), then
// recovers: with the feature ids kept, by RANSAC against the local map;
// with new ids (a tracker restart), by re-initialising from the LiDAR
// ranges at the extrapolated pose. Bound after the black-out: 5 cm / 0.2 deg
// with the old ids (relocalised against the map: no drift added); with new
// ids the extrapolation error over 2 s carries over (see below).
TEST(PanoramicOdometry, ATwoSecondBlackoutRecovers) {
  for (const bool new_ids : {false, true}) {
    SequenceConfig cfg;
    cfg.frames = 70;
    cfg.num_points = 400;
    Sequence s = make_sequence(cfg);
    const int b0 = 25, b1 = 45;
    for (int k = b0; k < b1; ++k) s.frames[k].features.clear();
    if (new_ids)
      for (int k = b1; k < cfg.frames; ++k)
        for (auto& f : s.frames[k].features) f.feature_id += 1ULL << 62;  // same point, new id (bits 56.. hold the camera)
    auto odo = PanoramicOdometry::create(s.rig);
    ASSERT_TRUE(odo.ok());
    int recovered_at = -1;
    double err_first = 0, rot_first = 0, err_max = 0, rot_max = 0;
    for (int k = 0; k < cfg.frames; ++k) {
      auto r = odo->process(s.frames[k]);
      ASSERT_TRUE(r.ok()) << r.message();
      EXPECT_TRUE(r->T_world_rig.matrix().allFinite());
      if (k >= b0 && k < b1) {
        EXPECT_EQ(r->status, TrackingStatus::lost) << "frame " << k;
        continue;
      }
      if (k < b0) continue;
      const bool recovered = new_ids ? r->status == TrackingStatus::degraded : r->status == TrackingStatus::relocalised;
      if (recovered_at < 0 && recovered) {
        recovered_at = k;
        err_first = translation_error_m(r->T_world_rig, s.T_world_rig[k]);
        rot_first = rotation_error_rad(r->T_world_rig, s.T_world_rig[k]);
        std::printf("black-out 2 s (%s ids): recovered at frame %d (%d after): %s\n", new_ids ? "new" : "same", k,
                    k - b1, r->message.c_str());
      }
      if (recovered_at < 0) continue;
      const double err = translation_error_m(r->T_world_rig, s.T_world_rig[k]);
      const double rot = rotation_error_rad(r->T_world_rig, s.T_world_rig[k]);
      if (!new_ids && k > recovered_at) {
        EXPECT_EQ(r->status, TrackingStatus::tracking_metric) << "frame " << k << " " << r->message;
      }
      if (new_ids) {
        // On the re-initialised map every pose is degraded (never published
        // as good while metres off), and its covariance covers the error:
        // the error within 3 sigma of the position / rotation block.
        EXPECT_EQ(r->status, TrackingStatus::degraded) << "frame " << k << " " << r->message;
        EXPECT_NE(r->message.find("re-initialised"), std::string::npos) << r->message;
        const double sigma_m = std::sqrt(r->covariance.topLeftCorner<3, 3>().trace());
        const double sigma_rad = std::sqrt(r->covariance.bottomRightCorner<3, 3>().trace());
        EXPECT_LT(err, 3.0 * sigma_m) << "frame " << k;
        EXPECT_LT(rot, 3.0 * sigma_rad) << "frame " << k;
        // ... and not absurdly: within 10x of the error it stands for.
        EXPECT_LT(sigma_m, 10.0 * std::max(err, 0.1)) << "frame " << k;
        if (k == recovered_at)
          std::printf("  at recovery: sigma %.2f m / %.1f deg for an error of %.2f m / %.1f deg\n", sigma_m,
                      sigma_rad / kDeg, err, rot / kDeg);
      }
      err_max = std::max(err_max, err);
      rot_max = std::max(rot_max, rot);
    }
    std::printf("  after recovery: error at recovery %.3f m / %.3f deg, max after %.3f m / %.3f deg\n", err_first,
                rot_first / kDeg, err_max, rot_max / kDeg);
    ASSERT_GE(recovered_at, b1);
    EXPECT_LE(recovered_at, b1 + (new_ids ? 3 : 0));
    if (!new_ids) {
      EXPECT_LT(err_max, 0.05);
      EXPECT_LT(rot_max, 0.2 * kDeg);
    } else {
      // The new map inherits the extrapolation's error at frame b1 (the path
      // curves and its yaw oscillates: 2 s of constant velocity miss by
      // 0.73 m and 24 deg), and the heading error then turns into
      // a position error growing with the distance travelled. Measured:
      // 0.73 m / 24 deg at the recovery, 3.0 m at most over the next 2.5 s.
      // Honest bounds, not the wish: re-finding the old points by
      // descriptor would relocalise against the old map instead.
      EXPECT_LT(err_first, 1.0);
      EXPECT_LT(err_max, 4.0);
      EXPECT_LT(rot_max, 30.0 * kDeg);
    }
  }
}

// A tracker restart: from frame 30 on every feature has a new id (same
// points). Associations by id are gone; the ORB descriptors re-find the map
// points within the search window around the prediction and tracking goes
// on without a loss. Without re-finding the same frame is lost (the test
// can fail).
TEST(PanoramicOdometry, MapPointsAreRefoundByDescriptorWhenIdsChange) {
  SequenceConfig cfg;
  cfg.frames = 45;
  cfg.num_points = 400;
  cfg.descriptors = true;
  Sequence s = make_sequence(cfg);
  const int change = 30;
  for (int k = change; k < cfg.frames; ++k)
    for (auto& f : s.frames[k].features) f.feature_id += 1ULL << 62;
  for (const bool refind : {true, false}) {
    OdometryOptions o;
    o.refind = refind;
    o.reinit_lost_frames = 0;  // isolate the re-finding from the LiDAR re-initialisation
    auto odo = PanoramicOdometry::create(s.rig, o);
    ASSERT_TRUE(odo.ok());
    std::size_t refound_at_change = 0, obs_before = 0;
    double err_max = 0;
    for (int k = 0; k < cfg.frames; ++k) {
      auto r = odo->process(s.frames[k]);
      ASSERT_TRUE(r.ok());
      if (k == change - 1) obs_before = r->num_observations;
      if (k == change) {
        refound_at_change = r->refound;
        std::printf("ids changed (refind %s): frame %d: %zu re-found (%zu associated the frame before), status %s, "
                    "%zu inliers\n",
                    refind ? "on" : "off", k, r->refound, obs_before, to_string(r->status), r->num_inliers);
        if (!refind) {
          EXPECT_EQ(r->status, TrackingStatus::lost);
          break;
        }
      }
      // Before the change re-finding happens too: a point lost by one
      // camera's track and seen by another camera (another id); it must be
      // the same point (checked on the map below).
      ASSERT_EQ(r->status, TrackingStatus::tracking_metric) << "frame " << k << " " << r->message;
      err_max = std::max(err_max, translation_error_m(r->T_world_rig, s.T_world_rig[k]));
    }
    if (refind) {
      EXPECT_GT(refound_at_change, obs_before / 2);
      EXPECT_LT(err_max, 0.05);
      // Re-keyed map points sit on the point their (new) id observes.
      std::size_t wrong = 0, total = 0;
      for (const auto& [id, mp] : odo->map()) {
        ++total;
        wrong += (mp.p_world - s.points[id & ((1ULL << 56) - 1)]).norm() > 0.5;
      }
      std::printf("  map: %zu points, %zu more than 0.5 m from the point of their id\n", total, wrong);
      EXPECT_LT(wrong, total / 50 + 1);
    }
  }
}

// The pose guard on a frame where most associations are wrong (80 % of the
// bearings replaced by random directions, ids kept): the guard fires, and
// the frame is either published degraded (inflated covariance, not
// tracking) or, if the re-solve confirmed it, right. Without the guard the
// same frame is accepted as tracking_metric (the test can fail). The
// frames after track again.
TEST(PanoramicOdometry, TheGuardCatchesAFrameOfMostlyWrongAssociations) {
  SequenceConfig cfg;
  cfg.frames = 30;
  Sequence s = make_sequence(cfg);
  const int bad = 20;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (auto& f : s.frames[bad].features)
    if (u01(rng) < 0.8) f.bearing_cam = Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized();
  for (const bool guard : {true, false}) {
    OdometryOptions o;
    o.guard = guard;
    auto odo = PanoramicOdometry::create(s.rig, o);
    ASSERT_TRUE(odo.ok());
    for (int k = 0; k < cfg.frames; ++k) {
      auto r = odo->process(s.frames[k]);
      ASSERT_TRUE(r.ok());
      const double err = translation_error_m(r->T_world_rig, s.T_world_rig[k]);
      if (k == bad) {
        std::printf("guard %s: frame %d: %s, %zu of %zu inliers, error %.3f m; %s\n", guard ? "on" : "off", k,
                    to_string(r->status), r->num_inliers, r->num_observations, err, r->message.c_str());
        if (!guard) {
          EXPECT_EQ(r->status, TrackingStatus::tracking_metric) << "without the guard the frame is accepted";
          break;
        }
        EXPECT_TRUE(r->guard_fired);
        EXPECT_EQ(r->status, TrackingStatus::degraded) << "20 % inliers must not be published as tracking";
        EXPECT_GT(r->covariance(0, 0), 100.0 * 1e-6);
        EXPECT_FALSE(r->is_keyframe);
        EXPECT_EQ(r->new_points_lidar + r->new_points_triangulated, 0u) << "a degraded pose is not mapped";
        continue;
      }
      ASSERT_EQ(r->status, TrackingStatus::tracking_metric) << "frame " << k << ": " << r->message;
      EXPECT_LT(err, 0.05) << "frame " << k;
    }
  }
}

// A one-frame false pose: 40 % of the bearings of frame 20 agree with a pose
// 1 m to the side and 0.25 rad off, 45 % are random, 15 % agree with the
// truth. The solver follows the consistent 40 %; the jump gate catches it
// (1 m in 0.1 s) and, with less than guard_jump_min_inlier_ratio support,
// the frame is degraded (or right).
TEST(PanoramicOdometry, TheGuardCatchesAJumpAgainstTheMotionModel) {
  SequenceConfig cfg;
  cfg.frames = 30;
  Sequence s = make_sequence(cfg);
  const int bad = 20;
  Eigen::Isometry3d J = Eigen::Isometry3d::Identity();
  J.linear() = Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  J.translation() = Eigen::Vector3d(0.0, 1.0, 0.0);
  const Eigen::Isometry3d T_false = s.T_world_rig[bad] * J;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::size_t moved = 0;
  for (auto& f : s.frames[bad].features) {
    const std::uint64_t i = f.feature_id & ((1ULL << 56) - 1);
    const Eigen::Isometry3d T_cam_world = (T_false * s.rig.cameras[f.camera_index].T_rig_cam).inverse();
    const Eigen::Vector3d b = (T_cam_world * s.points[i]).normalized();
    const double x = u01(rng);
    if (x < 0.4) {
      f.bearing_cam = b;
      ++moved;
    } else if (x < 0.85) {
      f.bearing_cam = Eigen::Vector3d(u01(rng) - 0.5, u01(rng) - 0.5, u01(rng) - 0.5).normalized();
    }
    if (x < 0.85) f.range_m.reset();
  }
  auto odo = PanoramicOdometry::create(s.rig);
  ASSERT_TRUE(odo.ok());
  for (int k = 0; k <= bad + 3; ++k) {
    auto r = odo->process(s.frames[k]);
    ASSERT_TRUE(r.ok());
    const double err = translation_error_m(r->T_world_rig, s.T_world_rig[k]);
    if (k == bad) {
      std::printf("false majority (%zu of %zu bearings): %s, %zu of %zu inliers, error %.3f m; %s\n", moved,
                  s.frames[bad].features.size(), to_string(r->status), r->num_inliers, r->num_observations, err,
                  r->message.c_str());
      EXPECT_TRUE(r->guard_fired);
      EXPECT_TRUE(r->status == TrackingStatus::degraded || err < 0.05) << to_string(r->status) << ", error " << err;
      continue;
    }
    ASSERT_EQ(r->status, TrackingStatus::tracking_metric) << "frame " << k << ": " << r->message;
    EXPECT_LT(err, 0.05) << "frame " << k;
  }
}

// The odometry does not re-check its input (the node validates each
// message once; FrameFeature's preconditions are asserted): what it drops
// by setting is a range beyond max_range_m, counted. A frame whose stamp is
// not after the previous one is an error.
TEST(PanoramicOdometry, FarRangesAreDroppedAndDuplicateStampsRejected) {
  SequenceConfig cfg;
  cfg.frames = 3;
  Sequence s = make_sequence(cfg);
  auto odo = PanoramicOdometry::create(s.rig);
  ASSERT_TRUE(odo.ok());
  ASSERT_TRUE(odo->process(s.frames[0]).ok());
  {
    auto odo2 = PanoramicOdometry::create(s.rig);
    ASSERT_TRUE(odo2.ok());
    ASSERT_TRUE(odo2->process(s.frames[0]).ok());
    auto f = s.frames[1];
    ASSERT_GT(f.features.size(), 10u);
    f.features[3].range_m = 1e4, f.features[3].range_sigma_m = 0.1;  // > max_range_m (200 m)
    f.features[4].range_m = 250.0, f.features[4].range_sigma_m = 0.1;
    auto r2 = odo2->process(f);
    ASSERT_TRUE(r2.ok());
    EXPECT_EQ(r2->ranges_beyond_max, 2u);
    EXPECT_EQ(r2->status, TrackingStatus::tracking_metric);
  }
  ASSERT_TRUE(odo->process(s.frames[1]).ok());
  auto dup = s.frames[2];
  dup.stamp = s.frames[1].stamp;
  auto e = odo->process(dup);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.message().find("frame.stamp"), std::string::npos);
  EXPECT_TRUE(odo->process(s.frames[2]).ok());

  OdometryOptions bad;
  bad.keyframe_inlier_ratio = 0.0;
  EXPECT_NE(PanoramicOdometry::create(s.rig, bad).message().find("odometry.keyframe_inlier_ratio"), std::string::npos);
  bad = {};
  bad.guard_min_inlier_ratio = 1.0;
  EXPECT_NE(PanoramicOdometry::create(s.rig, bad).message().find("odometry.guard_min_inlier_ratio"), std::string::npos);
  bad = {};
  bad.guard_covariance_inflation = 0.5;
  EXPECT_NE(PanoramicOdometry::create(s.rig, bad).message().find("odometry.guard_covariance_inflation"),
            std::string::npos);
  bad = {};
  bad.pose.bearing_sigma_rad = -1.0;
  EXPECT_NE(PanoramicOdometry::create(s.rig, bad).message().find("odometry.pose_optimizer.bearing_sigma_rad"),
            std::string::npos);
  EXPECT_FALSE(PanoramicOdometry::create(Rig{}).ok());
}

}  // namespace
}  // namespace omnislam::estimation
