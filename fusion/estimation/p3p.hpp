// Minimal absolute pose from three bearings (P3P), central camera.
//
// Grunert's formulation (Haralick et al. 1994, "Review and analysis of
// solutions of the three point perspective pose estimation problem"):
// with unit bearings f_i and distances s_i > 0 along them, the law of
// cosines for each pair of points gives three quadrics in (s1, s2, s3);
// s2 = u s1, s3 = v s1 eliminates s1 and u, leaving a quartic in v. The
// coefficients are formed here by polynomial arithmetic (no transcribed
// closed-form coefficients), the quartic is solved with a companion matrix
// plus Newton polishing, and each solution's points s_i f_i are aligned to
// the world points (Umeyama, from common/eval). Only dot products of bearings are
// used: bearings anywhere on the sphere (fisheye > 90 degrees) are fine.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace omnislam::estimation {

/// Up to four candidate poses T_cam_world (p_cam = T_cam_world p_world) for
/// which s_i bearing_cam[i] = T_cam_world p_world[i] with s_i > 0. Bearings
/// must be unit vectors. Degenerate input (collinear points, equal
/// bearings) yields no or unreliable candidates; use with RANSAC.
std::vector<Eigen::Isometry3d> solve_p3p(const std::array<Eigen::Vector3d, 3>& bearing_cam,
                                         const std::array<Eigen::Vector3d, 3>& p_world);

/// Real roots of c[4] x^4 + c[3] x^3 + c[2] x^2 + c[1] x + c[0] (c[4] != 0
/// or a lower degree), polished by Newton steps.
std::vector<double> real_polynomial_roots(const std::array<double, 5>& c);

}  // namespace omnislam::estimation
