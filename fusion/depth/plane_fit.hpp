// Robust plane fit to a handful of points and the ray-plane intersection
// with its 1-sigma range uncertainty (docs/depth-registration.md, "sigma").
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace omnislam::depth {

struct PlaneFit {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit normal
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  /// Principal axes (columns) and the variances along them, ascending:
  /// axes.col(0) == normal, variance(0) is the out-of-plane variance.
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d variance = Eigen::Vector3d::Zero();
  int inliers = 0;          ///< points within 3 robust sigmas of the final plane
  double rms_m = 0;         ///< RMS point-plane distance of the inliers [m]
  double sigma_res_m = 0;   ///< residual std with 3 degrees of freedom removed [m]
  /// All points on one line (e.g. one LiDAR beam), maybe with a stray point
  /// or two off it: the normal is not determined. True when sqrt(variance(1))
  /// < kLineRatio * sqrt(variance(2)) or fewer than 2 inliers lie on either
  /// side of the principal line beyond half the in-plane width.
  bool collinear = false;
  std::vector<std::uint8_t> inlier;  ///< per input point
  static constexpr double kLineRatio = 0.08;
};

/// A PCA plane through the seed points (seed[i] != 0; all when `seed` is
/// empty), then 3 rounds of Cauchy re-weighting of all points with a MAD
/// scale (floor 2 mm), then an unweighted PCA over the inliers (|r| <= 3
/// sigma). Seeding with the points nearest the feature's ray makes the fit
/// lock onto the surface the ray meets when the neighbourhood spans two
/// (a corner). Needs >= 3 points; false when fewer than 3 inliers remain.
bool fit_plane_robust(const std::vector<Eigen::Vector3d>& points, const std::vector<std::uint8_t>& seed,
                      PlaneFit* fit);

struct RayHit {
  double range_m = 0;     ///< along the unit ray (may be <= 0: behind)
  double cos_incidence = 0;  ///< |normal . ray|
  double sigma_m = 0;
};

/// Intersects the ray t * bearing (t > 0, unit bearing from the origin) with
/// the plane. sigma_m (1-sigma of range_m):
///   var_plane = sigma_res^2 (1/n + sum_k d_k^2 / (n var_k)), k = 1, 2 in-plane axes,
///               d_k = offset of the hit from the centroid along axis k
///   sigma_m^2 = (var_plane + floor^2) / cos^2(a) + (range tan(a) sigma_bearing)^2
/// with a the incidence angle between the ray and the normal.
RayHit intersect(const PlaneFit& fit, const Eigen::Vector3d& bearing, double range_noise_floor_m,
                 double bearing_sigma_rad);

}  // namespace omnislam::depth
