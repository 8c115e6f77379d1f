// Triangulation of a point from bearings in several views: the multi-view
// mid-point (least-squares closest point to all rays), then Gauss-Newton on
// the tangent-plane angular residuals, optionally with LiDAR range priors.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/core/result.hpp"

namespace omnislam::estimation {

/// One ray: the camera's pose in the world and the observed bearing.
struct TriangulationView {
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  Eigen::Vector3d bearing_cam = Eigen::Vector3d::UnitZ();  ///< unit
  /// Optional LiDAR range along bearing_cam from this camera's centre [m]
  /// with its 1-sigma [m]: a prior (|X - c| - range) / sigma.
  std::optional<double> range_m;
  double range_sigma_m = 0.0;
};

struct TriangulationOptions {
  double bearing_sigma_rad = 1e-3;    ///< bearing 1-sigma [rad], > 0
  /// Least angle [rad] between two rays at the point (largest pair) to
  /// accept a point without a range prior. > 0.
  double min_parallax_rad = 1.0 * M_PI / 180.0;
  /// Largest angular error [rad] of any ray after refinement. > 0.
  double max_error_rad = 5e-3;
  double max_distance_m = 500.0;  ///< farthest accepted point from any camera centre [m], > 0
  int max_iterations = 10;        ///< Gauss-Newton steps, >= 0

  Status validate() const;  ///< names the bad key ("triangulation.<key>: ...")
};

enum class TriangulationFailure {
  none,
  too_few_views,      ///< < 2 views and no range prior
  invalid_input,      ///< NaN, non-unit bearing, range <= 0, sigma <= 0
  low_parallax,       ///< rays (nearly) parallel: depth undetermined
  behind_camera,      ///< the point is behind a ray's origin
  too_far,            ///< beyond max_distance_m
  large_error,        ///< a ray disagrees with the refined point
};
const char* to_string(TriangulationFailure failure);

struct TriangulatedPoint {
  TriangulationFailure failure = TriangulationFailure::none;
  std::string reason;                    ///< human-readable, empty when ok
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< [m^2], from the Gauss-Newton information
  double parallax_rad = 0.0;             ///< largest angle between two rays at the point
  double max_error_rad = 0.0;            ///< largest angular error of a ray
  bool ok() const { return failure == TriangulationFailure::none; }
};

/// Mid-point + Gauss-Newton (+ range priors). With exactly one view a range
/// is required (the point is then c + range * d, no parallax check). A
/// point with a range prior on any view skips the parallax check.
TriangulatedPoint triangulate(const std::vector<TriangulationView>& views,
                              const TriangulationOptions& options = {});

/// The multi-view mid-point alone (no checks): argmin_X Σ |(I - d dᵀ)(X - c)|².
Eigen::Vector3d triangulate_midpoint(const std::vector<TriangulationView>& views);

}  // namespace omnislam::estimation
