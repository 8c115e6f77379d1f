// The local map after a tracked frame: point statistics and feedback,
// descriptors, refinement of triangulated points, fusion of LiDAR ranges,
// new points (LiDAR ranges and triangulation), culling.
#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "fusion/estimation/panoramic_odometry.hpp"

namespace omnislam::estimation {

void PanoramicOdometry::update_point_statistics(const Association& assoc, const PoseEstimate& est,
                                                bool count_in_map, OdometryOutput* out) {
  const std::vector<BearingObservation>& obs = assoc.obs;
  std::vector<double> sq(T_rig_cam_.size(), 0.0);
  for (std::size_t k = 0; k < obs.size(); ++k) {
    OdometryMapPoint& mp = map_[obs[k].feature_id];
    mp.last_seen_frame = frame_index_;
    CameraResidualStats& cs = out->cameras[obs[k].camera_index];
    if (est.inlier[k]) {
      mp.inliers += count_in_map;
      ++cs.inliers;
      sq[obs[k].camera_index] += est.error_rad[k] * est.error_rad[k];
      out->inlier_ids.push_back(obs[k].feature_id);
    } else {
      mp.outliers += count_in_map;
      ++cs.outliers;
      out->outlier_ids.push_back(obs[k].feature_id);
    }
  }
  for (std::size_t c = 0; c < T_rig_cam_.size(); ++c)
    if (out->cameras[c].inliers > 0) out->cameras[c].rms_residual_rad = std::sqrt(sq[c] / out->cameras[c].inliers);
}

void PanoramicOdometry::update_descriptors(const std::vector<FrameFeature>& features, const Association& assoc,
                                           const PoseEstimate& est) {
  std::unordered_map<std::uint64_t, const FrameFeature*> by_id;
  for (const FrameFeature& f : features)
    if (f.has_descriptor) by_id[f.feature_id] = &f;
  for (std::size_t k = 0; k < assoc.obs.size(); ++k) {
    if (!est.inlier[k]) continue;
    const auto it = by_id.find(assoc.obs[k].feature_id);
    if (it == by_id.end()) continue;
    OdometryMapPoint& mp = map_[assoc.obs[k].feature_id];
    mp.has_descriptor = true;
    mp.descriptor = it->second->descriptor;
  }
}

// A triangulated point's depth from its first views is poor (1 deg
// parallax: ~8 % of the distance); every new view within refine_gate_rad of
// the prediction is added and the point is re-triangulated from all its
// views. A view that spoils the fit is dropped again; a successful refit
// clears the outlier count.
void PanoramicOdometry::refine_points(const Association& assoc, const PoseEstimate& est) {
  const std::vector<BearingObservation>& obs = assoc.obs;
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
}

void PanoramicOdometry::fuse_lidar_ranges(const std::vector<FrameFeature>& features, const Association& assoc,
                                          const PoseEstimate& est) {
  const Eigen::Isometry3d& T_world_rig = est.T_world_rig;
  for (std::size_t k = 0; k < assoc.obs.size(); ++k) {
    if (!est.inlier[k]) continue;
    const FrameFeature& f = features[assoc.feature[k]];
    OdometryMapPoint& mp = map_[f.feature_id];
    if (!f.range_m || !mp.from_lidar) continue;
    const Eigen::Vector3d p_new = T_world_rig * T_rig_cam_[f.camera_index] * Eigen::Vector3d(*f.range_m * f.bearing_cam);
    mp.fused = std::min<std::uint32_t>(mp.fused + 1, static_cast<std::uint32_t>(options_.max_fused_ranges));
    mp.p_world += (p_new - mp.p_world) / static_cast<double>(mp.fused);
  }
}

// Features not in the map collect views (pose, bearing, range); from two
// views on they are triangulated, with their LiDAR ranges as priors (no
// parallax needed then). A view that disagrees (an outlier bearing) makes the
// attempt fail; the track then restarts from its newest view.
void PanoramicOdometry::triangulate_new_points(const std::vector<FrameFeature>& features,
                                               const Eigen::Isometry3d& T_world_rig, OdometryOutput* out) {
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
    if (ranged) set_origin(&mp, f.camera_index, T_world_rig);
    map_[f.feature_id] = mp;
    tracks_.erase(f.feature_id);
    ++(ranged ? out->new_points_lidar : out->new_points_triangulated);
  }
}

void PanoramicOdometry::cull(OdometryOutput* out) {
  for (auto it = map_.begin(); it != map_.end();) {
    const OdometryMapPoint& mp = it->second;
    const std::uint32_t checks = mp.inliers + mp.outliers;
    const bool bad = checks >= static_cast<std::uint32_t>(options_.cull_min_checks) &&
                     static_cast<double>(mp.outliers) > options_.cull_max_outlier_ratio * static_cast<double>(checks);
    const bool stale = frame_index_ - mp.last_seen_frame > options_.cull_unseen_frames;
    if (bad || stale) {
      it = map_.erase(it);
      ++out->culled_points;
    } else {
      ++it;
    }
  }
  for (auto it = tracks_.begin(); it != tracks_.end();)
    it = frame_index_ - it->second.last_seen_frame > 2 ? tracks_.erase(it) : std::next(it);
}

// Only ranged points get an origin: a LiDAR point is the ray of one camera
// at one pose, so a rotation of that camera turns it about that centre. A
// point triangulated from bearings alone moves otherwise (its rays from
// several centres turn); given origins too, they made the real-sensor loop
// worse (0.040 -> 0.048 m, docs/estimation.md).
void PanoramicOdometry::set_origin(OdometryMapPoint* mp, std::uint32_t camera,
                                   const Eigen::Isometry3d& T_world_rig) const {
  if (!refiner_.enabled()) return;
  mp->origin = PointOrigin{camera,
                           mp->p_world,
                           (T_world_rig * T_rig_cam_[camera]).translation(),
                           T_world_rig.linear(),
                           refiner_.correction(camera),
                           mp->sigma_m};
}

void PanoramicOdometry::refine_extrinsics(const Association& assoc, const PoseEstimate& est, OdometryOutput* out) {
  std::vector<RefinementObservation> obs;
  obs.reserve(assoc.obs.size());
  for (std::size_t k = 0; k < assoc.obs.size(); ++k) {
    if (!est.inlier[k]) continue;
    const auto it = map_.find(assoc.obs[k].feature_id);
    if (it == map_.end() || !it->second.origin) continue;
    obs.push_back({assoc.obs[k].camera_index, assoc.obs[k].bearing_cam, *it->second.origin});
  }
  refiner_.add_frame(obs, est.T_world_rig);
  std::vector<Eigen::Vector3d> before(T_rig_cam_.size());
  for (std::size_t c = 0; c < T_rig_cam_.size(); ++c) before[c] = refiner_.correction(c);
  if (!refiner_.update()) return;
  for (std::size_t c = 0; c < T_rig_cam_.size(); ++c) T_rig_cam_[c].linear() = refiner_.T_rig_cam()[c].linear();
  // The map follows: a ranged point turns about its origin centre with its
  // camera's change (the refiner's model), so the points already made agree
  // with the new rotations instead of pulling the next poses back.
  for (auto& [id, mp] : map_) {
    if (!mp.origin) continue;
    const PointOrigin& o = *mp.origin;
    const Eigen::Vector3d change = refiner_.correction(o.camera) - before[o.camera];
    if (change.isZero(0.0)) continue;
    mp.p_world = o.c_world + so3_exp(o.R_world_rig * change) * (mp.p_world - o.c_world);
  }
  out->extrinsics_refined = true;
}

}  // namespace omnislam::estimation
