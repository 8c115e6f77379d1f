// The pose of a frame: from the constant-velocity prediction, or from
// P3P-RANSAC when too few associations agree with it (or while lost), then
// the pose-only optimisation on every association, then the pose guard
// (pose_guard.hpp): never accept a wrong pose.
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
  if (options_.guard) guard_pose(assoc, T_pred, stamp, &solved, out);
  return solved;
}

void PanoramicOdometry::guard_pose(const Association& assoc, const Eigen::Isometry3d& T_pred, TimeNs stamp,
                                   SolvedPose* solved, OdometryOutput* out) const {
  // The jump gate needs a velocity (two tracked poses, not lost); the inlier
  // drop a previous tracked frame.
  const bool predicted = !lost_ && motion_.prev().has_value();
  const std::optional<Eigen::Isometry3d> T_gate = predicted ? std::optional(T_pred) : std::nullopt;
  const std::size_t prev_inliers = lost_ ? 0 : last_inliers_;
  const double dt_s = motion_.dt_s(stamp);
  solved->check = check_pose(solved->est, assoc.obs.size(), prev_inliers, T_gate, dt_s, metric_, options_);
  if (!solved->check.fired()) return;
  out->guard_fired = true;
  const std::string first = solved->check.describe();
  // Re-solve: the solved pose, the prediction, constant position and RANSAC
  // from scratch; the most inliers over all associations wins.
  std::vector<PoseStart> starts = {{"solved", solved->est.T_world_rig}, {"prediction", T_pred}};
  if (!motion_.empty()) starts.push_back({"constant position", motion_.hold()});
  const std::uint64_t seed = options_.ransac.seed + 0x9e3779b97f4a7c15ULL + static_cast<std::uint64_t>(frame_index_);
  std::string winner = "solved";
  if (auto r = resolve_pose(assoc.obs, T_rig_cam_, starts, options_, seed);
      r && r->estimate.num_inliers > solved->est.num_inliers &&
      r->estimate.num_inliers >= static_cast<std::size_t>(options_.min_tracking_inliers)) {
    solved->est = std::move(r->estimate);
    winner = r->start;
  }
  solved->check = check_pose(solved->est, assoc.obs.size(), prev_inliers, T_gate, dt_s, metric_, options_);
  solved->degraded = solved->check.doubtful();
  out->message = "pose guard: " + first + "; re-solved (best start: " + winner + "): " +
                 solved->check.describe() + (solved->degraded ? "; still doubtful: degraded" : "; accepted");
}

void PanoramicOdometry::accept_pose(const SolvedPose& solved, bool was_lost, OdometryOutput* out) {
  const PoseEstimate& est = solved.est;
  lost_frames_ = 0;
  lost_ = false;
  out->metric = metric_;
  out->T_world_rig = est.T_world_rig;
  out->num_inliers = est.num_inliers;
  if (solved.degraded) {
    out->status = TrackingStatus::degraded;  // out->message says why
    out->covariance = degraded_covariance(est.covariance, solved.check, options_);
    return;
  }
  out->status = was_lost ? TrackingStatus::relocalised
                         : (metric_ ? TrackingStatus::tracking_metric : TrackingStatus::tracking_up_to_scale);
  if (!out->guard_fired) out->message.clear();  // else: what the guard saw and did
  out->covariance = est.covariance;
}

}  // namespace omnislam::estimation
