// OdometryOptions: every setting of PanoramicOdometry, documented next to
// its field; validate() names the bad key; odometry_config.hpp reads them
// from the `optimiser:` section of a YAML file.
#pragma once

#include <cmath>

#include "common/core/result.hpp"
#include "fusion/estimation/extrinsics_refinement.hpp"
#include "fusion/estimation/local_ba.hpp"
#include "fusion/estimation/pose_optimizer.hpp"
#include "fusion/estimation/ransac_pose.hpp"
#include "fusion/estimation/triangulation.hpp"

namespace omnislam::estimation {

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
  /// A re-initialised map inherits the extrapolation's error: its pose
  /// sigma after dt lost is 1/2 a dt^2 per axis with this a [m/s^2] (an
  /// unknown constant acceleration while lost), > 0 ...
  double reinit_accel_sigma_mps2 = 1.0;
  /// ... and 1/2 alpha dt^2 on the rotation with this alpha [rad/s^2], > 0.
  /// Every later pose on that map carries this covariance (propagated: a
  /// heading error grows into a position error with the distance) and is
  /// published degraded while it exceeds guard_min_jump_m / guard_min_jump_rad.
  double reinit_angular_accel_sigma_radps2 = 0.3;
  int cull_min_checks = 4;           ///< culling looks at points checked this often, >= 1
  double cull_max_outlier_ratio = 0.5;  ///< cull when outliers / checks exceed it, in (0, 1]
  int cull_unseen_frames = 50;       ///< cull points not observed for this many frames, >= 1
  // --- Pose guard (pose_guard.hpp): never accept a wrong pose.
  /// Check every solved pose for an inlier collapse or a jump against the
  /// motion model; when either shows, re-solve from several hypotheses and,
  /// if still doubtful, publish it degraded. false: accept as solved.
  bool guard = true;
  /// Collapse: inliers below this fraction of the associations. In [0, 1).
  double guard_min_inlier_ratio = 0.3;
  /// Collapse: inliers below this fraction of the previous frame's. In [0, 1).
  double guard_min_inlier_drop = 0.35;
  /// Jump gate on the translation: the solved pose may differ from the
  /// constant-velocity prediction by guard_min_jump_m + guard_max_accel_mps2 dt^2
  /// (a velocity change of a dt over the interval dt) [m/s^2]. > 0.
  double guard_max_accel_mps2 = 15.0;
  /// The same on the rotation: guard_min_jump_rad + this * dt^2 [rad/s^2]. > 0.
  double guard_max_angular_accel_radps2 = 8.0;
  double guard_min_jump_m = 0.1;     ///< translation gate at dt = 0 (noise) [m], >= 0
  double guard_min_jump_rad = 0.03;  ///< rotation gate at dt = 0 (noise) [rad], >= 0
  /// A re-solved pose that jumps is accepted only with at least this
  /// fraction of the associations as inliers. In [0, 1].
  double guard_jump_min_inlier_ratio = 0.5;
  /// A degraded pose's covariance: the solver's times this, and at least the
  /// squared gates on the diagonal. >= 1.
  double guard_covariance_inflation = 100.0;
  /// Online refinement of the cameras' rotations (extrinsics_refinement.hpp).
  ExtrinsicsRefinementOptions extrinsics_refinement;

  Status validate() const;  ///< names the bad key ("odometry.<key>: ..."; nested pose_optimizer./ransac_pose./triangulation.)
};

}  // namespace omnislam::estimation
