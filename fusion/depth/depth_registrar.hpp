// LiDAR depth for visual features: the composition of the depth room
// (one class, one config; services/depth_registration is a thin DDS shell).
//
// add_scan() keeps the last few sweeps; add_pose() feeds the pose history
// used for motion compensation. register_features() takes the unit bearings
// of one camera's features at one exposure and returns a FeatureDepth per
// bearing: the scan closest in time to the exposure is moved into the rig
// frame at the exposure (each point with the rig pose at its own time:
// de-skew and time association in one step; no poses = no compensation),
// into the camera, reduced to the camera's field of view, indexed by
// bearing, and every feature gets the plane through the neighbours of the
// range layer its nearest LiDAR point is on, intersected with its ray, or
// no depth at an occlusion edge (docs/depth-registration.md).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "common/camera/rig.hpp"
#include "common/core/result.hpp"
#include "fusion/depth/depth_config.hpp"
#include "fusion/depth/depth_types.hpp"
#include "fusion/depth/pose_history.hpp"

namespace omnislam::depth {

class AngularIndex;

/// Largest angle between +z and a bearing of the camera's valid area [rad],
/// found by unprojecting the border, a grid over the image and the valid
/// circle (> pi/2 for fisheyes beyond 180 deg).
double effective_fov_rad(const Camera& camera);

/// Median vertical spacing between neighbouring beams [rad], from the
/// elevations of the points per ring; 0 when the scan has no rings (or too
/// few points per ring to tell).
double estimate_beam_spacing_rad(const LidarScan& scan);

class DepthRegistrar {
 public:
  struct ScanReport {
    std::size_t points_in = 0;   ///< points in the message
    std::size_t bad_points = 0;  ///< NaN / inf / (0, 0, 0), dropped
    double beam_spacing_rad = 0; ///< measured (0 = unknown)
    double radius_rad = 0;       ///< neighbourhood radius this scan will use
  };

  /// Fails (naming the key) for a bad config, and for a rig without cameras
  /// or without a LiDAR (T_rig_lidar is needed).
  static Result<std::unique_ptr<DepthRegistrar>> create(const DepthConfig& config, const Rig& rig);
  ~DepthRegistrar();

  /// Drops bad points (counted in the report) and keeps the scan. Fails for
  /// per-point arrays of the wrong length and for a scan without a single
  /// valid point; such a scan is not kept.
  Result<ScanReport> add_scan(LidarScan scan);
  /// A pose of the rig (e.g. from omnislam/rig/pose) for motion compensation.
  Status add_pose(TimeNs t, const Eigen::Isometry3d& T_world_rig);
  /// True once add_pose() has accepted a pose (the history is never emptied,
  /// only its oldest poses dropped): scans can be de-skewed where the poses
  /// reach their sweep. False for a new registrar (a new calibration).
  bool has_poses() const { return !poses_.empty(); }

  /// Fails only for an unknown camera index. Per-feature problems are
  /// statuses; no scan within max_scan_age_ns gives kStaleScan for all.
  Result<FrameDepth> register_features(int camera_index, TimeNs exposure_ns,
                                       const std::vector<Eigen::Vector3f>& bearing_cam);

  /// True when a kept scan's sweep ends at or after `exposure_ns` (the scan
  /// covering the exposure is there; a later one will not be closer).
  bool has_scan_covering(TimeNs exposure_ns) const;
  /// Scans kept for time association.
  std::size_t num_scans() const { return scans_.size(); }

  const DepthConfig& config() const { return config_; }
  int num_cameras() const { return static_cast<int>(cameras_.size()); }
  const DepthTiming& timing() const { return timing_; }
  void reset_timing() { timing_ = {}; }

 private:
  struct StoredScan;
  struct RigCloud;
  struct CameraView;
  struct CameraGeometry {
    Camera camera;
    Eigen::Matrix3f R_cam_rig;
    Eigen::Vector3f t_cam_rig;
    double cone_rad = M_PI;  ///< field of view + largest neighbourhood radius
  };

  DepthRegistrar(const DepthConfig& config, const Rig& rig);
  const StoredScan* closest_scan(TimeNs exposure_ns, TimeNs* distance) const;
  std::shared_ptr<const RigCloud> rig_cloud(const StoredScan& scan, TimeNs exposure_ns);
  std::shared_ptr<const CameraView> camera_view(const StoredScan& scan, int camera, TimeNs exposure_ns);
  FeatureDepth estimate(const CameraView& view, const Eigen::Vector3f& bearing, double radius_rad);
  FeatureDepth estimate_once(const CameraView& view, const Eigen::Vector3f& bearing, double radius_rad);

  DepthConfig config_;
  std::vector<CameraGeometry> cameras_;
  Eigen::Isometry3d T_rig_lidar_ = Eigen::Isometry3d::Identity();
  PoseHistory poses_;
  std::uint64_t pose_version_ = 0;
  std::deque<std::shared_ptr<StoredScan>> scans_;
  // Caches (non-const so that an evicted entry's buffers can be reused by
  // the next one: fresh 100 k-point buffers cost more in page faults than
  // the transforms that fill them).
  std::deque<std::shared_ptr<RigCloud>> clouds_;
  std::deque<std::shared_ptr<CameraView>> views_;
  DepthTiming timing_;
  // scratch (no allocation per feature)
  std::vector<std::uint32_t> neighbours_;
  std::vector<std::pair<float, std::uint32_t>> by_range_;
  std::vector<Eigen::Vector3d> points_;
  std::vector<float> chord2_, chord2_sorted_;
  std::vector<int> layer_;
  std::vector<std::uint8_t> seed_;
};

}  // namespace omnislam::depth
