// The pose guard: never accept a wrong pose.
//
// A solved pose is doubtful when
//  - its inliers collapse: fewer than guard_min_inlier_ratio of the
//    associations, or fewer than guard_min_inlier_drop of the previous
//    frame's inliers; or
//  - it jumps against the motion model: it differs from the constant-velocity
//    prediction by more than the gate
//      gate_m   = guard_min_jump_m   + guard_max_accel_mps2 dt^2
//      gate_rad = guard_min_jump_rad + guard_max_angular_accel_radps2 dt^2
//    (a velocity change of a dt over the last interval, carried over dt).
// A doubtful pose is re-solved from several starts (resolve_pose); if the
// best is still doubtful (collapsed, or jumping without
// guard_jump_min_inlier_ratio support) the frame is published degraded with
// an inflated covariance (degraded_covariance) and not used for mapping.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "fusion/estimation/bearing_observation.hpp"
#include "fusion/estimation/odometry_options.hpp"
#include "fusion/estimation/pose_optimizer.hpp"

namespace omnislam::estimation {

/// What the guard saw on one solved pose.
struct GuardCheck {
  std::size_t num_associations = 0;
  std::size_t num_inliers = 0;
  std::size_t prev_inliers = 0;     ///< the previous tracked frame's (0: not known)
  double inlier_ratio = 0.0;        ///< num_inliers / num_associations
  bool inlier_collapse = false;
  double deviation_m = 0.0;         ///< translation from the prediction [m]
  double deviation_rad = 0.0;       ///< rotation from the prediction [rad]
  double gate_m = 0.0, gate_rad = 0.0;
  bool jump = false;                ///< deviation beyond a gate (only with a prediction)
  bool strong = false;              ///< inlier_ratio >= guard_jump_min_inlier_ratio

  bool fired() const { return inlier_collapse || jump; }
  /// After the re-solve: a collapse, or a jump without strong support.
  bool doubtful() const { return inlier_collapse || (jump && !strong); }
  std::string describe() const;  ///< "22 of 300 inliers (7 %, previous 180); 0.81 m / 0.02 rad from the prediction (gate 0.52 m / 0.25 rad)"
};

/// Checks est (solved on num_associations associations) against the
/// previous frame's inliers and, when T_pred is given, the prediction dt_s
/// ahead (the translation only when metric: up to scale, metres mean nothing).
GuardCheck check_pose(const PoseEstimate& est, std::size_t num_associations, std::size_t prev_inliers,
                      const std::optional<Eigen::Isometry3d>& T_pred, double dt_s, bool metric,
                      const OdometryOptions& options);

/// A start for the re-solve.
struct PoseStart {
  std::string name;  ///< "solved", "prediction", "constant position", "RANSAC"
  Eigen::Isometry3d T_world_rig;
};

struct ResolvedPose {
  PoseEstimate estimate;
  std::string start;        ///< the winning start's name
  std::size_t tried = 0;    ///< starts optimised
};

/// Re-solves: every start, plus RANSAC from scratch (no prior, seed
/// ransac_seed, each camera's P3P scored on all cameras), optimised on ALL
/// observations; the best by inliers over all of them (ties: the earlier
/// start). nullopt when no start converges.
std::optional<ResolvedPose> resolve_pose(const std::vector<BearingObservation>& obs, const RigExtrinsics& T_rig_cam,
                                         const std::vector<PoseStart>& starts, const OdometryOptions& options,
                                         std::uint64_t ransac_seed);

/// A degraded pose's covariance: the solver's times guard_covariance_inflation,
/// with at least the squared gates (and the deviation) on the diagonal.
Matrix6d degraded_covariance(const Matrix6d& covariance, const GuardCheck& check, const OdometryOptions& options);

/// A map re-initialised at a constant-velocity extrapolation dt_s after the
/// last tracked pose (odometry_recovery.cpp) inherits the extrapolation's
/// unknown error. Its covariance (right perturbation at the extrapolated
/// pose): an unknown constant acceleration over dt, per axis
///   sigma_m   = 1/2 reinit_accel_sigma_mps2 dt^2,
///   sigma_rad = 1/2 reinit_angular_accel_sigma_radps2 dt^2.
Matrix6d extrapolation_covariance(double dt_s, const OdometryOptions& options);

/// The covariance cov_anchor of the pose T_world_anchor (right perturbation)
/// carried to T_world_rig, a pose placed relative to it (a rigid error of
/// the whole new map): Ad S Ad^T with Ad = Ad(T_world_rig^-1 T_world_anchor).
/// A heading error becomes a position error growing with the distance.
Matrix6d propagate_anchor_covariance(const Matrix6d& cov_anchor, const Eigen::Isometry3d& T_world_anchor,
                                     const Eigen::Isometry3d& T_world_rig);

/// Whether a covariance is beyond what a good pose has: a position sigma
/// above guard_min_jump_m or a rotation sigma above guard_min_jump_rad (the
/// guard's noise gates). Largest sigmas in *sigma_m / *sigma_rad.
bool beyond_noise_gates(const Matrix6d& covariance, const OdometryOptions& options, double* sigma_m,
                        double* sigma_rad);

}  // namespace omnislam::estimation
