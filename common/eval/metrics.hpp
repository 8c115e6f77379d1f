// ATE / RPE error values and their statistics, with evo's definitions
// (evo_ape, evo_rpe; docs/evaluation.md has the formulas).
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "common/core/result.hpp"

namespace omnislam::eval {

enum class PoseRelation {
  translation,   ///< metres: ‖translation of the error pose‖
  rotation_deg,  ///< degrees: rotation angle of the error pose
};
const char* to_string(PoseRelation relation);  ///< "trans", "rot"
Result<PoseRelation> parse_pose_relation(const std::string& name);

enum class DeltaUnit {
  frames,  ///< delta counts poses (of the associated sequence)
  meters,  ///< delta is a travelled path length
};
const char* to_string(DeltaUnit unit);  ///< "frames", "m"
Result<DeltaUnit> parse_delta_unit(const std::string& name);

/// Rotation angle of R in [0, π] rad.
double rotation_angle_rad(const Eigen::Matrix3d& R);

/// APE per pose k: translation ‖t_ref_k − t_est_k‖ or angle of R_ref_kᵀ R_est_k
/// (degrees). `T_world_est` is already aligned. Both vectors have equal size.
std::vector<double> ape_errors(const std::vector<Eigen::Isometry3d>& T_world_ref,
                               const std::vector<Eigen::Isometry3d>& T_world_est,
                               PoseRelation relation);

using IndexPairs = std::vector<std::pair<std::size_t, std::size_t>>;

struct RpeOptions {
  double delta = 1.0;             ///< frames (integer) or metres
  DeltaUnit delta_unit = DeltaUnit::frames;
  bool all_pairs = false;         ///< every start index instead of consecutive steps
  double rel_delta_tol = 0.1;     ///< metres + all_pairs: accept |path − delta| <= tol·delta
  bool pairs_from_reference = false;  ///< choose pairs on the reference (evo default: estimate)

  Status validate() const;
};

/// Pairs (i, j), i < j, as evo's filter_pairs_by_index / filter_pairs_by_path
/// choose them on the positions of `T_world` (see docs/evaluation.md).
/// Error when no pair qualifies.
Result<IndexPairs> rpe_pairs(const std::vector<Eigen::Isometry3d>& T_world, const RpeOptions& options);

/// RPE per pair: E = (T_ref_i⁻¹ T_ref_j)⁻¹ (T_est_i⁻¹ T_est_j); ‖t(E)‖ or angle(E) in degrees.
std::vector<double> rpe_errors(const std::vector<Eigen::Isometry3d>& T_world_ref,
                               const std::vector<Eigen::Isometry3d>& T_world_est,
                               const IndexPairs& pairs, PoseRelation relation);

/// Accumulated path length along the positions, d[0] = 0.
std::vector<double> path_distances(const std::vector<Eigen::Isometry3d>& T_world);

struct Statistics {
  std::size_t count = 0;
  double rmse = 0;    ///< sqrt(Σe²/n)
  double mean = 0;    ///< Σe/n
  double median = 0;  ///< middle value; mean of the two middle ones for even n
  double std = 0;     ///< population standard deviation sqrt(Σ(e−mean)²/n)
  double min = 0;
  double max = 0;
  double sse = 0;     ///< Σe²
};

/// Error when `errors` is empty.
Result<Statistics> compute_statistics(const std::vector<double>& errors);

}  // namespace omnislam::eval
