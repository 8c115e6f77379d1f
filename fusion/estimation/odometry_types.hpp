// The odometry's value types: a frame's features in, the per-frame output,
// the local map's points (PanoramicOdometry, panoramic_odometry.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "common/core/time.hpp"
#include "fusion/estimation/extrinsics_refinement.hpp"
#include "fusion/estimation/se3.hpp"
#include "fusion/estimation/triangulation.hpp"

namespace omnislam::estimation {

/// One feature of one camera in one frame (cf. msg::Observation).
///
/// Preconditions (the caller validates; the pose optimiser node does it
/// once, where SelectedFeatures enters it, and drops what fails;
/// PanoramicOdometry only asserts): camera_index a camera of the rig,
/// bearing_cam finite with |norm - 1| <= 1e-3, feature_id unique in the
/// frame, range_m (when set) finite and > 0 with range_sigma_m finite and > 0.
struct FrameFeature {
  std::uint64_t feature_id = 0;   ///< stable while tracked; the map point's key
  std::uint32_t camera_index = 0;
  Eigen::Vector3d bearing_cam = Eigen::Vector3d::UnitZ();  ///< unit
  std::optional<double> range_m;  ///< LiDAR range along bearing_cam from the camera centre [m]
  double range_sigma_m = 0.0;     ///< 1-sigma of range_m [m], > 0 when range_m is set
  bool has_descriptor = false;    ///< descriptor is valid (ORB, computed this frame or earlier)
  std::array<std::uint8_t, 32> descriptor{};  ///< ORB (rBRIEF, 256 bits)
};

struct OdometryFrame {
  TimeNs stamp = 0;  ///< exposure time [ns], strictly increasing
  std::vector<FrameFeature> features;
};

/// Mirrors msg::TrackingState. `degraded`: a pose the guard could not
/// confirm (inlier collapse or a jump against the motion model that a
/// re-solve did not resolve): published with an inflated covariance, not
/// used for mapping, never reported as tracking (docs/estimation.md).
enum class TrackingStatus { initialising, tracking_metric, tracking_up_to_scale, lost, relocalised, degraded };
const char* to_string(TrackingStatus status);

/// Mirrors msg::CameraResidual.
struct CameraResidualStats {
  std::uint32_t camera_index = 0;
  std::uint32_t inliers = 0;
  std::uint32_t outliers = 0;
  double rms_residual_rad = 0.0;  ///< RMS angular error of the inliers [rad]
};

struct OdometryOutput {
  TimeNs stamp = 0;
  TrackingStatus status = TrackingStatus::initialising;
  bool metric = false;        ///< map and pose in metres (LiDAR-initialised)
  std::string message;        ///< why initialising / lost; empty when tracking
  Eigen::Isometry3d T_world_rig = Eigen::Isometry3d::Identity();
  /// RigPose.covariance convention (right perturbation, (rho, phi)).
  /// Large (1e6 * I) while initialising or lost.
  Matrix6d covariance = 1e6 * Matrix6d::Identity();
  std::size_t num_observations = 0;  ///< associated with map points
  std::size_t num_inliers = 0;
  bool is_keyframe = false;
  bool used_ransac = false;
  /// The pose guard fired (inlier collapse / jump) and re-solved from
  /// several hypotheses; `status` is degraded when it stayed doubtful.
  bool guard_fired = false;
  std::vector<std::uint64_t> inlier_ids;   ///< feature ids (TrackingFeedback.inlier_ids)
  std::vector<std::uint64_t> outlier_ids;  ///< feature ids (TrackingFeedback.outlier_ids)
  std::vector<CameraResidualStats> cameras;  ///< one per rig camera
  std::size_t num_map_points = 0;
  std::size_t new_points_lidar = 0;
  std::size_t new_points_triangulated = 0;
  std::size_t culled_points = 0;
  /// Ranges above max_range_m (a setting, not a validity check): the range
  /// is dropped, the bearing kept.
  std::size_t ranges_beyond_max = 0;
  std::uint64_t map_version = 0;      ///< increments whenever the map changes
  /// Features not associated by id that were matched by ORB descriptor to a
  /// map point (which then takes the feature's id).
  std::size_t refound = 0;
  // Local bundle adjustment (local_ba_keyframes >= 2).
  bool ba_started = false;    ///< a local BA was started at this keyframe
  bool ba_applied = false;    ///< a local BA result (poses + points) was applied in this frame
  double ba_wait_ms = 0.0;    ///< wall time this frame waited for the BA worker to finish [ms] (0 when it had)
  /// The extrinsics refinement changed the cameras' rotations after this frame.
  bool extrinsics_refined = false;
};

/// A point of the local map (cf. msg::MapPoint).
struct OdometryMapPoint {
  std::uint64_t feature_id = 0;
  std::uint32_t camera_index = 0;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  double sigma_m = 0.0;      ///< 1-sigma position uncertainty [m] (largest axis)
  bool from_lidar = false;
  std::uint32_t inliers = 0;   ///< frames it was an inlier
  std::uint32_t outliers = 0;  ///< frames it was an outlier
  std::int64_t last_seen_frame = 0;
  std::uint32_t fused = 1;     ///< ranges averaged into p_world (LiDAR points)
  std::vector<TriangulationView> views;  ///< triangulated points: the views of the last fit
  bool has_descriptor = false;           ///< descriptor is valid
  std::array<std::uint8_t, 32> descriptor{};  ///< ORB of the latest inlier observation with one
  /// The point as it was made, for the extrinsics refinement (set for
  /// ranged points while it is enabled).
  std::optional<PointOrigin> origin;
};

}  // namespace omnislam::estimation
