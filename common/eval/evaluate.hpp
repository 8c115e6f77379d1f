// One evaluation: associate, align, compute ATE or RPE and its statistics.
// The CLI (tools/evaluate) is a thin shell around evaluate().
#pragma once

#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "common/eval/align.hpp"
#include "common/eval/associate.hpp"
#include "common/eval/metrics.hpp"
#include "common/eval/trajectory.hpp"

namespace omnislam::eval {

enum class Metric { ape, rpe };
const char* to_string(Metric metric);

struct EvaluationConfig {
  Metric metric = Metric::ape;
  PoseRelation relation = PoseRelation::translation;
  AssociationOptions association;
  AlignMode align = AlignMode::none;
  long n_to_align = -1;  ///< align on the first N matched poses; -1: all
  RpeOptions rpe;        ///< used when metric == rpe

  /// Error naming the bad setting, or ok.
  Status validate() const;
};

struct Evaluation {
  EvaluationConfig config;
  std::string ref_name, est_name;
  std::size_t ref_poses = 0, est_poses = 0;
  std::size_t ref_dropped_duplicates = 0, est_dropped_duplicates = 0;
  std::vector<std::string> ref_warnings, est_warnings;  ///< the readers' (Trajectory::warnings)
  Association association;
  Sim3 alignment;  ///< estimate -> reference, applied before the metric
  PosePairs pairs;                                ///< matched poses, estimate aligned
  IndexPairs rpe_index_pairs;                     ///< RPE only: (i, j) into `pairs`
  std::vector<double> errors;                     ///< per pose (APE) or per pair (RPE)
  std::vector<double> seconds_from_start;         ///< per error: ref time (of j for RPE) − first matched
  std::vector<double> distances_from_start;       ///< per error: reference path length to it
  Statistics stats;

  const char* unit() const { return config.relation == PoseRelation::translation ? "m" : "deg"; }
};

/// Runs the whole evaluation; errors name what failed (no overlap, bad
/// option, degenerate alignment, no RPE pair).
Result<Evaluation> evaluate(const Trajectory& ref, const Trajectory& est, const EvaluationConfig& config);

}  // namespace omnislam::eval
