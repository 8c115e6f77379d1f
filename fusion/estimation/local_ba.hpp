// Local bundle adjustment over a window of keyframes: rig poses and points
// on the multi-centre sphere model, LiDAR ranges as priors, gauge fixed by
// the keyframes marked `fixed` (the oldest one when none is).
// PanoramicOdometry runs it at keyframes (local_ba_keyframes, in a worker thread).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "common/core/result.hpp"
#include "fusion/estimation/bearing_observation.hpp"
#include "fusion/estimation/pose_optimizer.hpp"

namespace omnislam::estimation {

struct BaKeyframe {
  Eigen::Isometry3d T_world_rig = Eigen::Isometry3d::Identity();
  bool fixed = false;  ///< held constant (the gauge)
};

struct BaPoint {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  bool fixed = false;
};

struct BaObservation {
  std::size_t keyframe = 0;        ///< index into the keyframes
  std::size_t point = 0;           ///< index into the points
  std::uint32_t camera_index = 0;
  Eigen::Vector3d bearing_cam = Eigen::Vector3d::UnitZ();  ///< unit
  std::optional<double> range_m;   ///< LiDAR range from the camera centre [m]: a prior
  double range_sigma_m = 0.0;      ///< [m], > 0 with a range
};

struct LocalBaOptions {
  double bearing_sigma_rad = 1e-3;  ///< [rad], > 0
  LossType loss = LossType::huber;
  double loss_scale_rad = 2.5e-3;   ///< [rad], > 0 (bearing residuals; ranges: range_loss_sigmas)
  int max_iterations = 20;          ///< Ceres iterations, >= 1
  double function_tolerance = 1e-8; ///< > 0
  /// Huber scale of the range priors in sigmas (whitened units); 0 = none. >= 0.
  double range_loss_sigmas = 3.0;

  Status validate() const;  ///< names the bad key ("local_ba.<key>: ...")
};

struct LocalBaResult {
  int iterations = 0;
  double initial_cost = 0;
  double final_cost = 0;
  bool converged = false;
};

/// Refines keyframes and points in place. Without any range prior the scale
/// is free: fix two keyframes then. Errors: invalid options, an observation
/// indexing outside the keyframes/points/cameras or with a bad bearing/range.
Result<LocalBaResult> local_bundle_adjust(std::vector<BaKeyframe>* keyframes, std::vector<BaPoint>* points,
                                          const std::vector<BaObservation>& observations,
                                          const RigExtrinsics& T_rig_cam, const LocalBaOptions& options = {});

}  // namespace omnislam::estimation
