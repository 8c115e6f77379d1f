// Keyframes and local bundle adjustment: the keyframe decision (interval,
// parallax since the last keyframe, inlier drop) and, at keyframes, the
// asynchronous local BA: the job started at the previous keyframe is joined
// and applied now, then a new one starts on a copy of the window (including
// this keyframe). The result is thus the same whatever the timing
// (deterministic).
#include <algorithm>
#include <chrono>
#include <unordered_set>

#include "fusion/estimation/odometry_ba_job.hpp"
#include "fusion/estimation/panoramic_odometry.hpp"

namespace omnislam::estimation {

bool PanoramicOdometry::decide_keyframe(const Association& assoc, const PoseEstimate& est, TimeNs stamp) {
  const Eigen::Isometry3d& T_world_rig = est.T_world_rig;
  std::vector<double> parallax;
  for (std::size_t k = 0; k < assoc.obs.size(); ++k) {
    if (!est.inlier[k]) continue;
    const BearingObservation& o = assoc.obs[k];
    const Eigen::Vector3d c_now = (T_world_rig * T_rig_cam_[o.camera_index]).translation();
    const Eigen::Vector3d c_kf = (kf_T_world_rig_ * T_rig_cam_[o.camera_index]).translation();
    parallax.push_back(angle_between(o.p_world - c_now, o.p_world - c_kf));
  }
  double median = 0.0;
  if (!parallax.empty()) {
    std::nth_element(parallax.begin(), parallax.begin() + parallax.size() / 2, parallax.end());
    median = parallax[parallax.size() / 2];
  }
  const double since_s = static_cast<double>(stamp - kf_stamp_) * 1e-9;
  const bool keyframe = since_s >= options_.keyframe_max_interval_s || median >= options_.keyframe_min_parallax_rad ||
                        static_cast<double>(est.num_inliers) <
                            options_.keyframe_inlier_ratio * static_cast<double>(kf_inliers_);
  if (keyframe) {
    kf_stamp_ = stamp;
    kf_T_world_rig_ = T_world_rig;
    kf_inliers_ = est.num_inliers;
  }
  return keyframe;
}

Eigen::Isometry3d PanoramicOdometry::schedule_local_ba(const std::vector<FrameFeature>& features,
                                                       const Eigen::Isometry3d& T_world_rig, TimeNs stamp,
                                                       OdometryOutput* out) {
  Eigen::Isometry3d T_world_rig_final = T_world_rig;
  if (ba_job_) {
    const auto t0 = std::chrono::steady_clock::now();
    if (ba_job_->thread.joinable()) ba_job_->thread.join();
    out->ba_wait_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    out->ba_applied = apply_ba(*ba_job_, &T_world_rig_final);
    ba_job_.reset();
  }
  kf_T_world_rig_ = T_world_rig_final;
  std::unordered_set<std::uint64_t> outlier_set(out->outlier_ids.begin(), out->outlier_ids.end());
  KeyframeRecord rec;
  rec.stamp = stamp;
  rec.T_world_rig = T_world_rig_final;
  for (const FrameFeature& f : features)
    if (map_.count(f.feature_id) && !outlier_set.count(f.feature_id)) rec.features.push_back(f);
  keyframes_.push_back(std::move(rec));
  while (static_cast<int>(keyframes_.size()) > options_.local_ba_keyframes) keyframes_.pop_front();
  if (keyframes_.size() >= 2) {
    ba_job_ = make_ba_job();
    out->ba_started = true;
    if (options_.local_ba_async) {
      BaJob* job = ba_job_.get();
      job->thread = std::thread([job] { job->run(); });
    } else {
      ba_job_->run();
      out->ba_applied = apply_ba(*ba_job_, &T_world_rig_final);
      ba_job_.reset();
    }
  }
  if (out->ba_applied) {
    out->T_world_rig = T_world_rig_final;
    ++map_version_;
  }
  return T_world_rig_final;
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
  motion_.correct(T_corr);
  *T_world_rig_current = T_corr * *T_world_rig_current;
  return true;
}

}  // namespace omnislam::estimation
