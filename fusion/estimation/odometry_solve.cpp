// The pose of a frame: from the constant-velocity prediction, or from
// P3P-RANSAC when too few associations agree with it (or while lost), then
// the pose-only optimisation on every association.
#include "fusion/estimation/panoramic_odometry.hpp"

namespace omnislam::estimation {

std::optional<PanoramicOdometry::SolvedPose> PanoramicOdometry::solve_pose(const Association& assoc,
                                                                         const Eigen::Isometry3d& T_pred, TimeNs stamp,
                                                                         OdometryOutput* out) {
  const std::vector<BearingObservation>& obs = assoc.obs;
  if (obs.size() < static_cast<std::size_t>(options_.min_tracking_inliers)) {
    out->message = "only " + std::to_string(obs.size()) +
                   " features associated with map points (min_tracking_inliers " +
                   std::to_string(options_.min_tracking_inliers) + ")";
    return std::nullopt;
  }
  std::size_t support = 0;
  for (const BearingObservation& o : obs)
    support += angular_error_rad(o, T_rig_cam_, T_pred) <= options_.ransac.inlier_threshold_rad;
  Eigen::Isometry3d T_init = T_pred;
  if (lost_ || static_cast<double>(support) < options_.ransac_below_support * static_cast<double>(obs.size())) {
    out->used_ransac = true;
    RansacPoseOptions ro = options_.ransac;
    ro.seed = options_.ransac.seed + static_cast<std::uint64_t>(frame_index_);
    const auto rs = ransac_rig_pose(obs, T_rig_cam_, ro,
                                    lost_ ? motion_.predict(stamp, options_.max_extrapolation_s) : T_pred);
    if (!rs) {
      out->message = rs.message();
      return std::nullopt;
    }
    T_init = rs->T_world_rig;
  }
  auto r = optimize_pose(obs, T_rig_cam_, T_init, options_.pose);
  if (!r || r->num_inliers < static_cast<std::size_t>(options_.min_tracking_inliers)) {
    out->message = r ? "only " + std::to_string(r->num_inliers) + " inliers (min_tracking_inliers " +
                           std::to_string(options_.min_tracking_inliers) + ")"
                     : r.message();
    return std::nullopt;
  }
  SolvedPose solved;
  solved.est = std::move(*r);
  return solved;
}

void PanoramicOdometry::accept_pose(const SolvedPose& solved, bool was_lost, OdometryOutput* out) {
  const PoseEstimate& est = solved.est;
  lost_frames_ = 0;
  lost_ = false;
  out->status = was_lost ? TrackingStatus::relocalised
                         : (metric_ ? TrackingStatus::tracking_metric : TrackingStatus::tracking_up_to_scale);
  out->metric = metric_;
  out->message.clear();
  out->T_world_rig = est.T_world_rig;
  out->covariance = est.covariance;
  out->num_inliers = est.num_inliers;
}

}  // namespace omnislam::estimation
