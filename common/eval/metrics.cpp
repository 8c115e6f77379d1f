#include "common/eval/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace omnislam::eval {

const char* to_string(PoseRelation relation) {
  return relation == PoseRelation::translation ? "trans" : "rot";
}

Result<PoseRelation> parse_pose_relation(const std::string& name) {
  if (name == "trans") return PoseRelation::translation;
  if (name == "rot") return PoseRelation::rotation_deg;
  return fail("unknown pose relation '" + name + "' (expected trans or rot)");
}

const char* to_string(DeltaUnit unit) { return unit == DeltaUnit::frames ? "frames" : "m"; }

Result<DeltaUnit> parse_delta_unit(const std::string& name) {
  if (name == "frames" || name == "f") return DeltaUnit::frames;
  if (name == "m") return DeltaUnit::meters;
  return fail("unknown delta unit '" + name + "' (expected frames or m)");
}

double rotation_angle_rad(const Eigen::Matrix3d& R) {
  // Via the unit quaternion: 2·atan2(‖v‖, |w|) is accurate near 0 and near π.
  const Eigen::Quaterniond q(R);
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

double error_of(const Eigen::Isometry3d& E, PoseRelation relation) {
  return relation == PoseRelation::translation ? E.translation().norm()
                                               : rotation_angle_rad(E.linear()) * kRadToDeg;
}

}  // namespace

std::vector<double> ape_errors(const std::vector<Eigen::Isometry3d>& T_world_ref,
                               const std::vector<Eigen::Isometry3d>& T_world_est, PoseRelation relation) {
  std::vector<double> errors(T_world_ref.size());
  for (std::size_t k = 0; k < errors.size(); ++k) {
    if (relation == PoseRelation::translation) {
      errors[k] = (T_world_ref[k].translation() - T_world_est[k].translation()).norm();
    } else {
      const Eigen::Matrix3d R_err = T_world_ref[k].linear().transpose() * T_world_est[k].linear();
      errors[k] = rotation_angle_rad(R_err) * kRadToDeg;
    }
  }
  return errors;
}

Status RpeOptions::validate() const {
  if (!std::isfinite(delta) || delta <= 0.0) return fail("delta must be > 0, got " + std::to_string(delta));
  if (delta_unit == DeltaUnit::frames && delta != std::floor(delta))
    return fail("delta must be a whole number of frames, got " + std::to_string(delta));
  if (!std::isfinite(rel_delta_tol) || rel_delta_tol < 0.0)
    return fail("relative delta tolerance must be >= 0, got " + std::to_string(rel_delta_tol));
  return ok_status();
}

std::vector<double> path_distances(const std::vector<Eigen::Isometry3d>& T_world) {
  std::vector<double> distances(T_world.size(), 0.0);
  for (std::size_t k = 1; k < T_world.size(); ++k)
    distances[k] = distances[k - 1] + (T_world[k].translation() - T_world[k - 1].translation()).norm();
  return distances;
}

Result<IndexPairs> rpe_pairs(const std::vector<Eigen::Isometry3d>& T_world, const RpeOptions& options) {
  if (Status s = options.validate(); !s) return s.error();
  const std::size_t n = T_world.size();
  IndexPairs pairs;
  if (options.delta_unit == DeltaUnit::frames) {
    const auto step = static_cast<std::size_t>(options.delta);
    if (options.all_pairs) {
      for (std::size_t i = 0; i + step < n; ++i) pairs.emplace_back(i, i + step);
    } else {
      for (std::size_t i = 0; i + step < n; i += step) pairs.emplace_back(i, i + step);
    }
  } else if (options.all_pairs) {
    // For each i: the later j whose path distance from i is nearest to delta
    // (the first such j on a tie), kept when within the tolerance.
    const std::vector<double> d = path_distances(T_world);
    const double tol = options.delta * options.rel_delta_tol;
    for (std::size_t i = 0; i + 1 < n; ++i) {
      std::size_t best = i + 1;
      double best_gap = std::abs(d[best] - d[i] - options.delta);
      for (std::size_t j = i + 2; j < n; ++j) {
        const double gap = std::abs(d[j] - d[i] - options.delta);
        if (gap < best_gap) {
          best_gap = gap;
          best = j;
        }
      }
      if (best_gap <= tol) pairs.emplace_back(i, best);
    }
  } else {
    // Walk the path; each time the distance since the last mark reaches delta,
    // mark the pose and restart. Pairs are consecutive marks (the first mark is
    // the first pose at >= delta from the start, not the start itself).
    std::vector<std::size_t> marks;
    double since_mark = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      if (k > 0) since_mark += (T_world[k].translation() - T_world[k - 1].translation()).norm();
      if (since_mark >= options.delta) {
        marks.push_back(k);
        since_mark = 0.0;
      }
    }
    for (std::size_t m = 1; m < marks.size(); ++m) pairs.emplace_back(marks[m - 1], marks[m]);
  }
  if (pairs.empty()) {
    return fail("delta " + std::to_string(options.delta) + " " + to_string(options.delta_unit) +
                " gives no pose pair among " + std::to_string(n) +
                " matched poses; try a smaller delta (or a larger tolerance)");
  }
  return pairs;
}

std::vector<double> rpe_errors(const std::vector<Eigen::Isometry3d>& T_world_ref,
                               const std::vector<Eigen::Isometry3d>& T_world_est, const IndexPairs& pairs,
                               PoseRelation relation) {
  std::vector<double> errors;
  errors.reserve(pairs.size());
  for (const auto& [i, j] : pairs) {
    const Eigen::Isometry3d T_refi_refj = T_world_ref[i].inverse() * T_world_ref[j];
    const Eigen::Isometry3d T_esti_estj = T_world_est[i].inverse() * T_world_est[j];
    errors.push_back(error_of(T_refi_refj.inverse() * T_esti_estj, relation));
  }
  return errors;
}

Result<Statistics> compute_statistics(const std::vector<double>& errors) {
  if (errors.empty()) return fail("no error values to take statistics of");
  Statistics s;
  s.count = errors.size();
  const double n = static_cast<double>(errors.size());
  double sum = 0.0;
  s.min = errors.front();
  s.max = errors.front();
  for (double e : errors) {
    sum += e;
    s.sse += e * e;
    s.min = std::min(s.min, e);
    s.max = std::max(s.max, e);
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(s.sse / n);
  double sq_dev = 0.0;
  for (double e : errors) sq_dev += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(sq_dev / n);
  std::vector<double> sorted = errors;
  const std::size_t mid = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(mid), sorted.end());
  s.median = sorted[mid];
  if (sorted.size() % 2 == 0) {
    const double lower = *std::max_element(sorted.begin(), sorted.begin() + static_cast<long>(mid));
    s.median = 0.5 * (s.median + lower);
  }
  return s;
}

}  // namespace omnislam::eval
