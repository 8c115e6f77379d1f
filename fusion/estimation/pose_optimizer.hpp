// Pose-only optimisation of T_world_rig from bearing observations of known
// map points (the sphere reprojection model; docs/estimation.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/core/result.hpp"
#include "fusion/estimation/bearing_observation.hpp"
#include "fusion/estimation/se3.hpp"

namespace omnislam::estimation {

enum class CentreModel {
  multi_centre,   ///< rigorous: each ray starts at its camera's centre (default)
  single_centre,  ///< first seed: one panoramic centre at the rig origin
};
enum class LossType { none, huber, cauchy };

const char* to_string(CentreModel model);
const char* to_string(LossType loss);
Result<CentreModel> parse_centre_model(const std::string& name);  ///< "multi_centre" | "single_centre"
Result<LossType> parse_loss_type(const std::string& name);        ///< "none" | "huber" | "cauchy"

struct PoseOptimizerOptions {
  CentreModel centre_model = CentreModel::multi_centre;
  /// true: 2-vector tangent-plane residual; false: the seed's 3-vector chord
  /// r (b - u) (r = 1: only the scale of the cost depends on r).
  bool tangent_residual = true;
  /// Multi-centre tangent residual with the analytic Jacobian (else Ceres
  /// autodiff; same values, about twice the time). Other models: autodiff.
  bool analytic_jacobian = true;
  /// 1-sigma bearing noise [rad] (isotropic, per tangent axis); residuals
  /// are divided by it, so the covariance is in m / rad. > 0.
  double bearing_sigma_rad = 1e-3;
  LossType loss = LossType::huber;
  /// Robust loss scale [rad] (Huber: quadratic below it; Cauchy: its c). > 0.
  double loss_scale_rad = 2.5e-3;
  /// Angle between observed and predicted bearing [rad] at or below which an
  /// observation is an inlier after the robust solve. > 0.
  double inlier_threshold_rad = 5e-3;
  /// Re-solve on the inliers only (same loss) after classification.
  bool refine_on_inliers = true;
  int max_iterations = 20;           ///< Ceres iterations per solve, >= 1
  double function_tolerance = 1e-9;  ///< Ceres relative cost change to stop, > 0
  double parameter_tolerance = 1e-10;  ///< Ceres relative step to stop, > 0
  int min_inliers = 6;               ///< fewer inliers -> error, >= 3

  /// Error naming the bad key ("pose_optimizer.bearing_sigma_rad: ..."), or ok.
  Status validate() const;
};

struct PoseEstimate {
  Eigen::Isometry3d T_world_rig = Eigen::Isometry3d::Identity();
  /// 6x6 covariance of delta in T_world_rig = T_hat * Exp(delta),
  /// delta = (rho [m], phi [rad]) in the rig frame (RigPose.covariance),
  /// = (J^T J)^-1 of the whitened inlier residuals without the robust loss.
  Matrix6d covariance = Matrix6d::Identity();
  std::vector<std::uint8_t> inlier;  ///< per observation, 1 = inlier
  std::vector<double> error_rad;     ///< per observation: final angular error [rad]
  std::size_t num_inliers = 0;
  int iterations = 0;       ///< Ceres iterations, summed over the solves
  double initial_cost = 0;  ///< Ceres cost (½ Σ ρ(‖r‖²)) before the first solve
  double final_cost = 0;    ///< Ceres cost after the last solve
  bool converged = false;   ///< the last solve stopped on a tolerance
};

/// Minimises Σ ρ(‖r_i‖²) over T_world_rig, starting at T_world_rig_init.
/// Errors: invalid options or observations (named), fewer than min_inliers
/// inliers, a singular information matrix.
Result<PoseEstimate> optimize_pose(const std::vector<BearingObservation>& observations,
                                   const RigExtrinsics& T_rig_cam,
                                   const Eigen::Isometry3d& T_world_rig_init,
                                   const PoseOptimizerOptions& options = {});

}  // namespace omnislam::estimation
