// The fusion-level pipeline in-process (no DDS, no budget manager):
// sim::Sequence -> tracking::Tracker per camera -> depth::DepthRegistrar ->
// PanoramicOdometry, with the simulator's ground truth. The depth registrar
// gets the odometry's own poses (as it gets RigPose in the running system).
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

#include "common/eval/align.hpp"
#include "fusion/depth/depth_registrar.hpp"
#include "fusion/estimation/panoramic_odometry.hpp"
#include "fusion/sim/presets.hpp"
#include "fusion/sim/sequence.hpp"
#include "fusion/tracking/tracker.hpp"
#include "tests/support/sim_depth_scan.hpp"

namespace omnislam::estimation::test {

struct SimPipelineOptions {
  std::string preset = "ladybug5";
  double scale = 0.25;
  double duration_s = 3.0;
  double path_length_m = 300.0;  // the loop
  double speed_mps = 7.0;
  double corner_radius_m = 0.0;  // the loop's corners (0 = the default shape); small: sharp turn entries
  double camera_rate_hz = 10.0;  // = the LiDAR's rate (scan k goes with frame k)
  bool lidar = true;             // depth registration on; false: bearings only
  int quota_per_camera = 100;    // tracker quota (no budget manager): 6 x 100 = 600
  tracking::TrackerConfig tracker;  // default_quota is quota_per_camera's
  std::uint64_t seed = 1;
  sim::CalibrationError calibration_error;  // the estimator gets the perturbed calibration (off by default)
  OdometryOptions odometry;
  // Diagnostics (bench/estimation/bench_sim_oracle): replace what the
  // estimator is given by the simulator's truth for the same tracks. Each
  // track's surface point is ray-cast in the world at its first detection
  // (the tracker's bearing there, the true camera pose); later frames get
  // that point's exact bearing (oracle_bearings: the tracker's drift along
  // the track and its wrong tracks removed) and/or the exact distance to it
  // for the features the depth stage gave a range, with the depth stage's σ
  // (oracle_ranges: the LiDAR's range errors removed).
  bool oracle_bearings = false;
  bool oracle_ranges = false;
  // > 0: tracks whose tracker bearing is farther than this from the truth
  // [deg] are not given to the estimator in that frame (a perfect outlier
  // rejection: how much of the error the wrong tracks are).
  double oracle_drop_beyond_deg = 0.0;
  // > 0: tracks whose true point is nearer than this [m] are not given to
  // the estimator (what the near tracks, whose patches deform most between
  // frames, cost or bring).
  double oracle_drop_nearer_m = 0.0;
};

/// Tracker bearings against the track's true surface point, per frame and
/// camera (entry k * cameras + c):
/// how many tracks are > 1° off (wrong tracks: lost their point, or a
/// corner of two surfaces at different depths), and over the others the
/// sum of squared angles and the sum of signed yaws (about the world's up;
/// > 0: the tracker's bearing lies anticlockwise of the truth seen from
/// above). Filled in every run (the true bearings are computed whether they
/// are used or not).
struct BearingErrorStats {
  std::vector<double> sum_sq_rad2, sum_yaw_rad;
  std::vector<std::size_t> tracks, wrong_tracks;
  /// Over the run, by the track's age (frames tracked) in bins
  /// [0], [1], [2, 4), [4, 8), [8, 16), [16, 32), [32, ...): the same sums.
  static constexpr int kAgeBins = 7;
  static int age_bin(std::uint32_t age) {
    int b = 0;
    for (std::uint32_t a = age; a > 0 && b + 1 < kAgeBins; a >>= 1) ++b;
    return b;
  }
  std::array<double, kAgeBins> age_sum_sq_rad2{};
  std::array<std::vector<float>, kAgeBins> age_error_rad;  ///< every track's angle (the wrong ones too)
  /// Tracks after one frame (age 1), by the true distance of their point:
  /// [0, 5), [5, 10), [10, 20), [20, ...) m, and sky.
  static constexpr int kRangeBins = 5;
  static int range_bin(double range_m) {  // 0 = sky
    return range_m <= 0.0 ? 4 : range_m < 5.0 ? 0 : range_m < 10.0 ? 1 : range_m < 20.0 ? 2 : 3;
  }
  std::array<std::vector<float>, kRangeBins> one_frame_error_rad_by_range;
  std::array<std::size_t, kAgeBins> age_good{}, age_wrong{};
};

struct SimPipelineResult {
  std::vector<Eigen::Isometry3d> T_world_rig_gt;   // simulator world
  std::vector<Eigen::Isometry3d> T_world_rig_est;  // odometry world
  std::vector<TrackingStatus> status;
  std::vector<std::size_t> num_inliers, num_observations;
  std::size_t guard_fired = 0, degraded = 0;
  double path_length_m = 0.0;
  std::size_t frames = 0, tracked = 0, lost = 0, keyframes = 0, with_range = 0, features = 0;
  double odometry_ms = 0.0;  // wall time in PanoramicOdometry::process, total
  BearingErrorStats bearing_error;
  // The cameras' extrinsics: true (the simulator's), the calibration's (what
  // the estimator was given), and the estimator's at the end (refined when
  // odometry.extrinsics_refinement.enabled), with which cameras it refined.
  RigExtrinsics T_rig_cam_true, T_rig_cam_calibration, T_rig_cam_final;
  std::vector<bool> extrinsics_refined;
  std::vector<double> extrinsics_sigma_rad;  // ExtrinsicsRefiner::sigma_rad at the end
  bool ok = false;
  std::string error;
};

inline SimPipelineResult run_sim_pipeline(const SimPipelineOptions& po) {
  SimPipelineResult res;
  auto preset = sim::make_preset(po.preset, po.scale);
  if (!preset) return res.error = preset.message(), res;
  sim::SequenceOptions so;
  so.rig = *preset;
  so.duration_s = po.duration_s;
  so.path_length_m = po.path_length_m;
  so.speed_mps = po.speed_mps;
  so.trajectory_options.corner_radius_m = po.corner_radius_m;
  so.camera_rate_hz = po.camera_rate_hz;
  so.lidar_rate_hz = po.camera_rate_hz;
  so.seed = po.seed;
  so.calibration_error = po.calibration_error;
  auto seq = sim::Sequence::create(so);
  if (!seq) return res.error = seq.message(), res;
  // What the estimator knows: the calibration (the truth unless calibration_error).
  const Rig& rig = seq->calibration_rig();
  std::vector<tracking::Tracker> trackers;
  for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
    tracking::TrackerConfig tc = po.tracker;
    tc.default_quota = po.quota_per_camera;
    auto t = tracking::Tracker::create(rig.cameras[c].camera, static_cast<int>(c), tc);
    if (!t) return res.error = t.message(), res;
    trackers.push_back(std::move(*t));
  }
  std::unique_ptr<depth::DepthRegistrar> reg;
  if (po.lidar) {
    auto r = depth::DepthRegistrar::create(depth::DepthConfig{}, rig);
    if (!r) return res.error = r.message(), res;
    reg = std::move(*r);
  }
  auto odo = PanoramicOdometry::create(rig, po.odometry);
  if (!odo) return res.error = odo.message(), res;
  // Each track's true surface point (world), or its direction when it is on the sky.
  struct TruePoint {
    Eigen::Vector3d p_world;
    bool sky = false;
  };
  std::vector<std::unordered_map<std::uint64_t, TruePoint>> truth(rig.cameras.size());

  for (std::int64_t k = 0; k < seq->frame_count(); ++k) {
    const sim::Frame f = seq->frame(k, false);
    if (reg && k < seq->scan_count()) {
      if (k == 0) (void)reg->add_pose(f.stamp_ns, Eigen::Isometry3d::Identity());
      auto s = reg->add_scan(omnislam::test::to_depth_scan(seq->scan(k), static_cast<std::uint64_t>(k)));
      (void)s;  // a bad scan is counted by the registrar; the frame goes on
    }
    OdometryFrame of;
    of.stamp = f.stamp_ns;
    for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
      const sim::GrayImage& img = f.images[c];
      cv::Mat m(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data()));
      auto tf = trackers[c].process(m, f.stamp_ns);
      if (!tf) return res.error = tf.message(), res;
      // The truth of each track: its bearing and distance in this frame.
      const Eigen::Isometry3d& T_world_cam = f.T_world_cam[c];
      std::vector<Eigen::Vector3d> true_bearing(tf->features.size());
      std::vector<double> true_range_m(tf->features.size(), 0.0);
      std::vector<double> error_rad(tf->features.size(), 0.0);  // the tracker's bearing against the truth
      for (std::size_t i = 0; i < tf->features.size(); ++i) {
        const auto& x = tf->features[i];
        const Eigen::Vector3d b_trk = x.bearing_cam.cast<double>().normalized();
        auto it = truth[c].find(x.id);
        if (it == truth[c].end()) {
          const Eigen::Vector3d dir_world = T_world_cam.linear() * b_trk;
          sim::Hit hit;
          TruePoint tp;
          if (seq->world().raycast(T_world_cam.translation(), dir_world, &hit, 1000.0) && !hit.sky)
            tp.p_world = hit.p_world;
          else
            tp.p_world = dir_world, tp.sky = true;
          it = truth[c].emplace(x.id, tp).first;
        }
        const TruePoint& tp = it->second;
        const Eigen::Vector3d p_cam = tp.sky ? Eigen::Vector3d(T_world_cam.linear().transpose() * tp.p_world)
                                             : Eigen::Vector3d(T_world_cam.inverse() * tp.p_world);
        true_bearing[i] = p_cam.normalized();
        true_range_m[i] = tp.sky ? 0.0 : p_cam.norm();
      }
      {  // the tracker's bearings against the truth
        double sq = 0.0, yaw = 0.0;
        std::size_t wrong = 0;
        for (std::size_t i = 0; i < tf->features.size(); ++i) {
          const Eigen::Vector3d b_trk = T_world_cam.linear() * tf->features[i].bearing_cam.cast<double>().normalized();
          const Eigen::Vector3d b_gt = T_world_cam.linear() * true_bearing[i];
          const double a = error_rad[i] = std::atan2(b_gt.cross(b_trk).norm(), b_gt.dot(b_trk));
          const int bin = BearingErrorStats::age_bin(tf->features[i].age);
          res.bearing_error.age_error_rad[bin].push_back(static_cast<float>(a));
          if (tf->features[i].age == 1)
            res.bearing_error.one_frame_error_rad_by_range[BearingErrorStats::range_bin(true_range_m[i])].push_back(
                static_cast<float>(a));
          if (a > M_PI / 180.0) {
            ++wrong;
            ++res.bearing_error.age_wrong[bin];
            continue;
          }
          sq += a * a;
          res.bearing_error.age_sum_sq_rad2[bin] += a * a;
          ++res.bearing_error.age_good[bin];
          const double h = std::hypot(b_trk.x(), b_trk.y()) * std::hypot(b_gt.x(), b_gt.y());
          if (h > 1e-6) yaw += b_gt.cross(b_trk).z() / h;
        }
        res.bearing_error.sum_sq_rad2.push_back(sq);
        res.bearing_error.sum_yaw_rad.push_back(yaw);
        res.bearing_error.tracks.push_back(tf->features.size());
        res.bearing_error.wrong_tracks.push_back(wrong);
      }
      std::vector<Eigen::Vector3f> bearings;
      for (std::size_t i = 0; i < tf->features.size(); ++i)
        bearings.push_back(po.oracle_bearings ? Eigen::Vector3f(true_bearing[i].cast<float>())
                                              : tf->features[i].bearing_cam);
      std::vector<depth::FeatureDepth> depths;
      if (reg) {
        auto d = reg->register_features(static_cast<int>(c), f.stamp_ns, bearings);
        if (d) depths = d->depths;
      }
      for (std::size_t i = 0; i < tf->features.size(); ++i) {
        const auto& x = tf->features[i];
        if (po.oracle_drop_beyond_deg > 0.0 && error_rad[i] > po.oracle_drop_beyond_deg * M_PI / 180.0) continue;
        if (po.oracle_drop_nearer_m > 0.0 && true_range_m[i] > 0.0 && true_range_m[i] < po.oracle_drop_nearer_m) continue;
        FrameFeature ff;
        ff.feature_id = x.id;
        ff.camera_index = static_cast<std::uint32_t>(c);
        ff.bearing_cam = bearings[i].cast<double>().normalized();
        ff.has_descriptor = x.has_descriptor;
        ff.descriptor = x.descriptor;
        if (i < depths.size() && depths[i].status == depth::DepthStatus::kOk) {
          ff.range_m = po.oracle_ranges && true_range_m[i] > 0.0 ? true_range_m[i] : depths[i].range_m;
          ff.range_sigma_m = depths[i].sigma_m;
          ++res.with_range;
        }
        of.features.push_back(ff);
      }
    }
    res.features += of.features.size();
    const auto t0 = std::chrono::steady_clock::now();
    auto out = odo->process(of);
    res.odometry_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!out) return res.error = out.message(), res;
    if (reg) (void)reg->add_pose(f.stamp_ns, out->T_world_rig);
    if (k > 0) res.path_length_m += (f.T_world_rig.translation() - res.T_world_rig_gt.back().translation()).norm();
    res.T_world_rig_gt.push_back(f.T_world_rig);
    res.T_world_rig_est.push_back(out->T_world_rig);
    res.status.push_back(out->status);
    res.num_inliers.push_back(out->num_inliers);
    res.num_observations.push_back(out->num_observations);
    res.guard_fired += out->guard_fired;
    res.degraded += out->status == TrackingStatus::degraded;
    ++res.frames;
    res.tracked += out->status == TrackingStatus::tracking_metric ||
                   out->status == TrackingStatus::tracking_up_to_scale || out->status == TrackingStatus::relocalised;
    res.lost += out->status == TrackingStatus::lost;
    res.keyframes += out->is_keyframe;
  }
  for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
    res.T_rig_cam_true.push_back(seq->rig().rig.cameras[c].T_rig_cam);
    res.T_rig_cam_calibration.push_back(rig.cameras[c].T_rig_cam);
    res.T_rig_cam_final.push_back(odo->extrinsics()[c]);
    res.extrinsics_refined.push_back(odo->extrinsics_refiner().applied(c));
    res.extrinsics_sigma_rad.push_back(odo->extrinsics_refiner().sigma_rad(c));
  }
  res.ok = true;
  return res;
}

/// Per-frame position errors [m] of the frames with a pose estimate (not
/// initialising; frame index in `frame`), after aligning (Umeyama;
/// with_scale: Sim(3), else SE(3)). A short segment is nearly straight
/// (positions on a line: the roll about it is not fixed by positions), so
/// each pose also contributes the tips of its axes at 1 m (estimate: 1 m /
/// the path-length ratio, the scale guess); the errors are of the positions only.
struct AlignedErrors {
  std::vector<std::size_t> frame;
  std::vector<double> error_m;
  double scale = 1.0;
  double rmse() const;
  double max() const { return error_m.empty() ? 1e9 : *std::max_element(error_m.begin(), error_m.end()); }
  double median() const;
};

inline double AlignedErrors::rmse() const {
  if (error_m.empty()) return 1e9;
  double sq = 0.0;
  for (double e : error_m) sq += e * e;
  return std::sqrt(sq / static_cast<double>(error_m.size()));
}

inline double AlignedErrors::median() const {
  if (error_m.empty()) return 1e9;
  std::vector<double> e = error_m;
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return e[e.size() / 2];
}

inline AlignedErrors aligned_errors(const SimPipelineResult& r, bool with_scale) {
  AlignedErrors out;
  std::vector<Eigen::Isometry3d> ref, est;
  for (std::size_t k = 0; k < r.frames; ++k) {
    if (r.status[k] == TrackingStatus::initialising && k > 0) continue;
    ref.push_back(r.T_world_rig_gt[k]);
    est.push_back(r.T_world_rig_est[k]);
    out.frame.push_back(k);
  }
  double len_ref = 0, len_est = 0;
  for (std::size_t k = 1; k < ref.size(); ++k) {
    len_ref += (ref[k].translation() - ref[k - 1].translation()).norm();
    len_est += (est[k].translation() - est[k - 1].translation()).norm();
  }
  const double s_guess = with_scale && len_est > 0 ? len_ref / len_est : 1.0;
  std::vector<Eigen::Vector3d> p_ref, p_est;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    p_ref.push_back(ref[k].translation());
    p_est.push_back(est[k].translation());
    for (int a = 0; a < 3; ++a) {
      p_ref.push_back(ref[k] * Eigen::Vector3d(Eigen::Vector3d::Unit(a)));
      p_est.push_back(est[k] * Eigen::Vector3d(Eigen::Vector3d::Unit(a) / s_guess));
    }
  }
  const auto al = eval::umeyama(p_est, p_ref, with_scale);
  if (!al) return AlignedErrors{};
  out.scale = al->scale;
  for (std::size_t k = 0; k < ref.size(); ++k)
    out.error_m.push_back((al->apply(est[k].translation()) - ref[k].translation()).norm());
  return out;
}

/// What the drift over a run is made of, without alignment (both
/// trajectories relative to their frame 0, the estimator's world): position
/// error at the end and its largest, heading (yaw about the ground truth's
/// up) and tilt error at the end, and the path-length ratio estimate /
/// truth (scale drift: < 1 when the estimate is short).
struct DriftBreakdown {
  double final_position_error_m = 0, max_position_error_m = 0;
  double final_yaw_error_deg = 0, max_abs_yaw_error_deg = 0, final_tilt_error_deg = 0;
  double length_ratio = 1;  // estimated path / true path
};

inline DriftBreakdown drift_breakdown(const SimPipelineResult& r) {
  DriftBreakdown d;
  if (r.frames < 2) return d;
  const Eigen::Isometry3d T_gt0_inv = r.T_world_rig_gt[0].inverse(), T_est0_inv = r.T_world_rig_est[0].inverse();
  const Eigen::Vector3d up_rig0 = T_gt0_inv.linear() * Eigen::Vector3d::UnitZ();  // sim world z up
  double len_gt = 0, len_est = 0;
  for (std::size_t k = 0; k < r.frames; ++k) {
    const Eigen::Isometry3d G = T_gt0_inv * r.T_world_rig_gt[k], E = T_est0_inv * r.T_world_rig_est[k];
    if (k > 0) {
      len_gt += (r.T_world_rig_gt[k].translation() - r.T_world_rig_gt[k - 1].translation()).norm();
      len_est += (r.T_world_rig_est[k].translation() - r.T_world_rig_est[k - 1].translation()).norm();
    }
    const double e = (E.translation() - G.translation()).norm();
    d.max_position_error_m = std::max(d.max_position_error_m, e);
    // Rotation error in the frame-0 world: R_err = R_est R_gt^T; yaw about up, tilt the rest.
    const Eigen::AngleAxisd aa(E.linear() * G.linear().transpose());
    const Eigen::Vector3d w = aa.angle() * aa.axis();
    const double yaw_deg = w.dot(up_rig0) * 180.0 / M_PI;
    d.max_abs_yaw_error_deg = std::max(d.max_abs_yaw_error_deg, std::abs(yaw_deg));
    if (k + 1 == r.frames) {
      d.final_position_error_m = e;
      d.final_yaw_error_deg = yaw_deg;
      d.final_tilt_error_deg = (w - w.dot(up_rig0) * up_rig0).norm() * 180.0 / M_PI;
    }
  }
  d.length_ratio = len_gt > 0 ? len_est / len_gt : 1.0;
  return d;
}

/// ATE RMSE [m] after aligning (aligned_errors).
inline double ate_rmse(const SimPipelineResult& r, bool with_scale, double* scale = nullptr) {
  const AlignedErrors e = aligned_errors(r, with_scale);
  if (scale) *scale = e.scale;
  return e.rmse();
}

}  // namespace omnislam::estimation::test
