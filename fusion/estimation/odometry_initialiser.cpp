// Initialisation: from LiDAR ranges (metric, world = the rig at this frame)
// or, without enough ranges, from two views on bearings (up to scale).
#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "common/geometry/bearing_ransac.hpp"
#include "fusion/estimation/panoramic_odometry.hpp"

namespace omnislam::estimation {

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
  set_origin(&mp, f.camera_index, T_world_rig);
  map_[f.feature_id] = mp;
}

void PanoramicOdometry::add_track_view(const FrameFeature& f, const Eigen::Isometry3d& T_world_cam) {
  Track& t = tracks_[f.feature_id];
  t.camera_index = f.camera_index;
  t.last_seen_frame = frame_index_;
  t.views.push_back({T_world_cam, f.bearing_cam, std::nullopt, 0.0});
}

void PanoramicOdometry::initialise(const std::vector<FrameFeature>& features, TimeNs stamp, OdometryOutput* out) {
  std::size_t ranged = 0;
  for (const FrameFeature& f : features) ranged += f.range_m.has_value();
  if (ranged < static_cast<std::size_t>(options_.min_init_points)) {
    out->status = TrackingStatus::initialising;
    out->message = ranged == 0
                       ? "no LiDAR range in this frame: cannot initialise metrically"
                       : "only " + std::to_string(ranged) + " features with a LiDAR range, min_init_points is " +
                             std::to_string(options_.min_init_points) + ": cannot initialise metrically";
    if (options_.two_view_init) {
      std::string metric_msg = out->message;
      if (try_two_view_init(features, stamp, out)) return;
      out->message = metric_msg + "; " + out->message;
    }
    return;
  }
  metric_ = true;
  for (const FrameFeature& f : features)
    if (f.range_m) add_lidar_point(f, Eigen::Isometry3d::Identity());
  initialised_ = true;
  out->status = TrackingStatus::tracking_metric;
  out->metric = true;
  out->T_world_rig = Eigen::Isometry3d::Identity();
  out->covariance = Matrix6d::Zero();  // the gauge: frame 0 defines the world
  out->is_keyframe = true;
  out->new_points_lidar = ranged;
  out->num_map_points = map_.size();
  out->map_version = ++map_version_;
  motion_.push(stamp, out->T_world_rig);
  kf_stamp_ = stamp;
  kf_T_world_rig_ = out->T_world_rig;
  kf_inliers_ = ranged;
  last_inliers_ = 0;  // a new map: no previous inlier count to compare with
  // Unranged features start tracks for triangulation.
  for (const FrameFeature& f : features)
    if (!f.range_m) add_track_view(f, T_rig_cam_[f.camera_index]);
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
  motion_.set(MotionModel::StampedPose{init_ref_->stamp, Eigen::Isometry3d::Identity()},
              MotionModel::StampedPose{stamp, T_world_rig});
  kf_stamp_ = stamp;
  kf_T_world_rig_ = T_world_rig;
  kf_inliers_ = out->num_inliers > 0 ? out->num_inliers : map_.size();
  last_inliers_ = 0;  // a new map: no previous inlier count to compare with
  for (const FrameFeature& f : features)
    if (!map_.count(f.feature_id)) add_track_view(f, T_world_rig * T_rig_cam_[f.camera_index]);
  init_ref_.reset();
  return true;
}

}  // namespace omnislam::estimation
