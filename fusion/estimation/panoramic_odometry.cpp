#include "fusion/estimation/panoramic_odometry.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <cmath>
#include <thread>
#include <unordered_set>

#include <Eigen/Eigenvalues>

#include "common/geometry/bearing_ransac.hpp"

namespace omnislam::estimation {

const char* to_string(TrackingStatus status) {
  switch (status) {
    case TrackingStatus::initialising: return "initialising";
    case TrackingStatus::tracking_metric: return "tracking_metric";
    case TrackingStatus::tracking_up_to_scale: return "tracking_up_to_scale";
    case TrackingStatus::lost: return "lost";
    case TrackingStatus::relocalised: return "relocalised";
  }
  return "?";
}

struct PanoramicOdometry::BaJob {
  RigExtrinsics T_rig_cam;
  LocalBaOptions options;
  std::vector<BaKeyframe> kfs;  // optimised in place
  std::vector<TimeNs> kf_stamps;
  std::vector<BaPoint> pts;     // optimised in place
  std::vector<Eigen::Vector3d> p_snapshot;
  std::vector<std::uint64_t> point_ids;
  std::vector<BaObservation> obs;
  std::unordered_set<std::uint64_t> ids_at_snapshot;
  Eigen::Isometry3d T_newest_snapshot = Eigen::Isometry3d::Identity();
  Result<LocalBaResult> result = fail("local_ba: not run");
  std::thread thread;

  void run() { result = local_bundle_adjust(&kfs, &pts, obs, T_rig_cam, options); }
  ~BaJob() {
    if (thread.joinable()) thread.join();
  }
};

PanoramicOdometry::PanoramicOdometry(RigExtrinsics T_rig_cam, OdometryOptions options)
    : T_rig_cam_(std::move(T_rig_cam)), options_(std::move(options)) {}
PanoramicOdometry::PanoramicOdometry(PanoramicOdometry&&) noexcept = default;
PanoramicOdometry& PanoramicOdometry::operator=(PanoramicOdometry&&) noexcept = default;
PanoramicOdometry::~PanoramicOdometry() = default;

Status OdometryOptions::validate() const {
  if (Status s = pose.validate(); !s) return fail("odometry." + s.message());
  if (Status s = ransac.validate(); !s) return fail("odometry." + s.message());
  if (Status s = triangulation.validate(); !s) return fail("odometry." + s.message());
  const std::string p = "odometry.";
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (min_init_points < 3) return fail(p + "min_init_points: must be >= 3");
  if (min_tracking_inliers < pose.min_inliers)
    return fail(p + "min_tracking_inliers: must be >= pose_optimizer.min_inliers");
  if (!(ransac_below_support >= 0.0 && ransac_below_support <= 1.0))
    return fail(p + "ransac_below_support: must be in [0, 1]");
  if (!pos(max_range_m)) return fail(p + "max_range_m: must be finite and > 0");
  if (max_track_views < 2) return fail(p + "max_track_views: must be >= 2");
  if (max_fused_ranges < 1) return fail(p + "max_fused_ranges: must be >= 1");
  if (!pos(refine_gate_rad)) return fail(p + "refine_gate_rad: must be finite and > 0");
  if (!pos(keyframe_max_interval_s)) return fail(p + "keyframe_max_interval_s: must be finite and > 0");
  if (!pos(keyframe_min_parallax_rad)) return fail(p + "keyframe_min_parallax_rad: must be finite and > 0");
  if (!(keyframe_inlier_ratio > 0.0 && keyframe_inlier_ratio <= 1.0))
    return fail(p + "keyframe_inlier_ratio: must be in (0, 1]");
  if (local_ba_keyframes != 0 && local_ba_keyframes < 2)
    return fail(p + "local_ba_keyframes: must be 0 (off) or >= 2");
  if (Status s = local_ba.validate(); !s) return fail("odometry." + s.message());
  if (!pos(init_min_parallax_rad)) return fail(p + "init_min_parallax_rad: must be finite and > 0");
  if (init_max_frames < 1) return fail(p + "init_max_frames: must be >= 1");
  if (!pos(init_ransac_threshold_rad)) return fail(p + "init_ransac_threshold_rad: must be finite and > 0");
  if (!pos(refind_window_rad)) return fail(p + "refind_window_rad: must be finite and > 0");
  if (refind_max_hamming < 0 || refind_max_hamming > 256) return fail(p + "refind_max_hamming: must be in [0, 256]");
  if (!(refind_ratio > 0.0 && refind_ratio <= 1.0)) return fail(p + "refind_ratio: must be in (0, 1]");
  if (reinit_lost_frames < 0) return fail(p + "reinit_lost_frames: must be >= 0 (0 = never)");
  if (!(std::isfinite(max_extrapolation_s) && max_extrapolation_s >= 0.0))
    return fail(p + "max_extrapolation_s: must be finite and >= 0");
  if (cull_min_checks < 1) return fail(p + "cull_min_checks: must be >= 1");
  if (!(cull_max_outlier_ratio > 0.0 && cull_max_outlier_ratio <= 1.0))
    return fail(p + "cull_max_outlier_ratio: must be in (0, 1]");
  if (cull_unseen_frames < 1) return fail(p + "cull_unseen_frames: must be >= 1");
  return ok_status();
}

Result<PanoramicOdometry> PanoramicOdometry::create(const RigExtrinsics& T_rig_cam, const OdometryOptions& options) {
  if (Status s = options.validate(); !s) return s.error();
  if (T_rig_cam.empty()) return fail("rig: has no cameras");
  for (std::size_t i = 0; i < T_rig_cam.size(); ++i)
    if (!T_rig_cam[i].matrix().allFinite())
      return fail("rig: T_rig_cam of camera " + std::to_string(i) + " is not finite");
  return PanoramicOdometry(T_rig_cam, options);
}

Result<PanoramicOdometry> PanoramicOdometry::create(const Rig& rig, const OdometryOptions& options) {
  RigExtrinsics T;
  for (const RigCamera& c : rig.cameras) T.push_back(c.T_rig_cam);
  return create(T, options);
}

Eigen::Isometry3d PanoramicOdometry::predict(TimeNs stamp) const {
  if (!pose_last_) return Eigen::Isometry3d::Identity();
  if (!pose_prev_ || lost_) return pose_last_->second;
  const double dt_prev = static_cast<double>(pose_last_->first - pose_prev_->first);
  const double dt = static_cast<double>(stamp - pose_last_->first);
  if (!(dt_prev > 0.0)) return pose_last_->second;
  const Vector6d v = minus_right(pose_last_->second, pose_prev_->second) / dt_prev;
  return plus_right(pose_last_->second, v * dt);
}

Eigen::Isometry3d PanoramicOdometry::extrapolate(TimeNs stamp) const {
  if (!pose_last_) return Eigen::Isometry3d::Identity();
  if (!pose_prev_) return pose_last_->second;
  const double dt_prev = static_cast<double>(pose_last_->first - pose_prev_->first);
  const double dt = std::min(static_cast<double>(stamp - pose_last_->first), options_.max_extrapolation_s * 1e9);
  if (!(dt_prev > 0.0)) return pose_last_->second;
  const Vector6d v = minus_right(pose_last_->second, pose_prev_->second) / dt_prev;
  return plus_right(pose_last_->second, v * dt);
}

void PanoramicOdometry::add_lidar_point(const FrameFeature& f, const Eigen::Isometry3d& T_world_rig) {
  OdometryMapPoint mp;
  mp.feature_id = f.feature_id;
  mp.camera_index = f.camera_index;
  mp.p_world = T_world_rig * T_rig_cam_[f.camera_index] * Eigen::Vector3d(*f.range_m * f.bearing_cam);
  mp.sigma_m = std::max(f.range_sigma_m, *f.range_m * options_.pose.bearing_sigma_rad);
  mp.from_lidar = true;
  mp.last_seen_frame = frame_index_;
  mp.has_descriptor = f.has_descriptor;
  mp.descriptor = f.descriptor;
  map_[f.feature_id] = mp;
}

Result<OdometryOutput> PanoramicOdometry::process(const OdometryFrame& frame) {
  if (last_stamp_ && frame.stamp <= *last_stamp_)
    return fail("frame.stamp: " + std::to_string(frame.stamp) + " ns is not after the previous frame's " +
                std::to_string(*last_stamp_) + " ns");
  last_stamp_ = frame.stamp;
  ++frame_index_;

  OdometryOutput out;
  out.stamp = frame.stamp;
  out.cameras.resize(T_rig_cam_.size());
  for (std::size_t c = 0; c < T_rig_cam_.size(); ++c) out.cameras[c].camera_index = static_cast<std::uint32_t>(c);

  // Input check: drop (and count) what cannot be used.
  std::vector<FrameFeature> features;
  features.reserve(frame.features.size());
  std::unordered_set<std::uint64_t> seen;
  for (FrameFeature f : frame.features) {
    if (f.camera_index >= T_rig_cam_.size()) {
      ++out.rejected_unknown_camera;
      continue;
    }
    if (!f.bearing_cam.allFinite() || std::abs(f.bearing_cam.norm() - 1.0) > 1e-3) {
      ++out.rejected_bad_bearing;
      continue;
    }
    if (!seen.insert(f.feature_id).second) {
      ++out.rejected_duplicate_id;
      continue;
    }
    f.bearing_cam.normalize();
    if (f.range_m && !(std::isfinite(*f.range_m) && *f.range_m > 0.0 && *f.range_m <= options_.max_range_m &&
                       std::isfinite(f.range_sigma_m) && f.range_sigma_m > 0.0)) {
      ++out.rejected_bad_range;  // the bearing stays usable, the range does not
      f.range_m.reset();
    }
    features.push_back(f);
  }
  out.rejected_features =
      out.rejected_unknown_camera + out.rejected_bad_bearing + out.rejected_duplicate_id + out.rejected_bad_range;

  // Up to scale (two-view initialisation): metric ranges do not fit the map.
  if (initialised_ && !metric_)
    for (FrameFeature& f : features) f.range_m.reset();

  // ---- Initialisation from LiDAR ranges (world = rig frame now).
  if (!initialised_) {
    std::size_t ranged = 0;
    for (const FrameFeature& f : features) ranged += f.range_m.has_value();
    if (ranged < static_cast<std::size_t>(options_.min_init_points)) {
      out.status = TrackingStatus::initialising;
      out.message = ranged == 0
                        ? "no LiDAR range in this frame: cannot initialise metrically"
                        : "only " + std::to_string(ranged) + " features with a LiDAR range, min_init_points is " +
                              std::to_string(options_.min_init_points) + ": cannot initialise metrically";
      if (options_.two_view_init) {
        std::string metric_msg = out.message;
        if (try_two_view_init(features, frame.stamp, &out)) return out;
        out.message = metric_msg + "; " + out.message;
      }
      return out;
    }
    metric_ = true;
    for (const FrameFeature& f : features)
      if (f.range_m) add_lidar_point(f, Eigen::Isometry3d::Identity());
    initialised_ = true;
    out.status = TrackingStatus::tracking_metric;
    out.metric = true;
    out.T_world_rig = Eigen::Isometry3d::Identity();
    out.covariance = Matrix6d::Zero();  // the gauge: frame 0 defines the world
    out.is_keyframe = true;
    out.new_points_lidar = ranged;
    out.num_map_points = map_.size();
    out.map_version = ++map_version_;
    pose_last_ = {frame.stamp, out.T_world_rig};
    kf_stamp_ = frame.stamp;
    kf_T_world_rig_ = out.T_world_rig;
    kf_inliers_ = ranged;
    // Unranged features start tracks for triangulation.
    for (const FrameFeature& f : features)
      if (!f.range_m) {
        Track& t = tracks_[f.feature_id];
        t.camera_index = f.camera_index;
        t.last_seen_frame = frame_index_;
        t.views.push_back({T_rig_cam_[f.camera_index], f.bearing_cam, std::nullopt, 0.0});
      }
    return out;
  }

  // ---- Prediction and association.
  const Eigen::Isometry3d T_pred = predict(frame.stamp);
  if (options_.refind && !lost_) out.refound = refind_by_descriptor(features, T_pred);
  std::vector<BearingObservation> obs;
  std::vector<std::size_t> obs_feature;  // index into features
  for (std::size_t i = 0; i < features.size(); ++i) {
    const auto it = map_.find(features[i].feature_id);
    if (it == map_.end()) continue;
    BearingObservation o;
    o.camera_index = features[i].camera_index;
    o.feature_id = features[i].feature_id;
    o.bearing_cam = features[i].bearing_cam;
    o.p_world = it->second.p_world;
    obs.push_back(o);
    obs_feature.push_back(i);
  }
  out.num_observations = obs.size();

  bool tracked = false;
  PoseEstimate est;
  const bool was_lost = lost_;
  if (obs.size() >= static_cast<std::size_t>(options_.min_tracking_inliers)) {
    std::size_t support = 0;
    for (const BearingObservation& o : obs)
      support += angular_error_rad(o, T_rig_cam_, T_pred) <= options_.ransac.inlier_threshold_rad;
    Eigen::Isometry3d T_init = T_pred;
    bool init_ok = true;
    if (lost_ || static_cast<double>(support) < options_.ransac_below_support * static_cast<double>(obs.size())) {
      out.used_ransac = true;
      RansacPoseOptions ro = options_.ransac;
      ro.seed = options_.ransac.seed + static_cast<std::uint64_t>(frame_index_);
      const auto rs = ransac_rig_pose(obs, T_rig_cam_, ro, lost_ ? extrapolate(frame.stamp) : T_pred);
      if (rs) T_init = rs->T_world_rig;
      else {
        init_ok = false;
        out.message = rs.message();
      }
    }
    if (init_ok) {
      auto r = optimize_pose(obs, T_rig_cam_, T_init, options_.pose);
      if (r && r->num_inliers >= static_cast<std::size_t>(options_.min_tracking_inliers)) {
        est = std::move(*r);
        tracked = true;
      } else {
        out.message = r ? "only " + std::to_string(r->num_inliers) + " inliers (min_tracking_inliers " +
                              std::to_string(options_.min_tracking_inliers) + ")"
                        : r.message();
      }
    }
  } else {
    out.message = "only " + std::to_string(obs.size()) + " features associated with map points (min_tracking_inliers " +
                  std::to_string(options_.min_tracking_inliers) + ")";
  }

  if (!tracked) {
    lost_ = true;
    ++lost_frames_;
    const Eigen::Isometry3d T_extrapolated = extrapolate(frame.stamp);
    std::size_t ranged = 0;
    for (const FrameFeature& f : features) ranged += f.range_m.has_value();
    if (metric_ && options_.reinit_lost_frames > 0 && lost_frames_ >= options_.reinit_lost_frames &&
        ranged >= static_cast<std::size_t>(options_.min_init_points)) {
      // Re-initialise: a new map from this frame's ranges at the
      // extrapolated pose, in the old world frame (the trajectory goes on).
      ba_job_.reset();  // joins; its result belongs to the old map
      keyframes_.clear();
      out.culled_points = map_.size();
      map_.clear();
      tracks_.clear();
      for (const FrameFeature& f : features)
        if (f.range_m) add_lidar_point(f, T_extrapolated);
        else {
          Track& t = tracks_[f.feature_id];
          t.camera_index = f.camera_index;
          t.last_seen_frame = frame_index_;
          t.views.push_back({T_extrapolated * T_rig_cam_[f.camera_index], f.bearing_cam, std::nullopt, 0.0});
        }
      lost_ = false;
      lost_frames_ = 0;
      out.status = TrackingStatus::relocalised;
      out.metric = true;
      out.message = "re-initialised from LiDAR ranges at the constant-velocity extrapolation (" + out.message + ")";
      out.T_world_rig = T_extrapolated;
      out.is_keyframe = true;
      out.new_points_lidar = ranged;
      out.num_map_points = map_.size();
      out.map_version = ++map_version_;
      pose_prev_ = pose_last_;
      pose_last_ = {frame.stamp, T_extrapolated};
      kf_stamp_ = frame.stamp;
      kf_T_world_rig_ = T_extrapolated;
      kf_inliers_ = ranged;
      return out;
    }
    out.status = TrackingStatus::lost;
    out.metric = metric_;
    out.T_world_rig = T_extrapolated;
    out.num_map_points = map_.size();
    out.map_version = map_version_;
    return out;  // the pose history keeps the last tracked pose
  }
  lost_frames_ = 0;
  lost_ = false;
  out.status = was_lost ? TrackingStatus::relocalised
                        : (metric_ ? TrackingStatus::tracking_metric : TrackingStatus::tracking_up_to_scale);
  out.metric = metric_;
  out.message.clear();
  out.T_world_rig = est.T_world_rig;
  out.covariance = est.covariance;
  out.num_inliers = est.num_inliers;

  // ---- Feedback and map statistics.
  std::vector<double> sq(T_rig_cam_.size(), 0.0);
  for (std::size_t k = 0; k < obs.size(); ++k) {
    OdometryMapPoint& mp = map_[obs[k].feature_id];
    mp.last_seen_frame = frame_index_;
    CameraResidualStats& cs = out.cameras[obs[k].camera_index];
    if (est.inlier[k]) {
      ++mp.inliers;
      ++cs.inliers;
      sq[obs[k].camera_index] += est.error_rad[k] * est.error_rad[k];
      out.inlier_ids.push_back(obs[k].feature_id);
    } else {
      ++mp.outliers;
      ++cs.outliers;
      out.outlier_ids.push_back(obs[k].feature_id);
    }
  }
  for (std::size_t c = 0; c < T_rig_cam_.size(); ++c)
    if (out.cameras[c].inliers > 0) out.cameras[c].rms_residual_rad = std::sqrt(sq[c] / out.cameras[c].inliers);

  // The latest descriptor of every inlier observation.
  {
    std::unordered_map<std::uint64_t, const FrameFeature*> by_id;
    for (const FrameFeature& f : features)
      if (f.has_descriptor) by_id[f.feature_id] = &f;
    for (std::size_t k = 0; k < obs.size(); ++k) {
      if (!est.inlier[k]) continue;
      const auto it = by_id.find(obs[k].feature_id);
      if (it == by_id.end()) continue;
      OdometryMapPoint& mp = map_[obs[k].feature_id];
      mp.has_descriptor = true;
      mp.descriptor = it->second->descriptor;
    }
  }

  // ---- Point refinement: a triangulated point's depth from its first
  // views is poor (1 deg parallax: ~8 % of the distance); every new view
  // within refine_gate_rad of the prediction is added and the point is
  // re-triangulated from all its views. A view that spoils the fit is
  // dropped again; a successful refit clears the outlier count.
  for (std::size_t k = 0; k < obs.size(); ++k) {
    OdometryMapPoint& mp = map_[obs[k].feature_id];
    if (mp.from_lidar || est.error_rad[k] > options_.refine_gate_rad) continue;
    if (static_cast<int>(mp.views.size()) >= options_.max_track_views) mp.views.erase(mp.views.begin() + 1);
    mp.views.push_back({est.T_world_rig * T_rig_cam_[obs[k].camera_index], obs[k].bearing_cam, std::nullopt, 0.0});
    const TriangulatedPoint tp = triangulate(mp.views, options_.triangulation);
    if (!tp.ok()) {
      mp.views.pop_back();
      continue;
    }
    mp.p_world = tp.p_world;
    mp.sigma_m = std::sqrt(std::max(0.0, tp.covariance.eigenvalues().real().maxCoeff()));
    if (!est.inlier[k]) mp.outliers = 0;
  }

  // ---- Mapping. Features not in the map collect views (pose, bearing,
  // range); from two views on they are triangulated, with their LiDAR ranges
  // as priors (no parallax needed then). A view that disagrees (an outlier
  // bearing) makes the attempt fail; the track then restarts from its
  // newest view. LiDAR points already in the map fuse new inlier ranges.
  const Eigen::Isometry3d& T_world_rig = est.T_world_rig;
  if (options_.fuse_lidar_ranges) {
    std::unordered_map<std::uint64_t, std::size_t> feature_of;
    for (std::size_t i = 0; i < features.size(); ++i) feature_of[features[i].feature_id] = i;
    for (std::size_t k = 0; k < obs.size(); ++k) {
      if (!est.inlier[k]) continue;
      const FrameFeature& f = features[feature_of[obs[k].feature_id]];
      OdometryMapPoint& mp = map_[f.feature_id];
      if (!f.range_m || !mp.from_lidar) continue;
      const Eigen::Vector3d p_new =
          T_world_rig * T_rig_cam_[f.camera_index] * Eigen::Vector3d(*f.range_m * f.bearing_cam);
      mp.fused = std::min<std::uint32_t>(mp.fused + 1, static_cast<std::uint32_t>(options_.max_fused_ranges));
      mp.p_world += (p_new - mp.p_world) / static_cast<double>(mp.fused);
    }
  }
  for (const FrameFeature& f : features) {
    if (map_.count(f.feature_id)) continue;
    Track& t = tracks_[f.feature_id];
    t.camera_index = f.camera_index;
    t.last_seen_frame = frame_index_;
    TriangulationView v{T_world_rig * T_rig_cam_[f.camera_index], f.bearing_cam, f.range_m, f.range_sigma_m};
    if (static_cast<int>(t.views.size()) >= options_.max_track_views) t.views.erase(t.views.begin() + 1);
    t.views.push_back(v);
    if (t.views.size() < 2) continue;
    bool ranged = false;
    for (const TriangulationView& tv : t.views) ranged = ranged || tv.range_m.has_value();
    if (ranged && !options_.lidar_points_every_frame) continue;
    if (!ranged) {  // cheap parallax test before the full triangulation
      const Eigen::Vector3d d0 = t.views.front().T_world_cam.linear() * t.views.front().bearing_cam;
      const Eigen::Vector3d d1 = v.T_world_cam.linear() * v.bearing_cam;
      if (angle_between(d0, d1) < options_.triangulation.min_parallax_rad) continue;
    }
    const TriangulatedPoint tp = triangulate(t.views, options_.triangulation);
    if (!tp.ok()) {
      if (tp.failure != TriangulationFailure::low_parallax) t.views.erase(t.views.begin(), t.views.end() - 1);
      continue;
    }
    OdometryMapPoint mp;
    mp.feature_id = f.feature_id;
    mp.camera_index = f.camera_index;
    mp.p_world = tp.p_world;
    mp.sigma_m = std::sqrt(std::max(0.0, tp.covariance.eigenvalues().real().maxCoeff()));
    mp.from_lidar = ranged;
    mp.last_seen_frame = frame_index_;
    if (!ranged) mp.views = std::move(t.views);
    mp.has_descriptor = f.has_descriptor;
    mp.descriptor = f.descriptor;
    map_[f.feature_id] = mp;
    tracks_.erase(f.feature_id);
    ++(ranged ? out.new_points_lidar : out.new_points_triangulated);
  }

  // ---- Keyframe decision.
  {
    std::vector<double> parallax;
    for (std::size_t k = 0; k < obs.size(); ++k) {
      if (!est.inlier[k]) continue;
      const Eigen::Vector3d c_now = (T_world_rig * T_rig_cam_[obs[k].camera_index]).translation();
      const Eigen::Vector3d c_kf = (kf_T_world_rig_ * T_rig_cam_[obs[k].camera_index]).translation();
      parallax.push_back(angle_between(obs[k].p_world - c_now, obs[k].p_world - c_kf));
    }
    double median = 0.0;
    if (!parallax.empty()) {
      std::nth_element(parallax.begin(), parallax.begin() + parallax.size() / 2, parallax.end());
      median = parallax[parallax.size() / 2];
    }
    const double since_s = static_cast<double>(frame.stamp - kf_stamp_) * 1e-9;
    out.is_keyframe = since_s >= options_.keyframe_max_interval_s || median >= options_.keyframe_min_parallax_rad ||
                      static_cast<double>(est.num_inliers) <
                          options_.keyframe_inlier_ratio * static_cast<double>(kf_inliers_);
    if (out.is_keyframe) {
      kf_stamp_ = frame.stamp;
      kf_T_world_rig_ = T_world_rig;
      kf_inliers_ = est.num_inliers;
    }
  }

  // ---- Local bundle adjustment at keyframes. Asynchronous: the job
  // started at the previous keyframe is joined and applied now, then a new
  // one starts on a copy of the window (including this keyframe). The
  // result is thus the same whatever the timing (deterministic).
  Eigen::Isometry3d T_world_rig_final = T_world_rig;
  if (out.is_keyframe && options_.local_ba_keyframes >= 2) {
    if (ba_job_) {
      const auto t0 = std::chrono::steady_clock::now();
      if (ba_job_->thread.joinable()) ba_job_->thread.join();
      out.ba_wait_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      out.ba_applied = apply_ba(*ba_job_, &T_world_rig_final);
      ba_job_.reset();
    }
    kf_T_world_rig_ = T_world_rig_final;
    std::unordered_set<std::uint64_t> outlier_set(out.outlier_ids.begin(), out.outlier_ids.end());
    KeyframeRecord rec;
    rec.stamp = frame.stamp;
    rec.T_world_rig = T_world_rig_final;
    for (const FrameFeature& f : features)
      if (map_.count(f.feature_id) && !outlier_set.count(f.feature_id)) rec.features.push_back(f);
    keyframes_.push_back(std::move(rec));
    while (static_cast<int>(keyframes_.size()) > options_.local_ba_keyframes) keyframes_.pop_front();
    if (keyframes_.size() >= 2) {
      ba_job_ = make_ba_job();
      out.ba_started = true;
      if (options_.local_ba_async) {
        BaJob* job = ba_job_.get();
        job->thread = std::thread([job] { job->run(); });
      } else {
        ba_job_->run();
        out.ba_applied = apply_ba(*ba_job_, &T_world_rig_final);
        ba_job_.reset();
      }
    }
    if (out.ba_applied) {
      out.T_world_rig = T_world_rig_final;
      ++map_version_;
    }
  }

  // ---- Culling: points that keep failing, points and tracks not seen lately.
  for (auto it = map_.begin(); it != map_.end();) {
    const OdometryMapPoint& mp = it->second;
    const std::uint32_t checks = mp.inliers + mp.outliers;
    const bool bad = checks >= static_cast<std::uint32_t>(options_.cull_min_checks) &&
                     static_cast<double>(mp.outliers) > options_.cull_max_outlier_ratio * static_cast<double>(checks);
    const bool stale = frame_index_ - mp.last_seen_frame > options_.cull_unseen_frames;
    if (bad || stale) {
      it = map_.erase(it);
      ++out.culled_points;
    } else {
      ++it;
    }
  }
  for (auto it = tracks_.begin(); it != tracks_.end();)
    it = frame_index_ - it->second.last_seen_frame > 2 ? tracks_.erase(it) : std::next(it);

  if (out.new_points_lidar + out.new_points_triangulated + out.culled_points > 0) ++map_version_;
  out.map_version = map_version_;
  out.num_map_points = map_.size();
  pose_prev_ = pose_last_;
  pose_last_ = {frame.stamp, T_world_rig_final};
  return out;
}

namespace {
int hamming(const std::array<std::uint8_t, 32>& a, const std::array<std::uint8_t, 32>& b) {
  int d = 0;
  for (std::size_t i = 0; i < 32; i += 8) {
    std::uint64_t x = 0, y = 0;
    std::memcpy(&x, a.data() + i, 8);
    std::memcpy(&y, b.data() + i, 8);
    d += __builtin_popcountll(x ^ y);
  }
  return d;
}
}  // namespace

std::size_t PanoramicOdometry::refind_by_descriptor(const std::vector<FrameFeature>& features,
                                                    const Eigen::Isometry3d& T_pred) {
  std::unordered_set<std::uint64_t> ids_now;
  for (const FrameFeature& f : features) ids_now.insert(f.feature_id);
  std::vector<std::size_t> query;  // features without an id match, with a descriptor
  for (std::size_t i = 0; i < features.size(); ++i)
    if (features[i].has_descriptor && !map_.count(features[i].feature_id)) query.push_back(i);
  if (query.empty()) return 0;
  // Candidates: map points with a descriptor not observed by id now, as
  // predicted unit bearings per camera.
  struct Candidate {
    std::uint64_t id;
    const OdometryMapPoint* mp;
  };
  std::vector<Candidate> cands;
  for (const auto& [id, mp] : map_)
    if (mp.has_descriptor && !ids_now.count(id)) cands.push_back({id, &mp});
  if (cands.empty()) return 0;
  std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) { return a.id < b.id; });
  std::vector<std::vector<Eigen::Vector3d>> predicted(T_rig_cam_.size());
  for (std::size_t c = 0; c < T_rig_cam_.size(); ++c) {
    const Eigen::Isometry3d T_cam_world = (T_pred * T_rig_cam_[c]).inverse();
    predicted[c].reserve(cands.size());
    for (const Candidate& cd : cands) predicted[c].push_back((T_cam_world * cd.mp->p_world).normalized());
  }
  const double cos_window = std::cos(options_.refind_window_rad);
  // Best match per feature (ratio test), then one feature per map point (lowest distance).
  struct Match {
    std::size_t feature, cand;
    int distance;
  };
  std::vector<Match> matches;
  for (std::size_t qi : query) {
    const FrameFeature& f = features[qi];
    // Candidates in the window; the ratio test ignores candidates predicted
    // within a quarter window of the best (duplicates of one point, e.g.
    // from two cameras' tracks).
    std::vector<std::pair<int, std::size_t>> in_window;
    const auto& pred = predicted[f.camera_index];
    for (std::size_t j = 0; j < cands.size(); ++j)
      if (pred[j].dot(f.bearing_cam) >= cos_window)
        in_window.push_back({hamming(f.descriptor, cands[j].mp->descriptor), j});
    if (in_window.empty()) continue;
    const auto best_it = std::min_element(in_window.begin(), in_window.end());
    const int best = best_it->first;
    const std::size_t best_c = best_it->second;
    const double cos_same = std::cos(0.25 * options_.refind_window_rad);
    int second = 257;
    for (const auto& [d, j] : in_window)
      if (j != best_c && pred[j].dot(pred[best_c]) < cos_same) second = std::min(second, d);
    if (best > options_.refind_max_hamming) continue;
    if (second <= 256 && !(static_cast<double>(best) < options_.refind_ratio * static_cast<double>(second))) continue;
    matches.push_back({qi, best_c, best});
  }
  std::sort(matches.begin(), matches.end(), [](const Match& a, const Match& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.feature < b.feature;
  });
  std::unordered_set<std::size_t> taken;
  std::size_t n = 0;
  for (const Match& m : matches) {
    if (!taken.insert(m.cand).second) continue;
    const std::uint64_t old_id = cands[m.cand].id;
    const std::uint64_t new_id = features[m.feature].feature_id;
    auto node = map_.extract(old_id);
    node.key() = new_id;
    node.mapped().feature_id = new_id;
    node.mapped().camera_index = features[m.feature].camera_index;
    map_.insert(std::move(node));
    tracks_.erase(new_id);
    ++n;
  }
  return n;
}

bool PanoramicOdometry::try_two_view_init(const std::vector<FrameFeature>& features, TimeNs stamp,
                                          OdometryOutput* out) {
  const std::size_t min_points = static_cast<std::size_t>(options_.min_init_points);
  auto set_reference = [&](const std::string& why) {
    init_ref_.reset();
    if (features.size() < min_points) {
      out->message = "two-view initialisation: only " + std::to_string(features.size()) + " features (min_init_points " +
                     std::to_string(min_points) + ")";
      return false;
    }
    InitReference ref;
    ref.stamp = stamp;
    ref.frame = frame_index_;
    for (const FrameFeature& f : features) ref.features[f.feature_id] = f;
    init_ref_ = std::move(ref);
    out->message = "two-view initialisation: " + why + ", reference view set";
    return false;
  };
  if (!init_ref_) return set_reference("no reference");
  // Pairs by feature id, bearings rotated into the rig frame (one centre:
  // the lever arms are neglected here, they enter again from tracking on).
  std::vector<Eigen::Vector3d> fp, fc;
  std::vector<const FrameFeature*> f_ref, f_cur;
  for (const FrameFeature& f : features) {
    const auto it = init_ref_->features.find(f.feature_id);
    if (it == init_ref_->features.end()) continue;
    fp.push_back(T_rig_cam_[it->second.camera_index].linear() * it->second.bearing_cam);
    fc.push_back(T_rig_cam_[f.camera_index].linear() * f.bearing_cam);
    f_ref.push_back(&it->second);
    f_cur.push_back(&f);
  }
  const bool stale = frame_index_ - init_ref_->frame > options_.init_max_frames;
  if (fp.size() < min_points || stale)
    return set_reference(stale ? "no success within init_max_frames"
                               : "only " + std::to_string(fp.size()) + " features still tracked from the reference");
  geometry::BearingRansacOptions ro;
  ro.threshold_rad = options_.init_ransac_threshold_rad;
  ro.max_iterations = options_.ransac.max_iterations;
  ro.confidence = options_.ransac.confidence;
  ro.min_points = 8;
  ro.seed = static_cast<std::uint32_t>(options_.ransac.seed + static_cast<std::uint64_t>(frame_index_));
  const geometry::BearingRansacResult rr = geometry::ransac_essential(fp, fc, ro);
  if (!rr.ran || static_cast<std::size_t>(rr.num_inliers) < min_points) {
    out->message = "two-view initialisation: essential RANSAC found " + std::to_string(rr.num_inliers) + " inliers";
    return false;
  }
  const geometry::RelativePose rel = geometry::relative_pose_from_essential(rr.E_cur_prev, fp, fc, rr.inlier);
  std::vector<double> parallax;
  for (std::size_t k = 0; k < fp.size(); ++k)
    if (rr.inlier[k]) parallax.push_back(angle_between(fc[k], rel.R_cur_prev * fp[k]));
  std::nth_element(parallax.begin(), parallax.begin() + parallax.size() / 2, parallax.end());
  const double median_parallax = parallax[parallax.size() / 2];
  if (median_parallax < options_.init_min_parallax_rad) {
    out->message = "two-view initialisation: median parallax " + std::to_string(median_parallax * 180.0 / M_PI) +
                   " deg < init_min_parallax_rad";
    return false;
  }
  // World = the reference rig frame; the current pose from the relative one.
  Eigen::Isometry3d T_cur_ref = Eigen::Isometry3d::Identity();
  T_cur_ref.linear() = rel.R_cur_prev;
  T_cur_ref.translation() = rel.t_cur_prev;
  Eigen::Isometry3d T_world_rig = T_cur_ref.inverse();
  std::unordered_map<std::uint64_t, OdometryMapPoint> points;
  for (std::size_t k = 0; k < fp.size(); ++k) {
    if (!rr.inlier[k]) continue;
    std::vector<TriangulationView> views = {
        {T_rig_cam_[f_ref[k]->camera_index], f_ref[k]->bearing_cam, std::nullopt, 0.0},
        {T_world_rig * T_rig_cam_[f_cur[k]->camera_index], f_cur[k]->bearing_cam, std::nullopt, 0.0}};
    const TriangulatedPoint tp = triangulate(views, options_.triangulation);
    if (!tp.ok()) continue;
    OdometryMapPoint mp;
    mp.feature_id = f_cur[k]->feature_id;
    mp.camera_index = f_cur[k]->camera_index;
    mp.p_world = tp.p_world;
    mp.sigma_m = std::sqrt(std::max(0.0, tp.covariance.eigenvalues().real().maxCoeff()));
    mp.last_seen_frame = frame_index_;
    mp.views = std::move(views);
    mp.has_descriptor = f_cur[k]->has_descriptor;
    mp.descriptor = f_cur[k]->descriptor;
    points[mp.feature_id] = std::move(mp);
  }
  if (points.size() < min_points) {
    out->message = "two-view initialisation: only " + std::to_string(points.size()) + " points triangulated";
    return false;
  }
  // Refine the current pose on the new points (multi-centre model).
  std::vector<BearingObservation> obs;
  for (const FrameFeature& f : features) {
    const auto it = points.find(f.feature_id);
    if (it == points.end()) continue;
    BearingObservation o;
    o.camera_index = f.camera_index;
    o.feature_id = f.feature_id;
    o.bearing_cam = f.bearing_cam;
    o.p_world = it->second.p_world;
    obs.push_back(o);
  }
  Matrix6d covariance = 1e6 * Matrix6d::Identity();
  if (auto est = optimize_pose(obs, T_rig_cam_, T_world_rig, options_.pose); est) {
    covariance = est->covariance;
    out->num_inliers = est->num_inliers;
    for (std::size_t k = 0; k < obs.size(); ++k) (est->inlier[k] ? out->inlier_ids : out->outlier_ids).push_back(obs[k].feature_id);
  }
  out->num_observations = obs.size();
  map_ = std::move(points);
  initialised_ = true;
  metric_ = false;
  out->status = TrackingStatus::tracking_up_to_scale;
  out->metric = false;
  out->message = "initialised from two views (up to scale: |t| = 1 map unit between the reference and this frame)";
  out->T_world_rig = T_world_rig;
  out->covariance = covariance;
  out->is_keyframe = true;
  out->new_points_triangulated = map_.size();
  out->num_map_points = map_.size();
  out->map_version = ++map_version_;
  pose_prev_ = {init_ref_->stamp, Eigen::Isometry3d::Identity()};
  pose_last_ = {stamp, T_world_rig};
  kf_stamp_ = stamp;
  kf_T_world_rig_ = T_world_rig;
  kf_inliers_ = out->num_inliers > 0 ? out->num_inliers : map_.size();
  for (const FrameFeature& f : features)
    if (!map_.count(f.feature_id)) {
      Track& t = tracks_[f.feature_id];
      t.camera_index = f.camera_index;
      t.last_seen_frame = frame_index_;
      t.views.push_back({T_world_rig * T_rig_cam_[f.camera_index], f.bearing_cam, std::nullopt, 0.0});
    }
  init_ref_.reset();
  return true;
}

std::unique_ptr<PanoramicOdometry::BaJob> PanoramicOdometry::make_ba_job() const {
  auto job = std::make_unique<BaJob>();
  job->T_rig_cam = T_rig_cam_;
  job->options = options_.local_ba;
  // Points in the window: a point seen by one keyframe only and without a
  // range is not constrained in depth (free along its ray): left out.
  std::unordered_map<std::uint64_t, int> constraints;
  for (const KeyframeRecord& rec : keyframes_)
    for (const FrameFeature& f : rec.features) constraints[f.feature_id] += f.range_m ? 2 : 1;
  std::unordered_map<std::uint64_t, std::size_t> point_index;
  for (std::size_t k = 0; k < keyframes_.size(); ++k) {
    // Gauge: the oldest keyframe; up to scale also the second (the scale).
    job->kfs.push_back({keyframes_[k].T_world_rig, k == 0 || (!metric_ && k == 1)});
    job->kf_stamps.push_back(keyframes_[k].stamp);
    for (const FrameFeature& f : keyframes_[k].features) {
      const auto it = map_.find(f.feature_id);
      if (it == map_.end()) continue;  // culled since
      if (constraints[f.feature_id] < 2) continue;
      auto [pi, inserted] = point_index.try_emplace(f.feature_id, job->pts.size());
      if (inserted) {
        job->pts.push_back({it->second.p_world, false});
        job->point_ids.push_back(f.feature_id);
      }
      job->obs.push_back({k, pi->second, f.camera_index, f.bearing_cam, f.range_m, f.range_sigma_m});
    }
  }
  job->p_snapshot.reserve(job->pts.size());
  for (const BaPoint& p : job->pts) job->p_snapshot.push_back(p.p_world);
  job->T_newest_snapshot = keyframes_.back().T_world_rig;
  for (const auto& [id, mp] : map_) job->ids_at_snapshot.insert(id);
  return job;
}

bool PanoramicOdometry::apply_ba(BaJob& job, Eigen::Isometry3d* T_world_rig_current) {
  if (!job.result) return false;  // keep the tracking result
  // The correction of the newest window keyframe, applied on the left to
  // everything estimated after the snapshot (re-expressed relative to it).
  const Eigen::Isometry3d T_corr = job.kfs.back().T_world_rig * job.T_newest_snapshot.inverse();
  for (KeyframeRecord& rec : keyframes_) {
    const auto it = std::find(job.kf_stamps.begin(), job.kf_stamps.end(), rec.stamp);
    rec.T_world_rig = it != job.kf_stamps.end() ? job.kfs[static_cast<std::size_t>(it - job.kf_stamps.begin())].T_world_rig
                                                : T_corr * rec.T_world_rig;
  }
  // Points in the BA take its result (what was fused into them since the
  // snapshot is dropped). Triangulated points keep their views (from up to
  // max_track_views frames: better than the window's keyframes alone).
  for (std::size_t i = 0; i < job.pts.size(); ++i) {
    const auto it = map_.find(job.point_ids[i]);
    if (it == map_.end()) continue;
    it->second.p_world = job.pts[i].p_world;
  }
  // Points created after the snapshot hang off the corrected poses.
  for (auto& [id, mp] : map_) {
    if (job.ids_at_snapshot.count(id)) continue;
    mp.p_world = T_corr * mp.p_world;
    for (TriangulationView& v : mp.views) v.T_world_cam = T_corr * v.T_world_cam;
  }
  for (auto& [id, t] : tracks_)
    for (TriangulationView& v : t.views) v.T_world_cam = T_corr * v.T_world_cam;
  if (pose_last_) pose_last_->second = T_corr * pose_last_->second;
  if (pose_prev_) pose_prev_->second = T_corr * pose_prev_->second;
  *T_world_rig_current = T_corr * *T_world_rig_current;
  return true;
}

}  // namespace omnislam::estimation
