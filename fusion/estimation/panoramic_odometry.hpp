// PanoramicOdometry: the estimator's in-process tracking front-end.
//
// Fed one frame at a time with every camera's observations (feature id,
// camera index, bearing_cam, optional LiDAR range), it keeps a local map of
// points keyed by feature id and estimates T_world_rig per frame:
//   frame 0: features with a range become metric map points (world = rig
//            frame at frame 0);
//   then:    constant-velocity prediction -> association by feature id ->
//            P3P-RANSAC when the prediction is poor -> pose-only
//            optimisation -> new points from LiDAR ranges and from
//            triangulation (parallax check) -> keyframe decision -> culling.
// Its output carries what RigPose and TrackingFeedback publish.
//
// Without LiDAR: a two-view initialisation on bearings, then tracking up to
// scale (status tracking_up_to_scale, metric = false). Local BA (optional)
// runs in a worker thread, applied at the next keyframe.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>

#include "common/camera/rig.hpp"
#include "common/core/result.hpp"
#include "common/core/time.hpp"
#include "fusion/estimation/local_ba.hpp"
#include "fusion/estimation/pose_optimizer.hpp"
#include "fusion/estimation/ransac_pose.hpp"
#include "fusion/estimation/se3.hpp"
#include "fusion/estimation/triangulation.hpp"

namespace omnislam::estimation {

/// One feature of one camera in one frame (cf. msg::Observation).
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

/// Mirrors msg::TrackingState.
enum class TrackingStatus { initialising, tracking_metric, tracking_up_to_scale, lost, relocalised };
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
  std::vector<std::uint64_t> inlier_ids;   ///< feature ids (TrackingFeedback.inlier_ids)
  std::vector<std::uint64_t> outlier_ids;  ///< feature ids (TrackingFeedback.outlier_ids)
  std::vector<CameraResidualStats> cameras;  ///< one per rig camera
  std::size_t num_map_points = 0;
  std::size_t new_points_lidar = 0;
  std::size_t new_points_triangulated = 0;
  std::size_t culled_points = 0;
  std::size_t rejected_features = 0;  ///< invalid input (unknown camera, NaN, bad range, duplicate id): the sum of the four below
  std::size_t rejected_unknown_camera = 0;  ///< camera_index not a camera of the rig (feature dropped)
  std::size_t rejected_bad_bearing = 0;     ///< non-finite or non-unit bearing_cam (feature dropped)
  std::size_t rejected_bad_range = 0;       ///< range not finite / <= 0 / > max_range_m or sigma <= 0 (range dropped, bearing kept)
  std::size_t rejected_duplicate_id = 0;    ///< feature id seen earlier in the same frame (later copies dropped)
  std::uint64_t map_version = 0;      ///< increments whenever the map changes
  /// Features not associated by id that were matched by ORB descriptor to a
  /// map point (which then takes the feature's id).
  std::size_t refound = 0;
  // Local bundle adjustment (local_ba_keyframes >= 2).
  bool ba_started = false;    ///< a local BA was started at this keyframe
  bool ba_applied = false;    ///< a local BA result (poses + points) was applied in this frame
  double ba_wait_ms = 0.0;    ///< wall time this frame waited for the BA worker to finish [ms] (0 when it had)
};

struct OdometryOptions {
  PoseOptimizerOptions pose;
  RansacPoseOptions ransac;
  TriangulationOptions triangulation;
  int min_init_points = 30;          ///< ranged features needed to initialise, >= 3
  int min_tracking_inliers = 15;     ///< fewer -> lost, >= pose.min_inliers
  /// Run RANSAC when fewer than this fraction of the associations agree with
  /// the prediction (within ransac.inlier_threshold_rad). In [0, 1].
  double ransac_below_support = 0.6;
  /// New map points from LiDAR ranges on features that are not in the map
  /// (after frame 0: from two agreeing views, range priors in the
  /// triangulation); false: only frame 0's ranges and triangulation.
  bool lidar_points_every_frame = true;
  /// Average new inlier ranges into LiDAR map points (running mean).
  bool fuse_lidar_ranges = true;
  int max_fused_ranges = 20;  ///< the running mean's window (1/n gain floor), >= 1
  double max_range_m = 200.0;        ///< ranges above are ignored [m], > 0
  int max_track_views = 8;           ///< views kept per feature / triangulated point (first + newest), >= 2
  /// A triangulated point takes a new view (and is re-triangulated) when the
  /// observation is within this angle of its prediction [rad]. > 0.
  double refine_gate_rad = 0.05;
  double keyframe_max_interval_s = 1.0;  ///< keyframe at least this often [s], > 0
  /// Keyframe when the median parallax of the inliers since the last
  /// keyframe reaches this [rad]. > 0.
  double keyframe_min_parallax_rad = 3.0 * M_PI / 180.0;
  /// Keyframe when inliers drop below this fraction of the last keyframe's. In (0, 1].
  double keyframe_inlier_ratio = 0.7;
  /// Local bundle adjustment at every keyframe over the newest this many
  /// keyframes (oldest fixed; LiDAR ranges as robust priors), see
  /// local_ba_async. 0 = off (default: it did not improve the simulator
  /// loop, docs/estimation.md), else >= 2.
  int local_ba_keyframes = 0;
  /// true: the BA started at keyframe k runs in a worker thread on a copy of
  /// the window and its result is applied at keyframe k+1 (joining the
  /// worker there if needed): deterministic, tracking waits only when the BA
  /// is slower than the keyframe interval. false: synchronous in process().
  bool local_ba_async = true;
  LocalBaOptions local_ba;
  // --- No-LiDAR two-view initialisation (up to scale).
  /// Without min_init_points ranged features, initialise from two views:
  /// relative pose on bearings (RANSAC on the essential matrix, bearings
  /// rotated into the rig frame), |t| = 1 map unit, then track up to scale.
  bool two_view_init = true;
  /// Median rotation-compensated angle between the two views' rays of the
  /// RANSAC inliers needed to initialise [rad]. > 0.
  double init_min_parallax_rad = 2.0 * M_PI / 180.0;
  /// The reference view is replaced by the current frame after this many
  /// frames without success (or when fewer than min_init_points ids match). >= 1.
  int init_max_frames = 30;
  /// Essential-matrix RANSAC threshold (epipolar angle) [rad]. > 0.
  double init_ransac_threshold_rad = 3e-3;
  // --- Re-finding map points by ORB descriptor.
  /// Match features not associated by id to map points whose predicted
  /// bearing (in the feature's camera) is within refind_window_rad.
  bool refind = true;
  double refind_window_rad = 0.02;  ///< search window around the predicted bearing [rad], > 0
  int refind_max_hamming = 50;      ///< largest Hamming distance of a match [bits], in [0, 256]
  /// Best distance < refind_ratio x second best (among the window's candidates). In (0, 1].
  double refind_ratio = 0.8;
  // --- Recovery.
  /// After this many consecutive lost frames, a frame with >= min_init_points
  /// LiDAR ranges re-initialises the map (metric mode): a new map at the
  /// constant-velocity extrapolation of the last tracked poses, in the old
  /// world frame (status relocalised). 0 = never.
  int reinit_lost_frames = 3;
  /// While lost, the pose is extrapolated with the last velocity for at most
  /// this long, then held [s]. >= 0.
  double max_extrapolation_s = 3.0;
  int cull_min_checks = 4;           ///< culling looks at points checked this often, >= 1
  double cull_max_outlier_ratio = 0.5;  ///< cull when outliers / checks exceed it, in (0, 1]
  int cull_unseen_frames = 50;       ///< cull points not observed for this many frames, >= 1

  Status validate() const;  ///< names the bad key ("odometry.<key>: ..."; nested pose_optimizer./ransac_pose./triangulation.)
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
};

class PanoramicOdometry {
 public:
  /// Errors: invalid options, a rig without cameras.
  static Result<PanoramicOdometry> create(const RigExtrinsics& T_rig_cam, const OdometryOptions& options = {});
  static Result<PanoramicOdometry> create(const Rig& rig, const OdometryOptions& options = {});

  PanoramicOdometry(PanoramicOdometry&&) noexcept;
  PanoramicOdometry& operator=(PanoramicOdometry&&) noexcept;
  ~PanoramicOdometry();  ///< joins a running BA worker

  /// One frame. Errors only for a frame that cannot be used at all
  /// (stamp not after the previous frame's); bad features are dropped and
  /// counted in rejected_features.
  ///
  /// Without ranges the map cannot be initialised metrically: with
  /// two_view_init it initialises from two views once the parallax suffices
  /// and then tracks up to scale (status tracking_up_to_scale, metric false).
  Result<OdometryOutput> process(const OdometryFrame& frame);

  const std::unordered_map<std::uint64_t, OdometryMapPoint>& map() const { return map_; }
  bool initialised() const { return initialised_; }
  const OdometryOptions& options() const { return options_; }

 private:
  struct KeyframeRecord {
    TimeNs stamp = 0;
    Eigen::Isometry3d T_world_rig;
    std::vector<FrameFeature> features;  ///< in the map and not outliers at this keyframe
  };
  struct BaJob;  // a local BA on a copy of the window (panoramic_odometry.cpp)
  std::unique_ptr<BaJob> make_ba_job() const;
  /// Applies a finished job: window poses and points, the correction of the
  /// newest window keyframe to everything newer (poses, new points, tracks).
  bool apply_ba(BaJob& job, Eigen::Isometry3d* T_world_rig_current);

  struct Track {
    std::vector<TriangulationView> views;
    std::uint32_t camera_index = 0;
    std::int64_t last_seen_frame = 0;
  };

  PanoramicOdometry(RigExtrinsics T_rig_cam, OdometryOptions options);

  Eigen::Isometry3d predict(TimeNs stamp) const;
  /// Re-finds map points for features without an id match (descriptor,
  /// search window around the prediction); re-keys them. Returns the count.
  std::size_t refind_by_descriptor(const std::vector<FrameFeature>& features, const Eigen::Isometry3d& T_pred);
  /// The constant-velocity extrapolation of the last two tracked poses (also
  /// while lost), at most max_extrapolation_s beyond the last one.
  Eigen::Isometry3d extrapolate(TimeNs stamp) const;
  int lost_frames_ = 0;  // consecutive
  /// The no-LiDAR initialisation: reference view, then relative pose +
  /// triangulation once the parallax suffices. Fills out; true when initialised.
  bool try_two_view_init(const std::vector<FrameFeature>& features, TimeNs stamp, OdometryOutput* out);
  struct InitReference {
    TimeNs stamp = 0;
    std::int64_t frame = 0;
    std::unordered_map<std::uint64_t, FrameFeature> features;
  };
  std::optional<InitReference> init_ref_;
  bool metric_ = true;  // false after a two-view (up-to-scale) initialisation
  void add_lidar_point(const FrameFeature& f, const Eigen::Isometry3d& T_world_rig);

  RigExtrinsics T_rig_cam_;
  OdometryOptions options_;
  std::unordered_map<std::uint64_t, OdometryMapPoint> map_;
  std::unordered_map<std::uint64_t, Track> tracks_;
  bool initialised_ = false;
  bool lost_ = false;
  std::int64_t frame_index_ = -1;
  std::optional<TimeNs> last_stamp_;
  // The last two tracked poses (for the constant-velocity prediction).
  std::optional<std::pair<TimeNs, Eigen::Isometry3d>> pose_prev_, pose_last_;
  // Last keyframe.
  TimeNs kf_stamp_ = 0;
  Eigen::Isometry3d kf_T_world_rig_ = Eigen::Isometry3d::Identity();
  std::size_t kf_inliers_ = 0;
  std::uint64_t map_version_ = 0;
  std::deque<KeyframeRecord> keyframes_;  // local BA window
  std::unique_ptr<BaJob> ba_job_;         // started at the last keyframe, applied at the next
};

}  // namespace omnislam::estimation
