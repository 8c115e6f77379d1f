#include "common/eval/evaluate.hpp"

namespace omnislam::eval {

const char* to_string(Metric metric) { return metric == Metric::ape ? "ape" : "rpe"; }

Status EvaluationConfig::validate() const {
  if (Status s = association.validate(); !s) return s;
  if (Status s = check_n_to_align(n_to_align); !s) return s;
  if (metric == Metric::rpe) return rpe.validate();
  return ok_status();
}

namespace {

std::vector<Eigen::Vector3d> positions(const std::vector<Eigen::Isometry3d>& T_world) {
  std::vector<Eigen::Vector3d> p;
  p.reserve(T_world.size());
  for (const auto& T : T_world) p.emplace_back(T.translation());
  return p;
}

}  // namespace

Result<Evaluation> evaluate(const Trajectory& ref, const Trajectory& est, const EvaluationConfig& config) {
  if (Status s = config.validate(); !s) return s.error();
  Evaluation out;
  out.config = config;
  out.ref_name = ref.source;
  out.est_name = est.source;
  out.ref_poses = ref.size();
  out.est_poses = est.size();
  out.ref_dropped_duplicates = ref.dropped_duplicates;
  out.est_dropped_duplicates = est.dropped_duplicates;
  out.ref_warnings = ref.warnings;
  out.est_warnings = est.warnings;

  auto association = associate(ref, est, config.association);
  if (!association) return association.error();
  out.association = std::move(*association);
  out.pairs = take_pairs(ref, est, out.association);

  auto alignment = config.align == AlignMode::origin
                       ? Result<Sim3>(align_origin(out.pairs.T_world_ref.front(), out.pairs.T_world_est.front()))
                       : align_positions(positions(out.pairs.T_world_ref), positions(out.pairs.T_world_est),
                                         config.align, config.n_to_align);
  if (!alignment) return alignment.error();
  out.alignment = *alignment;
  for (auto& T : out.pairs.T_world_est) T = out.alignment.apply(T);

  const std::vector<double> distances = path_distances(out.pairs.T_world_ref);
  const TimeNs t0 = out.pairs.stamps.front();
  auto add_x = [&](std::size_t k) {
    out.seconds_from_start.push_back(ns_to_s(out.pairs.stamps[k] - t0));
    out.distances_from_start.push_back(distances[k]);
  };
  if (config.metric == Metric::ape) {
    out.errors = ape_errors(out.pairs.T_world_ref, out.pairs.T_world_est, config.relation);
    for (std::size_t k = 0; k < out.pairs.size(); ++k) add_x(k);
  } else {
    auto pairs = rpe_pairs(config.rpe.pairs_from_reference ? out.pairs.T_world_ref : out.pairs.T_world_est,
                           config.rpe);
    if (!pairs) return pairs.error();
    out.rpe_index_pairs = std::move(*pairs);
    out.errors = rpe_errors(out.pairs.T_world_ref, out.pairs.T_world_est, out.rpe_index_pairs, config.relation);
    for (const auto& [i, j] : out.rpe_index_pairs) add_x(j);
  }
  auto stats = compute_statistics(out.errors);
  if (!stats) return stats.error();
  out.stats = *stats;
  return out;
}

}  // namespace omnislam::eval
