#include "fusion/estimation/panoramic_odometry.hpp"

#include <cassert>
#include <cmath>
#include <unordered_set>

#include "fusion/estimation/odometry_ba_job.hpp"

namespace omnislam::estimation {

const char* to_string(TrackingStatus status) {
  switch (status) {
    case TrackingStatus::initialising: return "initialising";
    case TrackingStatus::tracking_metric: return "tracking_metric";
    case TrackingStatus::tracking_up_to_scale: return "tracking_up_to_scale";
    case TrackingStatus::lost: return "lost";
    case TrackingStatus::relocalised: return "relocalised";
    case TrackingStatus::degraded: return "degraded";
  }
  return "?";
}

PanoramicOdometry::PanoramicOdometry(RigExtrinsics T_rig_cam, OdometryOptions options)
    : T_rig_cam_(std::move(T_rig_cam)),
      options_(std::move(options)),
      refiner_(T_rig_cam_, options_.extrinsics_refinement, options_.pose.bearing_sigma_rad) {}
PanoramicOdometry::PanoramicOdometry(PanoramicOdometry&&) noexcept = default;
PanoramicOdometry& PanoramicOdometry::operator=(PanoramicOdometry&&) noexcept = default;
PanoramicOdometry::~PanoramicOdometry() = default;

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

// The estimator, step by step; each step is a member defined in the file
// named in panoramic_odometry.hpp.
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

  const std::vector<FrameFeature> features = prepare_features(frame, &out);
  if (!initialised_) {
    initialise(features, frame.stamp, &out);
    return out;
  }

  // Predict (while lost: hold the last pose), associate, solve.
  const Eigen::Isometry3d T_pred = lost_ ? motion_.hold() : motion_.predict(frame.stamp);
  if (options_.refind && !lost_) out.refound = refind_by_descriptor(features, T_pred);
  const Association assoc = associate(features);
  out.num_observations = assoc.obs.size();
  const bool was_lost = lost_;
  const std::optional<SolvedPose> solved = solve_pose(assoc, T_pred, frame.stamp, &out);
  if (!solved) {
    on_lost(features, frame.stamp, &out);
    return out;
  }
  accept_pose(*solved, was_lost, &out);
  const PoseEstimate& est = solved->est;
  update_point_statistics(assoc, est, !solved->degraded, &out);
  if (solved->degraded) {  // published, but neither mapped nor extrapolated from
    finish_degraded(est, &out);
    apply_reanchor(&out);
    return out;
  }

  // Map: descriptors, refinement, fusion, new points.
  update_descriptors(features, assoc, est);
  refine_points(assoc, est);
  if (options_.fuse_lidar_ranges) fuse_lidar_ranges(features, assoc, est);
  triangulate_new_points(features, est.T_world_rig, &out);

  // Keyframe, local BA, culling.
  out.is_keyframe = decide_keyframe(assoc, est, frame.stamp);
  Eigen::Isometry3d T_world_rig_final = est.T_world_rig;
  if (out.is_keyframe && options_.local_ba_keyframes >= 2)
    T_world_rig_final = schedule_local_ba(features, est.T_world_rig, frame.stamp, &out);
  cull(&out);
  if (refiner_.enabled()) refine_extrinsics(assoc, est, &out);

  if (out.new_points_lidar + out.new_points_triangulated + out.culled_points > 0) ++map_version_;
  out.map_version = map_version_;
  out.num_map_points = map_.size();
  motion_.push(frame.stamp, T_world_rig_final);
  last_inliers_ = est.num_inliers;
  apply_reanchor(&out);
  return out;
}

void PanoramicOdometry::finish_degraded(const PoseEstimate& est, OdometryOutput* out) {
  out->map_version = map_version_;
  out->num_map_points = map_.size();
  last_inliers_ = est.num_inliers;  // the inlier-drop test compares with this frame once
}

std::vector<FrameFeature> PanoramicOdometry::prepare_features(const OdometryFrame& frame, OdometryOutput* out) const {
#ifndef NDEBUG  // the preconditions of FrameFeature: validated by the caller (the node), asserted here
  std::unordered_set<std::uint64_t> seen;
  for (const FrameFeature& f : frame.features) {
    assert(f.camera_index < T_rig_cam_.size() && "FrameFeature.camera_index: not a camera of the rig");
    assert(f.bearing_cam.allFinite() && std::abs(f.bearing_cam.norm() - 1.0) <= 1e-3 && "FrameFeature.bearing_cam: not unit");
    assert(seen.insert(f.feature_id).second && "FrameFeature.feature_id: twice in one frame");
    assert((!f.range_m || (std::isfinite(*f.range_m) && *f.range_m > 0.0 && std::isfinite(f.range_sigma_m) &&
                           f.range_sigma_m > 0.0)) && "FrameFeature.range_m / range_sigma_m: not finite > 0");
  }
#endif
  std::vector<FrameFeature> features = frame.features;
  for (FrameFeature& f : features) {
    f.bearing_cam.normalize();
    if (f.range_m && *f.range_m > options_.max_range_m) {
      ++out->ranges_beyond_max;
      f.range_m.reset();
    }
    if (initialised_ && !metric_) f.range_m.reset();  // up to scale: metric ranges do not fit the map
  }
  return features;
}

}  // namespace omnislam::estimation
