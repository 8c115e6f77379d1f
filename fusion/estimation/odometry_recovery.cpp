// Recovery: a frame that could not be tracked. The pose is extrapolated
// (constant velocity, at most max_extrapolation_s, then held); after
// reinit_lost_frames lost frames in a row, a frame with enough LiDAR ranges
// starts a new map at the extrapolated pose, in the old world frame; that
// pose is only as good as the extrapolation, so it and every later pose on
// the new map carry its covariance (apply_reanchor) and are published
// degraded while it is beyond the noise gates. While lost, solve_pose
// starts from RANSAC (odometry_solve.cpp).
#include "fusion/estimation/panoramic_odometry.hpp"
#include "fusion/estimation/odometry_ba_job.hpp"

#include <fmt/format.h>

namespace omnislam::estimation {

void PanoramicOdometry::on_lost(const std::vector<FrameFeature>& features, TimeNs stamp, OdometryOutput* out) {
  lost_ = true;
  ++lost_frames_;
  const Eigen::Isometry3d T_extrapolated = motion_.predict(stamp, options_.max_extrapolation_s);
  std::size_t ranged = 0;
  for (const FrameFeature& f : features) ranged += f.range_m.has_value();
  if (metric_ && options_.reinit_lost_frames > 0 && lost_frames_ >= options_.reinit_lost_frames &&
      ranged >= static_cast<std::size_t>(options_.min_init_points)) {
    // Re-initialise: a new map from this frame's ranges at the
    // extrapolated pose, in the old world frame (the trajectory goes on).
    const double lost_s = motion_.dt_s(stamp);
    // Extrapolated from poses that may already carry an earlier re-anchoring's error.
    Matrix6d cov = extrapolation_covariance(lost_s, options_);
    if (reanchor_) cov += propagate_anchor_covariance(reanchor_->covariance, reanchor_->T_world_rig, T_extrapolated);
    reanchor_ = Reanchor{T_extrapolated, cov, lost_s};
    ba_job_.reset();  // joins; its result belongs to the old map
    keyframes_.clear();
    out->culled_points = map_.size();
    map_.clear();
    tracks_.clear();
    for (const FrameFeature& f : features)
      if (f.range_m) add_lidar_point(f, T_extrapolated);
      else add_track_view(f, T_extrapolated * T_rig_cam_[f.camera_index]);
    lost_ = false;
    lost_frames_ = 0;
    out->status = TrackingStatus::relocalised;
    out->metric = true;
    out->message = "re-initialised from LiDAR ranges at the constant-velocity extrapolation (" + out->message + ")";
    out->T_world_rig = T_extrapolated;
    out->is_keyframe = true;
    out->new_points_lidar = ranged;
    out->num_map_points = map_.size();
    out->map_version = ++map_version_;
    motion_.push(stamp, T_extrapolated);
    out->covariance = Matrix6d::Zero();  // the new map's own frame: exact; apply_reanchor adds the anchor's
    apply_reanchor(out);
    kf_stamp_ = stamp;
    kf_T_world_rig_ = T_extrapolated;
    kf_inliers_ = ranged;
    last_inliers_ = 0;  // a new map: no previous inlier count to compare with
    return;
  }
  out->status = TrackingStatus::lost;
  out->metric = metric_;
  out->T_world_rig = T_extrapolated;
  out->num_map_points = map_.size();
  out->map_version = map_version_;  // the motion model keeps the last tracked poses
}

void PanoramicOdometry::apply_reanchor(OdometryOutput* out) const {
  if (!reanchor_) return;
  out->covariance += propagate_anchor_covariance(reanchor_->covariance, reanchor_->T_world_rig, out->T_world_rig);
  double sigma_m = 0, sigma_rad = 0;
  if (!beyond_noise_gates(out->covariance, options_, &sigma_m, &sigma_rad)) return;
  const bool good = out->status == TrackingStatus::tracking_metric || out->status == TrackingStatus::relocalised ||
                    out->status == TrackingStatus::tracking_up_to_scale;
  if (good) out->status = TrackingStatus::degraded;
  const std::string why = fmt::format(
      "on a map re-initialised at a pose extrapolated over {:.2f} s lost: global pose uncertain "
      "(sigma {:.2f} m / {:.1f} deg)",
      reanchor_->lost_s, sigma_m, sigma_rad * 180.0 / M_PI);
  out->message = out->message.empty() ? why : out->message + "; " + why;
}

}  // namespace omnislam::estimation
