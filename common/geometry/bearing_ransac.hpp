// Outlier rejection between two views of one camera, on unit bearing vectors
// (not pixels): RANSAC over the essential matrix from the linear 8-point
// solution on the sphere, scored with an angular error. Because it never
// divides by z it works for bearings at and beyond 90 deg from the optical
// axis (fisheyes with > 180 deg field of view), where a pixel-space
// fundamental matrix fails.
//
// Model: f_cur ~ R_cur_prev * f_prev + t_cur_prev (up to scale); the
// epipolar constraint is f_cur^T E f_prev = 0 with E = [t]x R.
// Eigen only (no OpenCV). Moved here from fusion/tracking (which forwards to
// it) so that the tracker and the estimator's two-view initialisation share it.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace omnislam::geometry {

struct BearingRansacOptions {
  double threshold_rad = 0.003;  ///< inlier when epipolar_angle() <= this [rad]
  int max_iterations = 200;      ///< upper bound on hypotheses
  double confidence = 0.999;     ///< stop when an outlier-free sample was drawn with this probability
  int min_points = 15;           ///< fewer pairs: no RANSAC, every pair is an inlier
  std::uint32_t seed = 42;       ///< sampler seed (deterministic)
};

struct BearingRansacResult {
  Eigen::Matrix3d E_cur_prev = Eigen::Matrix3d::Zero();  ///< unit Frobenius norm; zero when not run
  std::vector<std::uint8_t> inlier;  ///< one per pair: 1 inlier, 0 outlier
  int num_inliers = 0;
  int iterations = 0;  ///< hypotheses tried
  bool ran = false;    ///< false: too few pairs, everything kept
};

/// Linear least-squares essential matrix from >= 8 pairs (`indices` into the
/// two arrays; all pairs when empty), projected onto the essential manifold
/// (singular values 1, 1, 0) and scaled to unit Frobenius norm.
Eigen::Matrix3d essential_from_bearings(const std::vector<Eigen::Vector3d>& bearing_prev,
                                        const std::vector<Eigen::Vector3d>& bearing_cur,
                                        const std::vector<int>& indices = {});

/// Angular epipolar error [rad] of one pair: the larger of the angles between
/// f_cur and the epipolar plane of f_prev (normal E f_prev) and between
/// f_prev and the plane of f_cur (normal E^T f_cur). Both bearings unit.
/// 0 when a bearing sits on an epipole (every plane contains it).
double epipolar_angle(const Eigen::Matrix3d& E_cur_prev, const Eigen::Vector3d& bearing_prev,
                      const Eigen::Vector3d& bearing_cur);

/// RANSAC with 8-point samples, adaptive iteration count, and a least-squares
/// refit on the inliers of the best hypothesis (kept when it does not lose
/// inliers). Pairs are (bearing_prev[k], bearing_cur[k]), unit vectors.
BearingRansacResult ransac_essential(const std::vector<Eigen::Vector3d>& bearing_prev,
                                     const std::vector<Eigen::Vector3d>& bearing_cur,
                                     const BearingRansacOptions& options);

/// A relative pose from an essential matrix: p_cur = R_cur_prev p_prev + t_cur_prev,
/// |t_cur_prev| = 1 (the scale is not observable).
struct RelativePose {
  Eigen::Matrix3d R_cur_prev = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_cur_prev = Eigen::Vector3d::Zero();
  int num_in_front = 0;  ///< pairs whose triangulated point is in front of both rays (of those given)
};

/// The four (R, t) of E = [t]x R (t unit), in no particular order.
std::vector<RelativePose> decompose_essential(const Eigen::Matrix3d& E_cur_prev);

/// Depths (s_prev, s_cur) along the two rays of the closest points,
/// s_cur f_cur ~ s_prev R f_prev + t (least squares); false when the rays are parallel.
bool ray_depths(const RelativePose& pose, const Eigen::Vector3d& bearing_prev, const Eigen::Vector3d& bearing_cur,
                double* s_prev, double* s_cur);

/// Picks the decomposition of E with the most pairs in front of both
/// cameras (cheirality), counting the pairs with inlier[k] != 0 (all when
/// inlier is empty). num_in_front says how many.
RelativePose relative_pose_from_essential(const Eigen::Matrix3d& E_cur_prev,
                                          const std::vector<Eigen::Vector3d>& bearing_prev,
                                          const std::vector<Eigen::Vector3d>& bearing_cur,
                                          const std::vector<std::uint8_t>& inlier = {});

}  // namespace omnislam::geometry
