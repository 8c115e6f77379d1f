#include "fusion/budget/budget_config.hpp"

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "common/core/yaml_section.hpp"

namespace omnislam::budget {
namespace {

Error bad(const std::string& key, const std::string& what) { return fail(fmt::format("budget.{}: {}", key, what)); }

using Setters = yaml_section::Setters<BudgetConfig>;
template <class T, class Field>
yaml_section::Setter<BudgetConfig> field(Field BudgetConfig::*member) {
  return yaml_section::field<T>(member);
}

const Setters& setters() {
  static const Setters s = {
      {"total_budget", field<int>(&BudgetConfig::total_budget)},
      {"min_quota", field<int>(&BudgetConfig::min_quota)},
      {"quota_headroom", field<double>(&BudgetConfig::quota_headroom)},
      {"unlimited_quota", field<int>(&BudgetConfig::unlimited_quota)},
      {"blind_candidates", field<int>(&BudgetConfig::blind_candidates)},
      {"full_texture_candidates", field<int>(&BudgetConfig::full_texture_candidates)},
      {"blind_inlier_ratio", field<double>(&BudgetConfig::blind_inlier_ratio)},
      {"blind_frames", field<int>(&BudgetConfig::blind_frames)},
      {"weight_inlier", field<double>(&BudgetConfig::weight_inlier)},
      {"weight_age", field<double>(&BudgetConfig::weight_age)},
      {"weight_depth", field<double>(&BudgetConfig::weight_depth)},
      {"coverage_floor", field<double>(&BudgetConfig::coverage_floor)},
      {"share_smoothing", field<double>(&BudgetConfig::share_smoothing)},
      {"inlier_smoothing", field<double>(&BudgetConfig::inlier_smoothing)},
      {"sphere_rows", field<int>(&BudgetConfig::sphere_rows)},
      {"weight_fast", field<double>(&BudgetConfig::weight_fast)},
      {"fast_score_ref", field<double>(&BudgetConfig::fast_score_ref)},
      {"score_age", field<double>(&BudgetConfig::score_age)},
      {"age_full_frames", field<int>(&BudgetConfig::age_full_frames)},
      {"score_depth", field<double>(&BudgetConfig::score_depth)},
      {"score_near", field<double>(&BudgetConfig::score_near)},
      {"near_range_m", field<double>(&BudgetConfig::near_range_m)},
      {"score_inlier", field<double>(&BudgetConfig::score_inlier)},
      {"score_outlier", field<double>(&BudgetConfig::score_outlier)},
      {"dedup_angle_rad", field<double>(&BudgetConfig::dedup_angle_rad)},
      {"dedup_distance_m", field<double>(&BudgetConfig::dedup_distance_m)},
      {"dedup_distance_rel", field<double>(&BudgetConfig::dedup_distance_rel)},
      {"dedup_parallax_rad", field<double>(&BudgetConfig::dedup_parallax_rad)},
  };
  return s;
}

bool finite_ge(double v, double lo) { return std::isfinite(v) && v >= lo; }
bool in01(double v) { return std::isfinite(v) && v >= 0 && v <= 1; }

}  // namespace

Status BudgetConfig::validate() const {
  if (total_budget < 0 || total_budget > 1'000'000)
    return bad("total_budget", fmt::format("must be in [0, 1000000] (0 = no limit), got {}", total_budget));
  if (min_quota < 0) return bad("min_quota", fmt::format("must be >= 0, got {}", min_quota));
  if (total_budget > 0 && min_quota > total_budget)
    return bad("min_quota", fmt::format("must be <= total_budget ({}), got {}", total_budget, min_quota));
  if (!std::isfinite(quota_headroom) || quota_headroom < 1 || quota_headroom > 10)
    return bad("quota_headroom", fmt::format("must be in [1, 10], got {}", quota_headroom));
  if (unlimited_quota < 1) return bad("unlimited_quota", fmt::format("must be >= 1, got {}", unlimited_quota));
  if (blind_candidates < 0) return bad("blind_candidates", fmt::format("must be >= 0, got {}", blind_candidates));
  if (full_texture_candidates < 1)
    return bad("full_texture_candidates", fmt::format("must be >= 1, got {}", full_texture_candidates));
  if (!in01(blind_inlier_ratio)) return bad("blind_inlier_ratio", fmt::format("must be in [0, 1], got {}", blind_inlier_ratio));
  if (blind_frames < 1) return bad("blind_frames", fmt::format("must be >= 1, got {}", blind_frames));
  if (!finite_ge(weight_inlier, 0)) return bad("weight_inlier", fmt::format("must be >= 0, got {}", weight_inlier));
  if (!finite_ge(weight_age, 0)) return bad("weight_age", fmt::format("must be >= 0, got {}", weight_age));
  if (!finite_ge(weight_depth, 0)) return bad("weight_depth", fmt::format("must be >= 0, got {}", weight_depth));
  if (!in01(coverage_floor)) return bad("coverage_floor", fmt::format("must be in [0, 1], got {}", coverage_floor));
  if (!in01(share_smoothing) || share_smoothing == 0)
    return bad("share_smoothing", fmt::format("must be in (0, 1], got {}", share_smoothing));
  if (!in01(inlier_smoothing) || inlier_smoothing == 0)
    return bad("inlier_smoothing", fmt::format("must be in (0, 1], got {}", inlier_smoothing));
  if (sphere_rows < 1 || sphere_rows > 256) return bad("sphere_rows", fmt::format("must be in [1, 256], got {}", sphere_rows));
  if (!finite_ge(weight_fast, 0)) return bad("weight_fast", fmt::format("must be >= 0, got {}", weight_fast));
  if (!std::isfinite(fast_score_ref) || fast_score_ref <= 0)
    return bad("fast_score_ref", fmt::format("must be > 0, got {}", fast_score_ref));
  if (!finite_ge(score_age, 0)) return bad("score_age", fmt::format("must be >= 0, got {}", score_age));
  if (age_full_frames < 1) return bad("age_full_frames", fmt::format("must be >= 1, got {}", age_full_frames));
  if (!finite_ge(score_depth, 0)) return bad("score_depth", fmt::format("must be >= 0, got {}", score_depth));
  if (!finite_ge(score_near, 0)) return bad("score_near", fmt::format("must be >= 0, got {}", score_near));
  if (!finite_ge(near_range_m, 0)) return bad("near_range_m", fmt::format("must be >= 0, got {}", near_range_m));
  if (!finite_ge(score_inlier, 0)) return bad("score_inlier", fmt::format("must be >= 0, got {}", score_inlier));
  if (!finite_ge(score_outlier, 0)) return bad("score_outlier", fmt::format("must be >= 0, got {}", score_outlier));
  if (!std::isfinite(dedup_angle_rad) || dedup_angle_rad < 0 || dedup_angle_rad > 0.2)
    return bad("dedup_angle_rad", fmt::format("must be in [0, 0.2] rad, got {}", dedup_angle_rad));
  if (!finite_ge(dedup_distance_m, 0) || dedup_distance_m > 10)
    return bad("dedup_distance_m", fmt::format("must be in [0, 10] m, got {}", dedup_distance_m));
  if (!in01(dedup_distance_rel)) return bad("dedup_distance_rel", fmt::format("must be in [0, 1], got {}", dedup_distance_rel));
  if (!std::isfinite(dedup_parallax_rad) || dedup_parallax_rad < 0 || dedup_parallax_rad > 0.5)
    return bad("dedup_parallax_rad", fmt::format("must be in [0, 0.5] rad, got {}", dedup_parallax_rad));
  return ok_status();
}

std::vector<std::string> BudgetConfig::keys() { return yaml_section::keys(setters()); }

Result<BudgetConfig> BudgetConfig::from_yaml(const std::string& text, const std::string& source) {
  return yaml_section::from_text<BudgetConfig>(text, source, "budget", setters());
}

Result<BudgetConfig> BudgetConfig::from_yaml_file(const std::string& path) {
  return yaml_section::from_file<BudgetConfig>(path, "budget", setters());
}

}  // namespace omnislam::budget
