// OptimiserNode in-process on synthetic SelectedFeatures with ground truth:
// poses and states, feedback, keyframes, MapPoints delta bookkeeping, bad
// input, loss and recovery, recalibration, determinism.
#include <gtest/gtest.h>

#include <cstdio>
#include <set>

#include <fmt/format.h>

#include "tests/optimiser/synthetic_selected.hpp"

namespace omnislam::optimiser {
namespace {

using namespace testing;

OptimiserNode make_node(const Sequence& s, RecordingSink& rec, OptimiserNode::Options o = {}) {
  OptimiserNode node(o, rec.sink());
  EXPECT_TRUE(node.set_rig(s.rig).ok());
  return node;
}

TEST(OptimiserNode, MetricPosesAgainstGroundTruthWithFeedbackAndKeyframes) {
  const Sequence s = make_sequence();
  RecordingSink rec;
  OptimiserNode node = make_node(s, rec);
  ASSERT_TRUE(node.ready());
  double max_t = 0, max_r = 0;
  std::uint64_t last_kf = 0;
  std::size_t keyframes = 0, obs_total = 0, mapped_kf_obs = 0;
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    auto out = node.on_selected(s.frames[k]);
    ASSERT_TRUE(out) << "frame " << k;
    const msg::RigPose& p = out->pose;
    ASSERT_EQ(p.state(), msg::TRACKING_METRIC) << "frame " << k;
    // The trace is carried through, plus the optimiser stage.
    EXPECT_EQ(p.trace().exposure_ns(), s.frames[k].trace().exposure_ns());
    EXPECT_EQ(p.trace().frame_seq(), k);
    ASSERT_EQ(p.trace().stages().size(), 2u);
    EXPECT_EQ(p.trace().stages()[0].stage().to_string(), "budget");
    EXPECT_EQ(p.trace().stages()[1].stage().to_string(), "optimiser");
    EXPECT_EQ(out->feedback.trace(), p.trace());
    const Eigen::Isometry3d T = pose_of(p);
    max_t = std::max(max_t, translation_error_m(T, s.T_world_rig[k]));
    max_r = std::max(max_r, rotation_error_rad(T, s.T_world_rig[k]));
    // Covariance: row-major, symmetric, positive on the diagonal after frame 0 (frame 0 is the gauge).
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) ASSERT_EQ(p.covariance()[6 * r + c], p.covariance()[6 * c + r]);
    if (k > 0) {
      for (int d = 0; d < 6; ++d) EXPECT_GT(p.covariance()[7 * d], 0.0) << "frame " << k;
      // Feedback adds up to the pose's counts; inlier ids are ids of this frame.
      std::uint32_t in = 0, outl = 0;
      for (const auto& c : out->feedback.cameras()) {
        in += c.inliers();
        outl += c.outliers();
        if (c.inliers() > 0) {
          EXPECT_LT(c.rms_residual_rad(), 3e-3f);
        }
      }
      EXPECT_EQ(in, out->feedback.inlier_ids().size());
      EXPECT_EQ(outl, out->feedback.outlier_ids().size());
      EXPECT_EQ(in, p.num_inliers());
      EXPECT_EQ(in + outl, p.num_observations());
      EXPECT_GT(p.num_inliers(), 100u);
      std::set<std::uint64_t> frame_ids;
      for (const auto& o : s.frames[k].observations()) frame_ids.insert(o.feature_id());
      for (auto id : out->feedback.inlier_ids()) EXPECT_TRUE(frame_ids.count(id));
    }
    EXPECT_EQ(out->feedback.cameras().size(), s.rig.cameras.size());
    EXPECT_EQ(p.is_keyframe(), out->keyframe.has_value());
    if (out->keyframe) {
      const msg::Keyframe& kf = *out->keyframe;
      EXPECT_GT(kf.keyframe_id(), last_kf);
      EXPECT_EQ(kf.keyframe_id(), last_kf + 1);
      last_kf = kf.keyframe_id();
      EXPECT_EQ(kf.T_world_rig(), p.T_world_rig());
      EXPECT_EQ(kf.trace(), p.trace());
      EXPECT_EQ(kf.observations().size(), s.frames[k].observations().size());
      for (const auto& o : kf.observations()) {
        const bool in_map = node.odometry()->map().count(o.feature_id()) > 0;
        EXPECT_EQ(o.map_point_id(), in_map ? map_point_id(o.feature_id()) : 0u);
        mapped_kf_obs += in_map;
      }
      ++keyframes;
    }
    obs_total += s.frames[k].observations().size();
  }
  std::printf("node: %zu frames, %.0f obs/frame, %zu keyframes; max error %.4f m, %.4f deg; odometry %.2f ms/frame\n",
              s.frames.size(), double(obs_total) / s.frames.size(), keyframes, max_t, max_r / kDeg,
              1e-3 * double(rec["optimise_us_total"]) / double(s.frames.size()));
  EXPECT_LT(max_t, 0.03);
  EXPECT_LT(max_r, 0.15 * kDeg);
  EXPECT_GE(keyframes, 3u);
  EXPECT_GT(mapped_kf_obs, 100u);
  EXPECT_EQ(rec["frames_in"], s.frames.size());
  EXPECT_EQ(rec["frames_out"], s.frames.size());
  EXPECT_EQ(rec["keyframes"], keyframes);
  EXPECT_EQ(rec["lost_frames"], 0u);
  EXPECT_EQ(rec["state_changes"], 1u);  // (start) -> METRIC
  EXPECT_TRUE(rec.warnings.empty()) << rec.warnings.front();
}

// Deltas applied to the first snapshot rebuild the node's map after every
// message; an independent run that publishes only full snapshots gives the
// same map at every version; LiDAR points are near the truth.
TEST(OptimiserNode, MapPointDeltasRebuildTheFullMap) {
  const Sequence s = make_sequence();
  RecordingSink rec_d, rec_f;
  OptimiserNode::Options od, of;
  od.map_snapshot_every = 8;
  of.map_snapshot_every = 1;
  OptimiserNode deltas = make_node(s, rec_d, od);
  OptimiserNode fulls = make_node(s, rec_f, of);
  std::map<std::uint64_t, msg::MapPoint> map_d, map_f;
  std::uint64_t last_version = 0;
  std::size_t n_full = 0, n_delta = 0, removed = 0, smaller = 0;
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    auto a = deltas.on_selected(s.frames[k]);
    auto b = fulls.on_selected(s.frames[k]);
    ASSERT_TRUE(a && b);
    ASSERT_EQ(a->map_points.has_value(), b->map_points.has_value()) << "frame " << k;
    EXPECT_EQ(a->pose.map_version(), b->pose.map_version());
    if (!a->map_points) {
      EXPECT_EQ(a->pose.map_version(), last_version);
      continue;
    }
    const msg::MapPoints& md = *a->map_points;
    ASSERT_TRUE(b->map_points->full_snapshot());
    if (last_version == 0) {
      EXPECT_TRUE(md.full_snapshot()) << "the first MapPoints must be a full snapshot";
    }
    EXPECT_GT(md.map_version(), last_version);
    EXPECT_EQ(md.map_version(), a->pose.map_version());
    EXPECT_EQ(md.map_version(), b->map_points->map_version());
    EXPECT_EQ(md.stamp_ns(), s.frames[k].trace().exposure_ns());
    last_version = md.map_version();
    (md.full_snapshot() ? n_full : n_delta)++;
    removed += md.removed_ids().size();
    apply_map_points(md, &map_d);
    apply_map_points(*b->map_points, &map_f);
    if (!md.full_snapshot() && md.points().size() < map_d.size()) ++smaller;
    // Against the node's map now, and against the full-snapshot run.
    const auto snap = deltas.map_snapshot();
    ASSERT_EQ(map_d.size(), snap.size()) << "frame " << k;
    ASSERT_EQ(map_d.size(), deltas.odometry()->map().size());
    for (const auto& p : snap) {
      auto it = map_d.find(p.id());
      ASSERT_NE(it, map_d.end()) << "frame " << k << ": point " << p.id() << " missing after the deltas";
      EXPECT_EQ(it->second, p) << "frame " << k << ": point " << p.id();
    }
    ASSERT_EQ(map_d.size(), map_f.size());
    for (const auto& [id, p] : map_f) EXPECT_EQ(map_d.at(id), p);
  }
  std::printf("map: %zu full snapshots, %zu deltas (%zu smaller than the map), %zu removals, %zu points at the end\n",
              n_full, n_delta, smaller, removed, map_d.size());
  EXPECT_GE(n_full, 2u);
  EXPECT_GT(n_delta, n_full);
  EXPECT_GT(smaller, 0u);
  EXPECT_EQ(rec_d["map_points"], map_d.size());
  // Published points: ids > 0, descriptors carried, LiDAR points near the truth.
  std::size_t lidar = 0, near = 0;
  for (const auto& [id, p] : map_d) {
    EXPECT_GT(id, 0u);
    const std::uint64_t fid = id == kMapPointIdOfFeatureZero ? 0 : id;
    EXPECT_EQ(p.descriptor(), descriptor_of(fid)) << "point " << id;
    if (!p.from_lidar()) continue;
    ++lidar;
    const Eigen::Vector3d truth = s.p_world[fid & ((1ULL << 56) - 1)];
    near += (Eigen::Vector3d(p.p_world().x(), p.p_world().y(), p.p_world().z()) - truth).norm() < 0.1;
  }
  EXPECT_GT(lidar, 50u);
  EXPECT_GT(near, lidar * 9 / 10);
}

TEST(OptimiserNode, SameInputGivesTheSameOutput) {
  const Sequence s = make_sequence({.frames = 25});
  RecordingSink r1, r2;
  OptimiserNode a = make_node(s, r1), b = make_node(s, r2);
  auto strip = [](msg::Trace t) {
    for (auto& st : t.stages()) st.stamp_ns(0);
    return t;
  };
  for (const auto& f : s.frames) {
    auto x = a.on_selected(f), y = b.on_selected(f);
    ASSERT_TRUE(x && y);
    x->pose.trace(strip(x->pose.trace()));
    y->pose.trace(strip(y->pose.trace()));
    x->feedback.trace(strip(x->feedback.trace()));
    y->feedback.trace(strip(y->feedback.trace()));
    EXPECT_EQ(x->pose, y->pose);
    EXPECT_EQ(x->feedback, y->feedback);
    EXPECT_EQ(x->map_points, y->map_points);
    ASSERT_EQ(x->keyframe.has_value(), y->keyframe.has_value());
    if (x->keyframe) {
      EXPECT_EQ(x->keyframe->observations(), y->keyframe->observations());
      EXPECT_EQ(x->keyframe->keyframe_id(), y->keyframe->keyframe_id());
    }
  }
}

TEST(OptimiserNode, BadInputIsDroppedCountedAndWarnedAndLaterFramesGoOn) {
  Sequence s = make_sequence({.frames = 20});
  auto& obs = s.frames[3].observations();
  ASSERT_GT(obs.size(), 20u);
  obs[0].camera_index(9);                                   // unknown camera
  obs[1].bearing_cam({std::nanf(""), 0.0f, 1.0f});          // NaN bearing
  obs[2].bearing_cam({0.0f, 0.0f, 2.0f});                   // not unit
  obs[3].depth_status(msg::DEPTH_OK);                        // sigma 0
  obs[3].range_m(5.0f);
  obs[3].range_sigma_m(0.0f);
  obs[4].depth_status(msg::DEPTH_OK);                        // negative range
  obs[4].range_m(-1.0f);
  obs[4].range_sigma_m(0.03f);
  obs.push_back(obs[10]);                                    // duplicate feature id
  const std::set<std::uint64_t> bad = {obs[0].feature_id(), obs[1].feature_id(), obs[2].feature_id(),
                                       obs[3].feature_id(), obs[4].feature_id()};
  RecordingSink rec;
  OptimiserNode none(OptimiserNode::Options{}, rec.sink());
  EXPECT_FALSE(none.on_selected(s.frames[0])) << "no rig yet";
  EXPECT_EQ(rec["no_calibration"], 1u);

  RecordingSink r;
  OptimiserNode node = make_node(s, r);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(node.on_selected(s.frames[k]));
  ASSERT_TRUE(r.warnings.empty());
  auto out = node.on_selected(s.frames[3]);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->pose.state(), msg::TRACKING_METRIC);
  EXPECT_EQ(r["rejected_unknown_camera"], 1u);
  EXPECT_EQ(r["rejected_nan_bearing"], 1u);
  EXPECT_EQ(r["rejected_non_unit_bearing"], 1u);
  EXPECT_EQ(r["rejected_bad_depth"], 2u);
  EXPECT_EQ(r["rejected_duplicate_feature"], 1u);
  EXPECT_EQ(r["ranges_beyond_max"], 0u);  // the node is the one check; the odometry only drops far ranges
  ASSERT_EQ(r.warnings.size(), 1u) << "one warning per frame";
  const std::string& w = r.warnings[0];
  EXPECT_NE(w.find("omnislam/budget/selected"), std::string::npos) << w;
  EXPECT_NE(w.find("6 of"), std::string::npos) << w;
  EXPECT_NE(w.find(fmt::format("{:#x}", obs[0].feature_id())), std::string::npos) << w;
  EXPECT_NE(w.find("camera_index 9"), std::string::npos) << w;
  EXPECT_NE(w.find("not finite"), std::string::npos) << w;
  for (auto id : out->feedback.inlier_ids()) EXPECT_FALSE(bad.count(id)) << id;
  for (auto id : out->feedback.outlier_ids()) EXPECT_FALSE(bad.count(id)) << id;

  // Duplicate and out-of-order stamps: no output, counted, warned.
  const std::size_t nw = r.warnings.size();
  EXPECT_FALSE(node.on_selected(s.frames[3]));
  EXPECT_EQ(r["duplicate_stamps"], 1u);
  EXPECT_FALSE(node.on_selected(s.frames[1]));
  EXPECT_EQ(r["out_of_order_stamps"], 1u);
  ASSERT_EQ(r.warnings.size(), nw + 2);
  EXPECT_NE(r.warnings[nw].find("equal to"), std::string::npos) << r.warnings[nw];
  EXPECT_NE(r.warnings[nw + 1].find("before"), std::string::npos) << r.warnings[nw + 1];
  // Later frames are processed normally.
  for (std::size_t k = 4; k < s.frames.size(); ++k) {
    auto o = node.on_selected(s.frames[k]);
    ASSERT_TRUE(o);
    EXPECT_EQ(o->pose.state(), msg::TRACKING_METRIC);
    EXPECT_LT(translation_error_m(pose_of(o->pose), s.T_world_rig[k]), 0.03);
  }
  EXPECT_EQ(r["frames_in"], s.frames.size() + 2);
  EXPECT_EQ(r["frames_out"], s.frames.size());
}

TEST(OptimiserNode, LostFramesStillGetPosesAndTheRecoveryIsReported) {
  Sequence s = make_sequence({.frames = 40});
  for (int k = 20; k < 25; ++k) s.frames[k].observations().clear();  // black-out
  RecordingSink r;
  OptimiserNode node = make_node(s, r);
  Eigen::Isometry3d prev = Eigen::Isometry3d::Identity();
  std::vector<std::string> notes;
  for (int k = 0; k < 40; ++k) {
    auto o = node.on_selected(s.frames[k]);
    ASSERT_TRUE(o) << "frame " << k;
    const Eigen::Isometry3d T = pose_of(o->pose);
    if (o->state_changed) notes.push_back(o->note);
    if (k >= 20 && k < 25) {
      EXPECT_EQ(o->pose.state(), msg::TRACKING_LOST) << "frame " << k;
      EXPECT_TRUE(o->feedback.inlier_ids().empty());
      EXPECT_GE(o->pose.covariance()[0], 1e3);  // not tracked: large
    } else if (k == 25) {
      EXPECT_EQ(o->pose.state(), msg::TRACKING_RELOCALISED);
    } else {
      EXPECT_EQ(o->pose.state(), msg::TRACKING_METRIC) << "frame " << k;
    }
    if (k < 20 || k >= 25) {
      EXPECT_LT(translation_error_m(T, s.T_world_rig[k]), 0.05) << "frame " << k;
    }
    // Continuous: no jump larger than a few frame steps, also through the loss.
    // While lost the pose is the odometry's prediction (today: the last
    // tracked pose held, plus at most one constant-velocity step), never a
    // reset of the world; after the loss it is back on the truth.
    if (k > 0 && k <= 25) {
      EXPECT_LT(translation_error_m(T, prev), k == 25 ? 0.25 * 7 : 0.3) << "frame " << k;
    }
    EXPECT_TRUE(T.matrix().allFinite());
    prev = T;
  }
  EXPECT_EQ(r["lost_frames"], 5u);
  EXPECT_EQ(r["recoveries"], 1u);
  EXPECT_EQ(r["frames_out"], 40u);
  ASSERT_EQ(notes.size(), 4u);  // start->METRIC, METRIC->LOST, LOST->RELOCALISED, RELOCALISED->METRIC
  EXPECT_NE(notes[1].find("METRIC -> LOST"), std::string::npos) << notes[1];
  EXPECT_NE(notes[2].find("LOST -> RELOCALISED"), std::string::npos) << notes[2];
  EXPECT_NE(notes[2].find("after 5 lost frames"), std::string::npos) << notes[2];
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("omnislam/rig/pose"), std::string::npos) << r.warnings[0];
}

TEST(OptimiserNode, WithoutLidarEveryFrameGetsAPoseThatIsNeverMetric) {
  const Sequence s = make_sequence({.frames = 8, .lidar_fraction = 0.0});
  RecordingSink r;
  OptimiserNode node = make_node(s, r);
  for (const auto& f : s.frames) {
    auto o = node.on_selected(f);
    ASSERT_TRUE(o);
    // INITIALISING until the two-view initialisation exists in fusion/estimation, then UP_TO_SCALE.
    EXPECT_TRUE(o->pose.state() == msg::TRACKING_INITIALISING || o->pose.state() == msg::TRACKING_UP_TO_SCALE)
        << o->pose.state();
  }
  EXPECT_EQ(r["frames_out"], s.frames.size());
  if (r["frames_tracked"] == 0) {
    ASSERT_EQ(r.warnings.size(), 1u) << "said once, not every frame";
    EXPECT_NE(r.warnings[0].find("cannot initialise metrically"), std::string::npos) << r.warnings[0];
  }
}

TEST(OptimiserNode, ANewCalibrationRestartsTheMapAndKeepsTheTrajectoryContinuous) {
  const Sequence s = make_sequence({.frames = 40});
  RecordingSink r;
  OptimiserNode node = make_node(s, r);
  std::uint64_t version = 0, kf = 0;
  double max_t_after = 0, max_r_after = 0;
  for (int k = 0; k < 40; ++k) {
    if (k == 15) {
      EXPECT_TRUE(node.set_rig(s.rig).ok());  // the same calibration again: map kept
      EXPECT_EQ(r["calibrations_unchanged"], 1u);
      EXPECT_EQ(r["map_restarts"], 0u);
    }
    if (k == 20) {
      Rig moved = s.rig;
      moved.cameras[0].T_rig_cam.translation().x() += 1e-4;  // re-calibrated: 0.1 mm
      EXPECT_TRUE(node.set_rig(moved).ok());
      EXPECT_EQ(r["map_restarts"], 1u);
      ASSERT_FALSE(r.warnings.empty());
      EXPECT_NE(r.warnings.back().find("the map restarts"), std::string::npos) << r.warnings.back();
    }
    auto o = node.on_selected(s.frames[k]);
    ASSERT_TRUE(o);
    EXPECT_EQ(o->pose.state(), msg::TRACKING_METRIC) << "frame " << k;
    EXPECT_GE(o->pose.map_version(), version);
    version = o->pose.map_version();
    if (o->keyframe) {
      EXPECT_GT(o->keyframe->keyframe_id(), kf);
      kf = o->keyframe->keyframe_id();
    }
    if (k == 20) {
      ASSERT_TRUE(o->map_points);
      EXPECT_TRUE(o->map_points->full_snapshot()) << "a restarted map starts with a full snapshot";
    }
    if (k >= 20) {
      max_t_after = std::max(max_t_after, translation_error_m(pose_of(o->pose), s.T_world_rig[k]));
      max_r_after = std::max(max_r_after, rotation_error_rad(pose_of(o->pose), s.T_world_rig[k]));
    }
    // The anchor (a constant-velocity prediction) adds a small constant offset after the restart.
    EXPECT_LT(translation_error_m(pose_of(o->pose), s.T_world_rig[k]), k < 20 ? 0.03 : 0.05) << "frame " << k;
    EXPECT_LT(rotation_error_rad(pose_of(o->pose), s.T_world_rig[k]), (k < 20 ? 0.15 : 0.3) * kDeg) << "frame " << k;
  }
  std::printf("after the map restart: max error %.4f m, %.4f deg\n", max_t_after, max_r_after / kDeg);
  // Map points stay in the published world (close to the truth).
  std::size_t near = 0, lidar = 0;
  for (const auto& p : node.map_snapshot()) {
    if (!p.from_lidar()) continue;
    ++lidar;
    const std::uint64_t fid = p.id() == kMapPointIdOfFeatureZero ? 0 : p.id();
    near += (Eigen::Vector3d(p.p_world().x(), p.p_world().y(), p.p_world().z()) - s.p_world[fid & ((1ULL << 56) - 1)])
                .norm() < 0.15;
  }
  EXPECT_GT(near, lidar * 9 / 10);
}

TEST(OptimiserNode, OptionsAreValidated) {
  OptimiserNode::Options o;
  o.map_snapshot_every = 0;
  EXPECT_NE(o.validate().message().find("optimiser.map_snapshot_every"), std::string::npos);
  o = {};
  o.odometry.min_tracking_inliers = 0;
  EXPECT_NE(o.validate().message().find("odometry."), std::string::npos) << o.validate().message();
  RecordingSink r;
  OptimiserNode node(o, r.sink());
  const Sequence s = make_sequence({.frames = 1});
  EXPECT_FALSE(node.set_rig(s.rig).ok());
  EXPECT_FALSE(node.ready());
  EXPECT_EQ(map_point_id(0), kMapPointIdOfFeatureZero);
  EXPECT_EQ(map_point_id(5), 5u);
}

}  // namespace
}  // namespace omnislam::optimiser
