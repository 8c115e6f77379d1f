// Robust initial rig pose: RANSAC over per-camera P3P on bearings, scored on
// every camera's observations by angular error.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "common/core/result.hpp"
#include "fusion/estimation/bearing_observation.hpp"

namespace omnislam::estimation {

struct RansacPoseOptions {
  /// Angular error [rad] at or below which an observation supports a hypothesis. > 0.
  double inlier_threshold_rad = 5e-3;
  double confidence = 0.999;  ///< stop when P(an all-inlier sample drawn) reaches it, in (0, 1)
  int max_iterations = 500;   ///< samples drawn at most, >= 1
  int min_iterations = 10;    ///< samples drawn at least, >= 0 and <= max_iterations
  int min_inliers = 6;        ///< fewer -> error, >= 3
  /// Least angle [rad] between any two bearings of a sample (rejects
  /// near-degenerate samples before solving). >= 0.
  double min_sample_angle_rad = 0.01;
  std::uint64_t seed = 1;     ///< random generator seed (deterministic runs)

  Status validate() const;  ///< error names the bad key ("ransac_pose.<key>: ...")
};

struct RansacPoseResult {
  Eigen::Isometry3d T_world_rig = Eigen::Isometry3d::Identity();
  std::vector<std::uint8_t> inlier;  ///< per observation
  std::size_t num_inliers = 0;
  int iterations = 0;        ///< samples drawn
  int hypotheses = 0;        ///< P3P solutions scored
  bool prior_won = false;    ///< the prior pose had the best support
};

/// Samples three observations of one camera (camera chosen with probability
/// proportional to its observations, only cameras with >= 3), solves P3P in
/// that camera, maps each candidate T_cam_world to T_world_rig =
/// (T_rig_cam T_cam_world)^-1 and counts inliers over all cameras. A prior
/// pose, when given, is scored first. Returns the best hypothesis (no
/// refinement: run optimize_pose on its inliers or on all observations).
/// Errors: invalid options/observations, fewer than min_inliers support.
Result<RansacPoseResult> ransac_rig_pose(const std::vector<BearingObservation>& observations,
                                         const RigExtrinsics& T_rig_cam,
                                         const RansacPoseOptions& options = {},
                                         const std::optional<Eigen::Isometry3d>& T_world_rig_prior = {});

}  // namespace omnislam::estimation
